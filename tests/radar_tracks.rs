//! The mapping of the shared NEXRAD products to vortex tracks
//! (`radar::tracks`, rules in `docs/radar.md`), checked against the
//! products themselves: positions against the decoded symbology positions
//! and the tables' az/range, ids across the two KLOT scans, motions,
//! winds and the threshold against the table rows.
use geographiclib_rs::{Geodesic, InverseGeodesic};
use tornado_guard::ops::track::VortexTrack;
use tornado_guard::radar::level3::decode;
use tornado_guard::radar::level3::product::{Packet, Product, SymbolDetail};
use tornado_guard::radar::tracks as scan_mod;
use tornado_guard::radar::tracks::config::RadarTrackConfig;
use tornado_guard::radar::tracks::scan;
use tornado_guard::radar::tracks::scan::Scan;

const LOT_1: &str = "LOT_NMD_2021_06_21_04_22_17";
const LOT_2: &str = "LOT_NMD_2021_06_21_04_27_31";
const OKX: &str = "KOKX_SDUS31_NMDOKX_201108280702";

fn product(name: &str) -> Product {
    let path = format!(
        "{}/tests/fixtures/nexrad/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    decode(&std::fs::read(path).unwrap()).unwrap()
}

fn scan_of(p: &Product, config: &RadarTrackConfig) -> Scan {
    scan(p, config).unwrap()
}

/// Every rank kept, so that every circulation of the products is checked.
fn all_ranks() -> RadarTrackConfig {
    RadarTrackConfig {
        min_strength_rank: 0,
        ..RadarTrackConfig::default()
    }
}

/// The point features of the symbology block, in order: km east, north.
fn features(p: &Product) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for packet in p.symbology.iter().flatten().flatten() {
        if let Packet::Symbols { code: 20, symbols } = packet {
            for s in symbols {
                assert!(matches!(s.detail, SymbolDetail::PointFeature { .. }));
                out.push((s.at.x, s.at.y));
            }
        }
    }
    out
}

fn track<'a>(s: &'a Scan, circulation: &str) -> &'a VortexTrack {
    let id = format!("nexrad:{}:mda:{circulation}", &s.radar_id.as_str()[7..]);
    s.tracks
        .iter()
        .find(|t| t.vortex_id.as_str() == id)
        .unwrap_or_else(|| panic!("{id}"))
}

