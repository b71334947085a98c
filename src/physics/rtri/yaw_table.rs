//! A coefficient set's table prepared for the RTRI searches, which look it
//! up thousands of times per call: the same linear interpolation and
//! symmetries as [`CoefficientSet::at`] (`physics.md` §4) for yaw angles in
//! [−180°, 180°] (the range of `atan2`), without the general angle wrapping.

use crate::physics::coefficients::{CoefficientSet, Coefficients};

#[derive(Debug, Clone)]
pub(crate) struct YawTable {
    yaw_deg: Vec<f64>,
    c_s: Vec<f64>,
    c_l: Vec<f64>,
    c_m: Vec<f64>,
    /// 90 (symmetric car ends, C(180° − ψ) = C(ψ)) or 180.
    last_deg: f64,
    /// The spacing of the angles when they are evenly spaced (index by division).
    even_step_deg: Option<f64>,
}

impl YawTable {
    /// The table of a validated set.
    pub(crate) fn new(set: &CoefficientSet) -> Self {
        YawTable {
            yaw_deg: set.yaw_deg.clone(),
            c_s: set.c_s.clone(),
            c_l: set.c_l.clone(),
            c_m: set.c_m.clone(),
            last_deg: set.yaw_deg[set.yaw_deg.len() - 1],
            even_step_deg: even_step(&set.yaw_deg),
        }
    }

    /// Index of the interval holding `a` degrees (0 ≤ a ≤ last).
    #[inline]
    fn interval(&self, a: f64) -> usize {
        let y = &self.yaw_deg;
        let k = match self.even_step_deg {
            Some(step) => (a / step) as usize + 1,
            None => y.partition_point(|&v| v <= a),
        };
        k.clamp(1, y.len() - 1) - 1
    }

    /// Coefficients at yaw `psi` (radians, |ψ| ≤ π); C_S and C_M are odd in
    /// ψ, C_L is even.
    #[inline]
    pub(crate) fn at(&self, psi: f64) -> Coefficients {
        let deg = psi.to_degrees();
        let sign = if deg < 0.0 { -1.0 } else { 1.0 };
        let mut a = deg.abs();
        if a > self.last_deg {
            a = 180.0 - a;
        }
        let y = &self.yaw_deg;
        let i = self.interval(a);
        let f = ((a - y[i]) / (y[i + 1] - y[i])).clamp(0.0, 1.0);
        let lerp = |c: &[f64]| c[i] + f * (c[i + 1] - c[i]);
        Coefficients {
            c_s: sign * lerp(&self.c_s),
            c_l: lerp(&self.c_l),
            c_m: sign * lerp(&self.c_m),
        }
    }
}

/// The common spacing of `yaw` if every interval equals it (to 1e-9°), so
/// that floor(a / step) is the interval index.
fn even_step(yaw: &[f64]) -> Option<f64> {
    let step = yaw[1] - yaw[0];
    yaw.windows(2)
        .all(|w| ((w[1] - w[0]) - step).abs() <= 1e-9)
        .then_some(step)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::coefficients::Structure;

    /// Same values as `CoefficientSet::at` over [−180°, 180°] in 0.1° steps
    /// (table nodes included), for an evenly spaced 0–90° table and an
    /// unevenly spaced 0–180° table.
    #[test]
    fn matches_coefficient_set_at() {
        let flat: CoefficientSet = serde_json::from_str(include_str!(
            "../../../data/coefficients/commuter-lead-car-flat.json"
        ))
        .unwrap();
        let full = CoefficientSet {
            id: "full".into(),
            structure: Structure::Flat,
            yaw_deg: vec![0.0, 45.0, 90.0, 150.0, 180.0],
            c_s: vec![0.0, 0.5, 0.6, 0.3, 0.0],
            c_l: vec![0.1, 0.2, 0.3, 0.25, 0.05],
            c_m: vec![0.0, 0.25, 0.3, 0.1, 0.0],
            ..flat.clone()
        };
        assert_eq!(even_step(&flat.yaw_deg), Some(10.0));
        assert_eq!(even_step(&full.yaw_deg), None);
        for set in [flat, full] {
            let table = YawTable::new(&set);
            for k in -1800..=1800 {
                let psi = (f64::from(k) * 0.1).to_radians();
                let (a, b) = (table.at(psi), set.at(psi));
                for (x, y) in [(a.c_s, b.c_s), (a.c_l, b.c_l), (a.c_m, b.c_m)] {
                    assert!((x - y).abs() <= 1e-12, "{} at {k}: {x} vs {y}", set.id);
                }
            }
        }
    }
}
