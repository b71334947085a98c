//! Curve radius along a chain from its mapped geometry, and the cant the
//! line document gets when OpenStreetMap gives none. Written here: no
//! crate fits a circle to a sliding window of a polyline.
//!
//! **Radius.** The chain's nodes are projected to the local east-north plane
//! at its first node (`ops::geo::LocalFrame`). At each node, a circle is
//! fitted by least squares to the nodes within ±[`WINDOW_M`]/2 along the
//! chain (at least the node and its two neighbours), with Taubin's
//! algebraic fit ([`taubin_centre`]) on coordinates centred on the window's
//! mean. It is exact for nodes on a circle, whatever their spacing, and on
//! straight track with the centimetre rounding of OSM positions it gives
//! radii of hundreds of km (straight). The radius is signed as the line document wants it: positive
//! when the centre lies to the left of the direction of travel. A window
//! whose nodes are collinear, or whose radius exceeds [`STRAIGHT_ABOVE_M`],
//! is straight.
//!
//! **Cant** ([`estimated_cant_m`]): the least cant a line built to the usual
//! limits has at its line speed: the equilibrium cant less the largest cant
//! deficiency, within [0, the maximum cant]. Why the least: the decision is
//! made at line speed, where less cant leaves more of the centrifugal force
//! unbalanced and so is the worse case; the standing check (wind toward the
//! low rail) would be worse with more cant, and the documents says that the
//! cant was estimated.

use crate::ops::geo::{Enu, LatLon, LocalFrame};

/// Length of the window a circle is fitted over, m: long enough that the
/// sagitta of a 3000 m curve over it (L²/8R ≈ 1.7 m) stands above the
/// metre or so of a mapped node's scatter, short enough to see a 300 m
/// curve of 200 m length without the straight track on either side.
pub const WINDOW_M: f64 = 200.0;

/// A fitted radius above this is straight track, m: at 160 km/h it leaves
/// 0.2 m/s² unbalanced (2 % of g), and OSM geometry does not resolve more.
pub const STRAIGHT_ABOVE_M: f64 = 10_000.0;

/// g, m/s².
const G: f64 = 9.806_65;

/// The signed radius at each of `lon_lat`'s points (None: straight).
pub fn radii(lon_lat: &[[f64; 2]]) -> Vec<Option<f64>> {
    let Some(&[lon, lat]) = lon_lat.first() else {
        return Vec::new();
    };
    let frame = LocalFrame::new(LatLon {
        lat_deg: lat,
        lon_deg: lon,
    });
    let points = frame.project_lon_lat(lon_lat);
    let mut along = vec![0.0; points.len()];
    for i in 1..points.len() {
        along[i] = along[i - 1] + points[i].dist(points[i - 1]);
    }
    (0..points.len())
        .map(|i| {
            let lo = (0..i)
                .find(|&j| along[i] - along[j] <= WINDOW_M / 2.0)
                .unwrap_or(i)
                .min(i.saturating_sub(1));
            let hi = (i..points.len())
                .rev()
                .find(|&j| along[j] - along[i] <= WINDOW_M / 2.0)
                .unwrap_or(i)
                .max((i + 1).min(points.len() - 1));
            fit_radius(&points[lo..=hi])
        })
        .collect()
}

/// The signed radius of the circle fitted to `points` (Taubin's fit,
/// [`taubin_centre`]), None when they are fewer than three, collinear or
/// fit a radius above [`STRAIGHT_ABOVE_M`].
pub fn fit_radius(points: &[Enu]) -> Option<f64> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.east).sum::<f64>() / n,
        points.iter().map(|p| p.north).sum::<f64>() / n,
    );
    let scale = points
        .iter()
        .map(|p| (p.east - mx).hypot(p.north - my))
        .fold(0.0, f64::max);
    if scale == 0.0 {
        return None;
    }
    let local: Vec<(f64, f64)> = points
        .iter()
        .map(|p| ((p.east - mx) / scale, (p.north - my) / scale))
        .collect();
    let (cx, cy, r) = taubin_centre(&local)?;
    let radius = r * scale;
    if !(radius.is_finite() && radius <= STRAIGHT_ABOVE_M) {
        return None;
    }
    let (first, last) = (points[0], points[points.len() - 1]);
    let (dx, dy) = (last.east - first.east, last.north - first.north);
    let (ox, oy) = (cx * scale + mx - first.east, cy * scale + my - first.north);
    let left = dx * oy - dy * ox > 0.0;
    Some(if left { radius } else { -radius })
}

