//! Geometry on the Earth for the decision layer: WGS84 positions, a local
//! east-north-up (ENU) tangent plane about the vortex, distances in metres.
//!
//! `operations.md` §2: the corridor is computed in a local metric projection,
//! never in degrees. ENU through ECEF on the WGS84 ellipsoid is exact at the
//! origin; at distance d its planar error is of order d³/R² (≈ 3 m at 100 km).

use serde::{Deserialize, Serialize};

/// WGS84 semi-major axis, m.
const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// A WGS84 position in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatLon {
    pub lat_deg: f64,
    pub lon_deg: f64,
}

/// A point in the local tangent plane: metres east and north of the origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Enu {
    pub east: f64,
    pub north: f64,
}

impl Enu {
    pub fn new(east: f64, north: f64) -> Self {
        Self { east, north }
    }

    pub fn dist(self, other: Enu) -> f64 {
        (self.east - other.east).hypot(self.north - other.north)
    }

    fn sub(self, o: Enu) -> Enu {
        Enu::new(self.east - o.east, self.north - o.north)
    }

    fn dot(self, o: Enu) -> f64 {
        self.east * o.east + self.north * o.north
    }
}

/// Earth-centred, Earth-fixed coordinates of a position at ellipsoid height 0.
fn ecef(p: LatLon) -> [f64; 3] {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let (phi, lam) = (p.lat_deg.to_radians(), p.lon_deg.to_radians());
    let n = WGS84_A / (1.0 - e2 * phi.sin().powi(2)).sqrt();
    [
        n * phi.cos() * lam.cos(),
        n * phi.cos() * lam.sin(),
        n * (1.0 - e2) * phi.sin(),
    ]
}

/// The local east-north tangent plane at an origin.
#[derive(Debug, Clone, Copy)]
pub struct LocalFrame {
    origin: LatLon,
    origin_ecef: [f64; 3],
}

impl LocalFrame {
    pub fn new(origin: LatLon) -> Self {
        Self {
            origin,
            origin_ecef: ecef(origin),
        }
    }

    /// Project a GeoJSON polyline ([lon, lat] degrees) into the plane.
    pub fn project_lon_lat(&self, coordinates: &[[f64; 2]]) -> Vec<Enu> {
        coordinates
            .iter()
            .map(|[lon, lat]| {
                self.project(LatLon {
                    lat_deg: *lat,
                    lon_deg: *lon,
                })
            })
            .collect()
    }

    /// Project a position into the plane (east, north in metres).
    pub fn project(&self, p: LatLon) -> Enu {
        let x = ecef(p);
        let d = [
            x[0] - self.origin_ecef[0],
            x[1] - self.origin_ecef[1],
            x[2] - self.origin_ecef[2],
        ];
        let (phi, lam) = (
            self.origin.lat_deg.to_radians(),
            self.origin.lon_deg.to_radians(),
        );
        let east = -lam.sin() * d[0] + lam.cos() * d[1];
        let north = -phi.sin() * lam.cos() * d[0] - phi.sin() * lam.sin() * d[1] + phi.cos() * d[2];
        Enu { east, north }
    }
}

/// Distance from point `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: Enu, a: Enu, b: Enu) -> f64 {
    let ab = b.sub(a);
    let len2 = ab.dot(ab);
    if len2 == 0.0 {
        return p.dist(a);
    }
    let t = (p.sub(a).dot(ab) / len2).clamp(0.0, 1.0);
    p.dist(Enu::new(a.east + t * ab.east, a.north + t * ab.north))
}

