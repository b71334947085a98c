#!/usr/bin/env python3
"""Generate data/lines/coastal-line.json: the fictional sample line of
reference-data.md §4 (single track along a coast, 40 km, 20 sections).

The geometry is integrated from the declared curvature (1/R over the curve
pieces, gentle bends elsewhere), so positions and curve attributes agree.
Run from the repository root: python3 data/lines/make_sample_line.py
"""
import json
import math

START = (38.700, 139.800)        # lat, lon of km 0 (fictional)
BASE_BEARING_DEG = 10.0          # north-north-east along the coast, sea to the west
STEP_KM = 0.1
EARTH_M = 6_371_008.8

# id, name, km_start, km_end, structure, height_m, speed, curves, windbreak, stock
COMMUTER = ["commuter-lead-car"]
BOTH = ["commuter-lead-car", "shinkansen-car"]
SECTIONS = [
    ("CL-01", "Hamanaka – Kitahama", 0.0, 2.2, "flat", None, 120, [], False, COMMUTER),
    ("CL-02", "Kitahama – Sunaoka", 2.2, 4.4, "flat", None, 120, [], False, COMMUTER),
    ("CL-03", "Sunaoka embankment", 4.4, 6.3, "embankment", 5.0, 120, [], False, COMMUTER),
    ("CL-04", "Sunaoka – Okawa", 6.3, 8.1, "flat", None, 120, [], False, COMMUTER),
    ("CL-05", "Okawa river bridge", 8.1, 9.0, "bridge", 14.0, 120, [], False, COMMUTER),
    ("CL-06", "Okawa – Misaki", 9.0, 11.0, "flat", None, 120, [], False, COMMUTER),
    ("CL-07", "Misaki curve", 11.0, 12.6, "flat", None, 85,
     [{"km_start": 11.3, "km_end": 11.7, "radius_m": 400.0, "cant_m": 0.105}], False, COMMUTER),
    ("CL-08", "Misaki – Iwase", 12.6, 14.6, "flat", None, 110,
     [{"km_start": 12.9, "km_end": 13.3, "radius_m": -600.0, "cant_m": 0.080}], False, COMMUTER),
    ("CL-09", "Iwase cutting", 14.6, 16.2, "cutting", None, 120, [], False, COMMUTER),
    ("CL-10", "Iwase tunnel", 16.2, 18.0, "tunnel", None, 120, [], False, COMMUTER),
    ("CL-11", "Iwase – Tobishima", 18.0, 20.2, "flat", None, 120, [], False, BOTH),
    ("CL-12", "Tobishima embankment", 20.2, 22.3, "embankment", 6.0, 120, [], False, BOTH),
    ("CL-13", "Tobishima – Arai", 22.3, 24.5, "flat", None, 120, [], False, BOTH),
    ("CL-14", "Arai windbreak", 24.5, 26.4, "flat", None, 120, [], True, BOTH),
    ("CL-15", "Arai – Kaminoyama", 26.4, 28.6, "flat", None, 120, [], False, BOTH),
    ("CL-16", "Kogawa bridge", 28.6, 30.5, "bridge", 8.0, 120, [], False, BOTH),
    ("CL-17", "Kogawa – Nishiura", 30.5, 32.8, "flat", None, 120, [], False, BOTH),
    ("CL-18", "Nishiura – Hokuto", 32.8, 35.0, "flat", None, 120, [], False, BOTH),
    ("CL-19", "Hokuto cutting", 35.0, 37.4, "cutting", None, 120, [], False, BOTH),
    ("CL-20", "Hokuto – Sakimori", 37.4, 40.0, "flat", None, 120, [], False, BOTH),
]


def curvature_at(km):
    """1/R (positive = to the left) at km, from the declared curve pieces."""
    for s in SECTIONS:
        for c in s[7]:
            if c["km_start"] <= km < c["km_end"]:
                return 1.0 / c["radius_m"]
    return 0.0


def trace():
    """Positions every STEP_KM from km 0 to 40 (lat, lon), integrating bearing."""
    lat, lon = START
    bearing = math.radians(BASE_BEARING_DEG)
    points = [(0.0, lat, lon)]
    steps = round(40.0 / STEP_KM)
    for i in range(steps):
        km = i * STEP_KM
        ds = STEP_KM * 1000.0
        bearing -= curvature_at(km + STEP_KM / 2) * ds        # left curves turn anticlockwise
        bearing += math.radians(0.15) * math.sin(km / 6.0)    # a gentle coastal meander
        lat += math.degrees(ds * math.cos(bearing) / EARTH_M)
        lon += math.degrees(ds * math.sin(bearing) / (EARTH_M * math.cos(math.radians(lat))))
        points.append((round((i + 1) * STEP_KM, 6), lat, lon))
    return points


def main():
    points = trace()
    features = []
    for (sid, name, k0, k1, kind, height, speed, curves, windbreak, stock) in SECTIONS:
        coords = [[round(lon, 6), round(lat, 6)] for (km, lat, lon) in points if k0 - 1e-9 <= km <= k1 + 1e-9]
        structure = {"kind": kind}
        if height is not None:
            structure["height_m"] = height
        features.append({
            "type": "Feature",
            "id": sid,
            "geometry": {"type": "LineString", "coordinates": coords},
            "properties": {
                "name": name, "km_start": k0, "km_end": k1, "line_speed_kmh": float(speed),
                "structure": structure, "windbreak": windbreak, "curves": curves, "rolling_stock": stock,
            },
        })
    line = {"type": "FeatureCollection",
            "name": "Coastal line (fictional sample line of reference-data.md §4)",
            "fictional": True, "features": features}
    with open("data/lines/coastal-line.json", "w") as f:
        json.dump(line, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