/// Taubin's algebraic circle fit (G. Taubin, IEEE PAMI 13, 1991), in the
/// Newton form of N. Chernov ("Circular and linear regression", 2010,
/// `CircleFitByTaubin`), on points centred on their mean: the centre
/// (relative to the mean) and the radius; None when the points are
/// collinear. Unlike the simpler Kåsa fit, which minimises Σ(rᵢ² − R²)² and
/// on a short, nearly straight arc with centimetre scatter returns radii of
/// a few km, it is nearly unbiased on short arcs.
fn taubin_centre(p: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = p.len() as f64;
    let (mut mxx, mut myy, mut mxy, mut mxz, mut myz, mut mzz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y) in p {
        let z = x * x + y * y;
        mxx += x * x / n;
        myy += y * y / n;
        mxy += x * y / n;
        mxz += x * z / n;
        myz += y * z / n;
        mzz += z * z / n;
    }
    let mz = mxx + myy;
    let cov_xy = mxx * myy - mxy * mxy;
    let var_z = mzz - mz * mz;
    let a3 = 4.0 * mz;
    let a2 = -3.0 * mz * mz - mzz;
    let a1 = var_z * mz + 4.0 * cov_xy * mz - mxz * mxz - myz * myz;
    let a0 = mxz * (mxz * myy - myz * mxy) + myz * (myz * mxx - mxz * mxy) - var_z * cov_xy;
    let (mut x, mut y) = (0.0_f64, a0);
    for _ in 0..100 {
        let dy = a1 + x * (2.0 * a2 + 3.0 * a3 * x);
        let x_new = x - y / dy;
        if !x_new.is_finite() || x_new == x {
            break;
        }
        let y_new = a0 + x_new * (a1 + x_new * (a2 + x_new * a3));
        if y_new.abs() >= y.abs() {
            break;
        }
        (x, y) = (x_new, y_new);
    }
    let det = x * x - x * mz + cov_xy;
    if det.abs() < 1e-300 {
        return None;
    }
    let cx = (mxz * (myy - x) - myz * mxy) / det / 2.0;
    let cy = (myz * (mxx - x) - mxz * mxy) / det / 2.0;
    let r = (cx * cx + cy * cy + mz).sqrt();
    r.is_finite().then_some((cx, cy, r))
}

/// The cant limits of a gauge: (maximum cant, largest cant deficiency), m.
/// 1435 mm: 160 mm and 130 mm, the usual limits of European practice (the
/// EN 13803 recommended values, quoted, not checked against the standard
/// here). Other gauges: the same, scaled by the distance between the rail
/// centres, [`rail_centres_m`] (1067 mm: 121 mm and 98 mm; Japanese
/// practice allows 105 mm of cant there, and that is used instead).
pub fn cant_limits_m(gauge_mm: u32) -> (f64, f64) {
    let scale = rail_centres_m(gauge_mm) / rail_centres_m(1435);
    let max_cant = if gauge_mm == 1067 {
        0.105
    } else {
        0.160 * scale
    };
    (max_cant, 0.130 * scale)
}

/// Distance between the rail centres, m: the gauge plus a rail-head width
/// (65 mm: 1.500 m on 1435 mm gauge).
pub fn rail_centres_m(gauge_mm: u32) -> f64 {
    f64::from(gauge_mm) / 1000.0 + 0.065
}

/// The cant assumed for a curve of radius `radius_m` run at `speed_kmh` on
/// `gauge_mm`: C = clamp(s·V²/(g·R) − I_max, 0, C_max), with s the distance
/// between the rail centres, V the line speed and ([`cant_limits_m`]) C_max
/// and I_max. Equilibrium cant s·V²/(g·R) is the cant at which the
/// centrifugal force is balanced at V.
pub fn estimated_cant_m(radius_m: f64, speed_kmh: f64, gauge_mm: u32) -> f64 {
    let v = speed_kmh / 3.6;
    let (max_cant, deficiency) = cant_limits_m(gauge_mm);
    let equilibrium = rail_centres_m(gauge_mm) * v * v / (G * radius_m.abs());
    (equilibrium - deficiency).clamp(0.0, max_cant)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equilibrium cant of R = 500 m at 120 km/h on 1435 mm: 1.5 · 33.33² /
    /// (9.80665 · 500) = 0.3399 m; less 0.130 is 0.2099, capped at 0.160.
    /// At 80 km/h: 0.1511 − 0.130 = 0.0211 m. Straight-ish R = 5 km: 0.
    #[test]
    fn cant_rule() {
        assert!((estimated_cant_m(500.0, 120.0, 1435) - 0.160).abs() < 1e-12);
        assert!((estimated_cant_m(-500.0, 80.0, 1435) - 0.021_067).abs() < 1e-5);
        assert_eq!(estimated_cant_m(5000.0, 120.0, 1435), 0.0);
        assert_eq!(cant_limits_m(1067).0, 0.105);
    }

    /// Points on a circle give its radius, signed by the turn.
    #[test]
    fn the_fit_is_exact_on_a_circle() {
        let arc = |r: f64, sign: f64| -> Vec<Enu> {
            (0..7)
                .map(|i| {
                    let a = f64::from(i) * 0.02;
                    Enu::new(r * a.sin(), sign * r * (1.0 - a.cos()))
                })
                .collect()
        };
        let left = fit_radius(&arc(800.0, 1.0)).unwrap();
        assert!((left - 800.0).abs() < 1e-6, "{left}");
        let right = fit_radius(&arc(800.0, -1.0)).unwrap();
        assert!((right + 800.0).abs() < 1e-6, "{right}");
        let line: Vec<Enu> = (0..5).map(|i| Enu::new(f64::from(i) * 30.0, 0.0)).collect();
        assert_eq!(fit_radius(&line), None);
        assert_eq!(fit_radius(&line[..2]), None);
    }
}