/// Each track's centre, measured back from the radar by the inverse
/// geodesic, lies where the decoded position puts it (azimuth atan2(x, y),
/// ground range hypot(x, y)): within 10 m along and across the beam, for
/// all 57 circulations of the three MDA products.
#[test]
fn positions_agree_with_the_decoded_azimuth_and_range_within_10_m() {
    let g = Geodesic::wgs84();
    let mut checked = 0;
    for name in [LOT_1, LOT_2, OKX] {
        let p = product(name);
        let s = scan_of(&p, &all_ranks());
        let points = features(&p);
        assert_eq!(s.tracks.len(), points.len(), "{name}");
        let d = &p.description;
        for (t, (x, y)) in s.tracks.iter().zip(points) {
            let (s12, azi1, _, _): (f64, f64, f64, f64) = g.inverse(
                d.radar_lat_deg,
                d.radar_lon_deg,
                t.centre.lat_deg,
                t.centre.lon_deg,
            );
            let range_m = x.hypot(y) * 1000.0;
            let az = x.atan2(y).to_degrees().rem_euclid(360.0);
            let d_az =
                ((azi1.rem_euclid(360.0) - az + 180.0).rem_euclid(360.0) - 180.0).to_radians();
            assert!(
                (s12 - range_m).abs() < 10.0,
                "{name} {}: {s12} m vs {range_m} m",
                t.vortex_id
            );
            assert!(
                (d_az * range_m).abs() < 10.0,
                "{name} {}: {} m across",
                t.vortex_id,
                d_az * range_m
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 25 + 31 + 1);
}

/// The same positions agree with the tables' AZRAN column (whole degrees
/// and nautical miles): each circulation's row is within its rounding and
/// the symbology's 1/4 km quantisation (seen: −0.33° to +0.53°, −0.49 to
/// +0.42 nm over the 57 circulations).
#[test]
fn positions_agree_with_the_tables_azran() {
    let g = Geodesic::wgs84();
    for name in [LOT_1, LOT_2, OKX] {
        let p = product(name);
        let s = scan_of(&p, &all_ranks());
        let d = &p.description;
        for line in p.tabular.iter().flatten().flatten() {
            let fields: Vec<&str> = line.split_whitespace().collect();
            let Some(id) = fields
                .first()
                .filter(|f| f.len() <= 4 && f.bytes().all(|b| b.is_ascii_digit()))
            else {
                continue;
            };
            let azran = line[5..14].replace(' ', "");
            let (az, nm) = azran.split_once('/').unwrap();
            let t = track(&s, id);
            let (s12, azi1, _, _): (f64, f64, f64, f64) = g.inverse(
                d.radar_lat_deg,
                d.radar_lon_deg,
                t.centre.lat_deg,
                t.centre.lon_deg,
            );
            let d_az = (azi1.rem_euclid(360.0) - az.parse::<f64>().unwrap() + 180.0)
                .rem_euclid(360.0)
                - 180.0;
            // The table rounds the true position; the symbology quantises it
            // to 1/4 km, up to 0.177 km off along each axis's diagonal.
            let slack_km = 0.25 * std::f64::consts::FRAC_1_SQRT_2;
            let az_tolerance = 0.5 + (slack_km / (s12 / 1000.0)).to_degrees();
            assert!(
                d_az.abs() <= az_tolerance,
                "{name} {id}: azimuth {azi1} vs {az}"
            );
            let nm_tolerance = 0.5 + slack_km / 1.852;
            let d_nm = s12 / 1852.0 - nm.parse::<f64>().unwrap();
            assert!(
                d_nm.abs() <= nm_tolerance,
                "{name} {id}: {s12} m vs {nm} nm"
            );
        }
    }
}

/// The MDA keeps a circulation's id from scan to scan: the circulations
/// of the 04:22:17 scan seen again at 04:27:31 (same id) are the same
/// vortex ids, and those with a forecast are found again near where the
/// first scan's 5-min forecast put them (1.3, 7.8 and 8.4 km from it for
/// 360, 442 and 465 at 85–93 nm range; asserted within 10 km; the scans
/// are 5 min 14 s apart).
#[test]
fn the_lot_pair_keeps_its_vortex_ids() {
    let first = scan_of(&product(LOT_1), &RadarTrackConfig::default());
    let second = scan_of(&product(LOT_2), &RadarTrackConfig::default());
    let g = Geodesic::wgs84();
    let mut again = Vec::new();
    for t in &first.tracks {
        let Some(u) = second.tracks.iter().find(|u| u.vortex_id == t.vortex_id) else {
            continue;
        };
        assert_eq!(u.radar_id, t.radar_id);
        if let Some(f) = t.path.first() {
            let s12: f64 = g.inverse(f.lat_deg, f.lon_deg, u.centre.lat_deg, u.centre.lon_deg);
            assert!(s12 < 10_000.0, "{}: {s12} m from its forecast", t.vortex_id);
        }
        again.push(t.vortex_id.as_str().rsplit(':').next().unwrap().to_owned());
    }
    again.sort();
    // Ids in both tables (read from the two products' pages).
    assert_eq!(again, ["350", "360", "442", "465", "684"]);
}

/// The MDA's forecast position is 5 min ahead: displacement to it over
/// the circulation's speed (MOTION column) is 4.8–5.2 min for every KLOT
/// circulation with both — the source of `mda_forecast_lead_s = 300` — and
/// it lies along MOTION + 180°, which confirms that MOTION is the
/// direction the circulation comes from.
#[test]
fn the_forecast_position_is_five_minutes_ahead() {
    let g = Geodesic::wgs84();
    let mut n = 0;
    for name in [LOT_1, LOT_2] {
        for t in &scan_of(&product(name), &RadarTrackConfig::default()).tracks {
            let Some(f) = t.path.first() else { continue };
            assert_eq!((f.at - t.observed_at).whole_seconds(), 300);
            let (s12, azi1, _, _): (f64, f64, f64, f64) =
                g.inverse(t.centre.lat_deg, t.centre.lon_deg, f.lat_deg, f.lon_deg);
            let lead_min = s12 / t.motion.speed_ms / 60.0;
            // The heading (MOTION + 180°) points at the forecast within 4°
            // (seen: −3.4° to +1.7°; MOTION is in whole degrees, positions
            // in 1/4 km).
            let d_heading =
                ((azi1 - t.motion.heading_deg + 180.0).rem_euclid(360.0) - 180.0).to_radians();
            assert!(
                d_heading.to_degrees().abs() <= 4.0,
                "{}: {azi1}°",
                t.vortex_id
            );
            assert!(
                (4.7..=5.3).contains(&lead_min),
                "{}: {lead_min} min",
                t.vortex_id
            );
            n += 1;
        }
    }
    assert_eq!(n, 26);
}

/// Circulation 359 of 04:22:17, row
/// ` 359  044/ 81  9  I5  57   64  < 9   >16   91       9     57  N  260/  7  6335`:
/// it comes from 260° at 7 kt,
/// so it heads 080° at 7 × 1852/3600 m/s; V_t = max(57, 57) kt; V_max =
/// V_t + V_m; the bound 2 V_t + V_m; its 2.5 km radius is a mesocyclone's,
/// not a core.
#[test]
fn motion_and_wind_follow_the_row() {
    let s = scan_of(&product(LOT_1), &RadarTrackConfig::default());
    let t = track(&s, "359");
    let kt = 1852.0 / 3600.0;
    assert_eq!(t.motion.heading_deg, 80.0);
    assert!((t.motion.speed_ms - 7.0 * kt).abs() < 1e-12);
    assert!((t.v_max_ms.unwrap() - (57.0 * kt + 7.0 * kt)).abs() < 1e-12);
    assert!((t.v_max_upper_ms.unwrap() - (2.0 * 57.0 * kt + 7.0 * kt)).abs() < 1e-12);
    assert_eq!(t.core_radius_m, None);
    assert_eq!(
        t.observed_at,
        time::macros::datetime!(2021-06-21 04:22:17 UTC)
    );
    // 786 of 04:27:31 has no MOTION: the page's average, from 276° at 26 kt.
    let s = scan_of(&product(LOT_2), &RadarTrackConfig::default());
    let t = track(&s, "786");
    assert_eq!(t.motion.heading_deg, 96.0);
    assert!((t.motion.speed_ms - 26.0 * kt).abs() < 1e-12);
    assert!(t.path.is_empty());
}

/// KOKX's only circulation (64, rank 4, no TVS) is below the default rank
/// 5 and dropped, kept at rank 4; flagged TVS it is kept at any rank; with
/// a circulation without its row (wind unknown) is a track without V_max.
#[test]
fn the_threshold_never_drops_a_tvs_and_unknown_wind_is_kept() {
    let p = product(OKX);
    let s = scan_of(&p, &RadarTrackConfig::default());
    assert!(s.tracks.is_empty());
    assert_eq!(
        (
            s.dropped[0].circulation_id.as_str(),
            s.dropped[0].strength_rank
        ),
        ("64", 4)
    );
    let rank4 = RadarTrackConfig {
        min_strength_rank: 4,
        ..RadarTrackConfig::default()
    };
    assert_eq!(scan_of(&p, &rank4).tracks.len(), 1);
    let mut flagged = p.clone();
    let row = &mut flagged.tabular.as_mut().unwrap()[0][6];
    assert_eq!(&row[61..64], " N ");
    row.replace_range(61..64, " Y ");
    let t = &scan_of(&flagged, &RadarTrackConfig::default()).tracks;
    assert_eq!(t.len(), 1);
    assert!(t[0].v_max_ms.is_some());
    // Circulation 359 of KLOT 04:22:17 with its row gone: its wind and
    // rank are unknown, and it is a track without V_max at any threshold.
    let mut unknown = product(LOT_1);
    for page in unknown.tabular.as_mut().unwrap() {
        page.retain(|line| !line.starts_with(" 359 "));
    }
    let s = scan_of(
        &unknown,
        &RadarTrackConfig {
            min_strength_rank: 25,
            ..RadarTrackConfig::default()
        },
    );
    assert_eq!(s.dropped.len(), 24);
    assert_eq!(s.tracks.len(), 1);
    assert_eq!(s.tracks[0].vortex_id.as_str(), "nexrad:LOT:mda:359");
    assert_eq!(
        (s.tracks[0].v_max_ms, s.tracks[0].v_max_upper_ms),
        (None, None)
    );
    assert!(s.tracks[0].validate().is_ok());
}

/// Products that found nothing are scans without tracks, not errors; a
/// storm-tracking product is refused (storm cells are not vortices).
#[test]
fn empty_products_are_scans_that_found_nothing() {
    for name in [
        "KBMX_SDUS34_NMDBMX_201501020205",
        "KBMX_SDUS64_NTVBMX_201501020205",
        "KOKX_SDUS61_NTVOKX_201108280702",
    ] {
        let s = scan_of(&product(name), &RadarTrackConfig::default());
        assert!(s.tracks.is_empty() && s.dropped.is_empty(), "{name}");
    }
    let e = scan(
        &product("TBW_NST_2021_04_19_19_02"),
        &RadarTrackConfig::default(),
    )
    .unwrap_err();
    assert_eq!(e.product_code, 58);
}

/// A TVS product whose symbology draws a TVS it does not count, or counts
/// one it does not draw, is refused; one it counts and draws is a track
/// without V_max.
#[test]
fn tvs_detections_are_tracks_and_must_be_counted() {
    let mut p = product("KOKX_SDUS61_NTVOKX_201108280702");
    p.description.dependent[3] = 1;
    assert!(
        scan(&p, &RadarTrackConfig::default())
            .unwrap_err()
            .reason
            .contains("states 1")
    );
    let lot = product(LOT_1);
    let mut symbology = lot.symbology.clone().unwrap();
    symbology[0].truncate(1);
    if let Packet::Symbols { symbols, .. } = &mut symbology[0][0] {
        symbols[0].detail = SymbolDetail::PointFeature {
            feature_type: 7,
            attribute: 0,
            radius: None,
        };
    }
    p.symbology = Some(symbology);
    let s = scan_of(&p, &RadarTrackConfig::default());
    assert_eq!(s.tracks.len(), 1);
    assert_eq!(s.tracks[0].v_max_ms, None);
    assert!(s.tracks[0].validate().is_ok());
}

/// A row whose rotational velocity puts V_max above the plausible 150 m/s
/// (a damaged table: 359 with 300 kt) refuses the product, naming the
/// circulation and the field; it does not panic (the fuzz test found the
/// panic a clamp made of it).
#[test]
fn an_implausible_wind_refuses_the_product() {
    let mut p = product(LOT_1);
    for page in p.tabular.as_mut().unwrap() {
        for line in page.iter_mut().filter(|l| l.starts_with(" 359 ")) {
            let at = line.find(" 57 ").unwrap();
            line.replace_range(at..at + 4, "300 ");
        }
    }
    let e = scan(&p, &RadarTrackConfig::default()).unwrap_err();
    assert!(
        e.reason.contains("circulation 359") && e.reason.contains("/v_max_ms"),
        "{e}"
    );
}

/// With the storm-tracking product of the same scan, a circulation's path
/// continues as its storm cell's forecasts move it. KOKX 2011: circulation
/// 64 lies in cell P4, which has no forecast (no path); moved into cell O8
/// (row `O8     157/ 86   163/ 67     155/ 69   153/ 53   148/ 36   136/ 20`,
/// four forecasts) it takes O8's displacements at 15, 30, 45 and 60 min.
/// O8's first displacement over its MOVEMENT speed, 67 kt, is 15.2 min: the
/// source of `storm_forecast_interval_s = 900` with the adaptation page.
#[test]
fn storm_forecasts_extend_the_circulation_path() {
    let config = RadarTrackConfig {
        min_strength_rank: 4,
        ..RadarTrackConfig::default()
    };
    let sti = product("KOKX_SDUS31_NSTOKX_201108280702");
    let mda = product(OKX);
    let scans = scan_mod::scans(&[mda.clone(), sti.clone()], &config);
    let scans = scans.unwrap();
    assert_eq!(scans.len(), 1);
    assert!(scans[0].tracks[0].path.is_empty(), "P4 has no forecast");
    let mut in_o8 = mda.clone();
    let row = &mut in_o8.tabular.as_mut().unwrap()[0][6];
    assert_eq!(&row[17..21], " P4 ");
    row.replace_range(17..21, " O8 ");
    let t = scan_mod::scans(&[sti.clone(), in_o8.clone()], &config)
        .unwrap()
        .remove(0)
        .tracks
        .remove(0);
    let minutes: Vec<i64> = t
        .path
        .iter()
        .map(|p| (p.at - t.observed_at).whole_minutes())
        .collect();
    assert_eq!(minutes, [15, 30, 45, 60]);
    let (o8, forecasts) = o8_cell(&sti);
    let g = Geodesic::wgs84();
    let d = &in_o8.description;
    let circulation = (-147.5, 11.5);
    for (p, f) in t.path.iter().zip(&forecasts) {
        let (x, y) = (circulation.0 + f.0 - o8.0, circulation.1 + f.1 - o8.1);
        let (s12, azi1, _, _): (f64, f64, f64, f64) =
            g.inverse(d.radar_lat_deg, d.radar_lon_deg, p.lat_deg, p.lon_deg);
        let az = x.atan2(y).to_degrees().rem_euclid(360.0);
        let d_az = ((azi1.rem_euclid(360.0) - az + 180.0).rem_euclid(360.0) - 180.0).to_radians();
        assert!((s12 - x.hypot(y) * 1000.0).abs() < 10.0 && (d_az * s12).abs() < 10.0);
    }
    let first = (forecasts[0].0 - o8.0).hypot(forecasts[0].1 - o8.1) * 1000.0;
    let minutes = first / (67.0 * 1852.0 / 3600.0) / 60.0;
    assert!((14.5..=15.5).contains(&minutes), "{minutes}");
    // Without its companion, or alone, nothing is joined or made.
    assert!(
        scan_mod::scans(&[in_o8], &config).unwrap()[0].tracks[0]
            .path
            .is_empty()
    );
    assert!(scan_mod::scans(&[sti], &config).unwrap().is_empty());
}

/// Storm O8 of the KOKX storm-tracking product: position and forecasts.
fn o8_cell(sti: &Product) -> ((f64, f64), Vec<(f64, f64)>) {
    let packets = &sti.symbology.as_ref().unwrap()[0];
    let at = packets
        .iter()
        .position(|p| matches!(p, Packet::Symbols { code: 15, symbols } if matches!(&symbols[0].detail, SymbolDetail::StormId { storm_id } if storm_id == "O8")))
        .unwrap();
    let Packet::Symbols { symbols, .. } = &packets[at] else {
        unreachable!()
    };
    let cell = (symbols[0].at.x, symbols[0].at.y);
    let forecast = packets[at..]
        .iter()
        .find_map(|p| match p {
            Packet::Scit { code: 24, packets } => packets.iter().find_map(|k| match k {
                Packet::LinkedVector { points, .. } => {
                    Some(points.iter().skip(1).map(|q| (q.x, q.y)).collect())
                }
                _ => None,
            }),
            _ => None,
        })
        .unwrap();
    (cell, forecast)
}

/// A configured lead time beyond the calendar saturates instead of
/// overflowing: the path point is far beyond any horizon, and the track
/// is still made.
#[test]
fn an_absurd_lead_time_does_not_panic() {
    let config = RadarTrackConfig {
        mda_forecast_lead_s: i64::MAX,
        ..RadarTrackConfig::default()
    };
    let s = scan_of(&product(LOT_1), &config);
    assert!(
        s.tracks
            .iter()
            .any(|t| t.path.first().is_some_and(|p| p.at.year() == 9999))
    );
}