/// Distance from point `p` to a polyline (at least one vertex).
pub fn point_polyline_distance(p: Enu, line: &[Enu]) -> f64 {
    match line {
        [] => f64::INFINITY,
        [only] => p.dist(*only),
        _ => line
            .windows(2)
            .map(|w| point_segment_distance(p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min),
    }
}

/// Distance between the segments `a`–`b` and `c`–`d`: zero where they
/// cross, otherwise the least distance from an end of one to the other
/// (the minimum of a distance between two segments that do not cross is
/// attained at an end of one of them).
pub fn segment_segment_distance(a: Enu, b: Enu, c: Enu, d: Enu) -> f64 {
    let cross = |o: Enu, p: Enu, q: Enu| {
        let (u, v) = (p.sub(o), q.sub(o));
        u.east * v.north - u.north * v.east
    };
    let (o1, o2) = (cross(a, b, c), cross(a, b, d));
    let (o3, o4) = (cross(c, d, a), cross(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

/// Distance from the segment `a`–`b` to a polyline (at least one vertex).
pub fn segment_polyline_distance(a: Enu, b: Enu, line: &[Enu]) -> f64 {
    match line {
        [] => f64::INFINITY,
        [only] => point_segment_distance(*only, a, b),
        _ => line
            .windows(2)
            .map(|w| segment_segment_distance(a, b, w[0], w[1]))
            .fold(f64::INFINITY, f64::min),
    }
}

/// Initial bearing from `a` to `b`, radians clockwise from north, in the
/// local plane.
pub fn bearing(a: Enu, b: Enu) -> f64 {
    (b.east - a.east).atan2(b.north - a.north)
}

/// Metres per degree of latitude and of longitude near `lat_deg` (spherical,
/// mean radius: only for sizing search boxes, never for decisions).
pub fn metres_per_degree(lat_deg: f64) -> (f64, f64) {
    let m = 6_371_008.8_f64.to_radians();
    (m, m * lat_deg.to_radians().cos().abs().max(1e-6))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_projects_to_zero_and_axes_point_east_and_north() {
        let o = LatLon {
            lat_deg: 38.9,
            lon_deg: 139.85,
        };
        let f = LocalFrame::new(o);
        let z = f.project(o);
        assert!(z.east.abs() < 1e-6 && z.north.abs() < 1e-6);
        let n = f.project(LatLon {
            lat_deg: 38.91,
            ..o
        });
        assert!(n.north > 0.0 && n.east.abs() < 1e-3);
        let e = f.project(LatLon {
            lon_deg: 139.86,
            ..o
        });
        assert!(e.east > 0.0 && e.north.abs() < 10.0);
    }

    /// Against the WGS84 meridian and parallel arc lengths: one hundredth of a
    /// degree of latitude at 38.9° N is 1110.6 m (meridian radius of curvature
    /// M = a(1−e²)/(1−e² sin²φ)^{3/2}); of longitude, N cos φ · 0.01° = 867.1 m.
    #[test]
    fn short_distances_match_the_ellipsoid_radii() {
        let o = LatLon {
            lat_deg: 38.9,
            lon_deg: 139.85,
        };
        let f = LocalFrame::new(o);
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let s2 = o.lat_deg.to_radians().sin().powi(2);
        let m = WGS84_A * (1.0 - e2) / (1.0 - e2 * s2).powf(1.5);
        let n = WGS84_A / (1.0 - e2 * s2).sqrt();
        let d_north = f
            .project(LatLon {
                lat_deg: 38.91,
                ..o
            })
            .north;
        assert!(
            (d_north - m * 0.01f64.to_radians()).abs() < 0.05,
            "{d_north}"
        );
        let d_east = f
            .project(LatLon {
                lon_deg: 139.86,
                ..o
            })
            .east;
        let expected = n * o.lat_deg.to_radians().cos() * 0.01f64.to_radians();
        assert!((d_east - expected).abs() < 0.05, "{d_east} vs {expected}");
    }

    #[test]
    fn segment_distance_closed_forms() {
        let a = Enu::new(0.0, 0.0);
        let b = Enu::new(10.0, 0.0);
        assert_eq!(point_segment_distance(Enu::new(5.0, 3.0), a, b), 3.0);
        assert_eq!(point_segment_distance(Enu::new(-4.0, 3.0), a, b), 5.0);
        assert_eq!(point_segment_distance(Enu::new(13.0, 4.0), a, b), 5.0);
        assert_eq!(
            point_segment_distance(Enu::new(1.0, 1.0), a, a),
            2f64.sqrt()
        );
        let line = [a, b, Enu::new(10.0, 10.0)];
        assert_eq!(point_polyline_distance(Enu::new(12.0, 5.0), &line), 2.0);
    }

    #[test]
    fn bearing_is_clockwise_from_north() {
        let o = Enu::default();
        assert!((bearing(o, Enu::new(0.0, 1.0))).abs() < 1e-12);
        assert!((bearing(o, Enu::new(1.0, 0.0)) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    /// Closed forms: crossing segments are 0 apart; parallel ones their
    /// offset; skew ones the distance from the nearer end (here (3, 1) to
    /// the segment on the x axis ending at (2, 0): √2).
    #[test]
    fn segment_distances_closed_form() {
        let e = Enu::new;
        let d = segment_segment_distance;
        assert_eq!(
            d(e(-1.0, -1.0), e(1.0, 1.0), e(-1.0, 1.0), e(1.0, -1.0)),
            0.0
        );
        assert_eq!(d(e(0.0, 0.0), e(10.0, 0.0), e(2.0, 3.0), e(8.0, 3.0)), 3.0);
        let skew = d(e(0.0, 0.0), e(2.0, 0.0), e(3.0, 1.0), e(5.0, 4.0));
        assert!((skew - 2f64.sqrt()).abs() < 1e-12);
        // touching at an end, and symmetric in the order of the segments
        assert_eq!(d(e(0.0, 0.0), e(1.0, 0.0), e(1.0, 0.0), e(1.0, 5.0)), 0.0);
        assert_eq!(skew, d(e(3.0, 1.0), e(5.0, 4.0), e(0.0, 0.0), e(2.0, 0.0)));
    }

    /// A polyline's distance is its nearest segment's; a one-vertex polyline
    /// is a point.
    #[test]
    fn segment_to_polyline() {
        let e = Enu::new;
        let zigzag = [e(0.0, 5.0), e(5.0, 1.0), e(10.0, 5.0)];
        let d = segment_polyline_distance(e(0.0, 0.0), e(10.0, 0.0), &zigzag);
        assert!((d - 1.0).abs() < 1e-12);
        assert_eq!(
            segment_polyline_distance(e(0.0, 0.0), e(10.0, 0.0), &[e(4.0, -2.0)]),
            2.0
        );
    }
}
