//! The encounter's loads on the simulation clock: tabulated once per step
//! on the pass grid, interpolated between (cubic Hermite, Catmull–Rom).

use super::settings::SETTLE_RAMP_S;
use crate::physics::aero::Loads;
use crate::physics::vehicle::integrate::raised_cosine;

/// Loads tabulated at t₀ + k·h, interpolated by cubic Hermite with
/// Catmull–Rom tangents (one-sided at the ends), constant outside.
pub(super) struct LoadTable {
    pub(super) t0: f64,
    pub(super) h: f64,
    pub(super) values: Vec<[f64; 5]>,
}

impl LoadTable {
    pub(super) fn at(&self, t: f64) -> Loads {
        let n = self.values.len();
        let x = (t - self.t0) / self.h;
        if n == 1 || x <= 0.0 {
            return Loads::from_array(self.values[0]);
        }
        if x >= (n - 1) as f64 {
            return Loads::from_array(self.values[n - 1]);
        }
        let k = x.floor() as usize;
        let s = x - k as f64;
        if s == 0.0 {
            return Loads::from_array(self.values[k]);
        }
        let (p0, p1) = (&self.values[k], &self.values[k + 1]);
        let prev = if k > 0 { &self.values[k - 1] } else { p0 };
        let next = if k + 2 < n { &self.values[k + 2] } else { p1 };
        let (dp, dn) = (
            if k > 0 { 2.0 } else { 1.0 },
            if k + 2 < n { 2.0 } else { 1.0 },
        );
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        Loads::from_array(std::array::from_fn(|i| {
            let m0 = (p1[i] - prev[i]) / dp;
            let m1 = (next[i] - p0[i]) / dn;
            h00 * p0[i] + h10 * m0 + h01 * p1[i] + h11 * m1
        }))
    }
}

/// The load input of the whole run on the simulation clock τ ≥ 0: settle
/// (ramped start loads, then held) for τ < `settle`, then the pass table at
/// t = t_start + (τ − settle).
pub(super) struct RunLoads<'a> {
    pub(super) table: &'a LoadTable,
    pub(super) settle: f64,
}

impl RunLoads<'_> {
    pub(super) fn at(&self, tau: f64) -> Loads {
        if tau < self.settle {
            Loads::from_array(self.table.values[0]).scaled(raised_cosine(tau, 0.0, SETTLE_RAMP_S))
        } else {
            self.table.at(self.table.t0 + (tau - self.settle))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Catmull–Rom Hermite interpolant reproduces a cubic's grid values
    /// exactly and a quadratic everywhere in the interior (its tangents are
    /// exact central differences of a quadratic).
    #[test]
    fn load_table_interpolation() {
        let q = |t: f64| 3.0 + 2.0 * t - 0.5 * t * t;
        let table = LoadTable {
            t0: -1.0,
            h: 0.25,
            values: (0..=8).map(|k| [q(-1.0 + 0.25 * k as f64); 5]).collect(),
        };
        for t in [-0.6, -0.1, 0.0, 0.33, 0.5] {
            assert!((table.at(t).f_s - q(t)).abs() < 1e-12, "t = {t}");
        }
        assert_eq!(table.at(-5.0).f_s, q(-1.0));
        assert_eq!(table.at(5.0).f_s, q(1.0));
    }
}
