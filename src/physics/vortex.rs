//! Tangential-velocity profiles of a tornado-like vortex (`physics.md` §2).
//!
//! Every profile is normalised so that its maximum sits at the core radius:
//! V_t(r) = V_tmax · V̂(s), s = r / R_c, V̂(1) = 1, V̂(0) = 0.

use serde::{Deserialize, Serialize};
use std::sync::LazyLock;

/// Burgers–Rott constant α, the root of (1 + 2α)·e^(−α) = 1 (`physics.md` §2).
pub const BURGERS_ROTT_ALPHA: f64 = 1.256_431_208_6;

/// Radii below this (in metres) are the vortex axis: no direction, no swirl
/// (`physics.md` §2).
pub const AXIS_GUARD_M: f64 = 1e-9;

/// A vortex tangential-velocity model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum VortexModel {
    /// Combined Rankine vortex: solid-body core, potential vortex outside.
    Rankine,
    /// Burgers–Rott vortex.
    BurgersRott,
    /// Sullivan two-cell vortex.
    Sullivan,
}

impl VortexModel {
    /// Every model, in a fixed order.
    pub const ALL: [VortexModel; 3] = [
        VortexModel::Rankine,
        VortexModel::BurgersRott,
        VortexModel::Sullivan,
    ];

    /// Normalised tangential speed V̂(s) = V_t / V_tmax at s = r / R_c ≥ 0
    /// (`physics.md` §2 table):
    /// - Rankine: s for s ≤ 1, 1/s beyond;
    /// - Burgers–Rott: (1 + 1/(2α)) (1 − e^(−α s²)) / s, with
    ///   1 + 1/(2α) = 1/(1 − e^(−α));
    /// - Sullivan: H(x_m s²) / (s · H(x_m)).
    pub fn v_hat(self, s: f64) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        match self {
            VortexModel::Rankine => {
                if s <= 1.0 {
                    s
                } else {
                    1.0 / s
                }
            }
            VortexModel::BurgersRott => {
                // 1/(1 − e^(−α)) = 1 + 1/(2α) at the root α; this form
                // gives V̂(1) = 1 to rounding with the 10-digit constant.
                let a = BURGERS_ROTT_ALPHA;
                (-a * s * s).exp_m1() / ((-a).exp_m1() * s)
            }
            VortexModel::Sullivan => {
                let table = sullivan();
                table.h(table.x_m * s * s) / (s * table.h_x_m)
            }
        }
    }
}

/// Grid step of the Sullivan table (`physics.md` §2: step ≤ 0.005).
const SULLIVAN_STEP: f64 = 0.005;
/// Upper end of the integration (`physics.md` §2: up to x = 60).
const SULLIVAN_X_END: f64 = 60.0;
/// Beyond this x, H(x) = H(∞) to better than 1e-11 relative (`physics.md` §2).
const SULLIVAN_X_FLAT: f64 = 40.0;

/// Sullivan's H(x) = ∫₀ˣ exp(−t + 3 Ein(t)) dt and Ein(x) = ∫₀ˣ (1 − e^(−τ))/τ dτ,
/// tabulated once by RK4 on the pair (Ein, H) and read by cubic Hermite
/// interpolation with the analytic derivatives.
#[derive(Debug)]
pub struct SullivanTable {
    ein: Vec<f64>,
    h: Vec<f64>,
    /// H(∞), taken as H(60).
    pub h_inf: f64,
    /// x_m, where H(x)/√x is maximal (2x H′(x) = H(x)): the core radius.
    pub x_m: f64,
    /// H(x_m).
    pub h_x_m: f64,
}

/// The Sullivan table, built on first use.
pub fn sullivan() -> &'static SullivanTable {
    static TABLE: LazyLock<SullivanTable> = LazyLock::new(SullivanTable::build);
    &TABLE
}

/// Ein′(x) = (1 − e^(−x))/x, with its limit 1 at x = 0.
fn ein_prime(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x }
}

/// H′(x) = exp(−x + 3 Ein(x)).
fn h_prime(x: f64, ein: f64) -> f64 {
    (-x + 3.0 * ein).exp()
}

impl SullivanTable {
    fn build() -> Self {
        let n = (SULLIVAN_X_END / SULLIVAN_STEP).round() as usize;
        let step = SULLIVAN_STEP;
        let mut ein = Vec::with_capacity(n + 1);
        let mut h = Vec::with_capacity(n + 1);
        let (mut e, mut hv) = (0.0_f64, 0.0_f64);
        ein.push(e);
        h.push(hv);
        for i in 0..n {
            let x = i as f64 * step;
            // RK4 on (Ein, H): Ein′ depends on x only, H′ on x and Ein.
            let k1e = ein_prime(x);
            let k1h = h_prime(x, e);
            let k2e = ein_prime(x + 0.5 * step);
            let k2h = h_prime(x + 0.5 * step, e + 0.5 * step * k1e);
            let k3e = k2e;
            let k3h = h_prime(x + 0.5 * step, e + 0.5 * step * k2e);
            let k4e = ein_prime(x + step);
            let k4h = h_prime(x + step, e + step * k3e);
            e += step / 6.0 * (k1e + 2.0 * k2e + 2.0 * k3e + k4e);
            hv += step / 6.0 * (k1h + 2.0 * k2h + 2.0 * k3h + k4h);
            ein.push(e);
            h.push(hv);
        }
        let h_inf = hv;
        let mut table = SullivanTable {
            ein,
            h,
            h_inf,
            x_m: f64::NAN,
            h_x_m: f64::NAN,
        };
        table.x_m = table.find_x_m();
        table.h_x_m = table.h(table.x_m);
        table
    }

    /// Root of 2x H′(x) − H(x) on [5, 8] by bisection to machine precision;
    /// this is where V̂ = H(x)/√x·const peaks.
    fn find_x_m(&self) -> f64 {
        let g = |x: f64| 2.0 * x * h_prime(x, self.ein(x)) - self.h(x);
        let (mut lo, mut hi) = (5.0_f64, 8.0_f64);
        debug_assert!(g(lo) > 0.0 && g(hi) < 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Node index and position within [x_i, x_i + step] of x ∈ [0, 60].
    fn locate(&self, x: f64) -> (usize, f64) {
        let last = self.h.len() - 2;
        let i = ((x / SULLIVAN_STEP).floor() as usize).min(last);
        (i, x - i as f64 * SULLIVAN_STEP)
    }

    /// Ein(x) for x ≥ 0 (cubic Hermite between the RK4 nodes).
    pub fn ein(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, SULLIVAN_X_END);
        let (i, dx) = self.locate(x);
        let x0 = i as f64 * SULLIVAN_STEP;
        hermite(
            dx,
            self.ein[i],
            self.ein[i + 1],
            ein_prime(x0),
            ein_prime(x0 + SULLIVAN_STEP),
        )
    }

    /// H(x) for x ≥ 0; H(∞) beyond x = 40 (`physics.md` §2).
    pub fn h(&self, x: f64) -> f64 {
        if x > SULLIVAN_X_FLAT {
            return self.h_inf;
        }
        let x = x.max(0.0);
        let (i, dx) = self.locate(x);
        let x0 = i as f64 * SULLIVAN_STEP;
        hermite(
            dx,
            self.h[i],
            self.h[i + 1],
            h_prime(x0, self.ein[i]),
            h_prime(x0 + SULLIVAN_STEP, self.ein[i + 1]),
        )
    }
}

/// Cubic Hermite interpolation on one table interval of width `SULLIVAN_STEP`,
/// at offset `dx` from its left node.
fn hermite(dx: f64, y0: f64, y1: f64, d0: f64, d1: f64) -> f64 {
    let h = SULLIVAN_STEP;
    let t = dx / h;
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * h * d0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * h * d1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cubic Hermite interpolation is exact for cubics (any textbook).
    #[test]
    fn hermite_is_exact_for_a_cubic() {
        let f = |x: f64| 2.0 * x * x * x - x * x + 3.0 * x - 1.0;
        let df = |x: f64| 6.0 * x * x - 2.0 * x + 3.0;
        let (x0, x1) = (1.0, 1.0 + SULLIVAN_STEP);
        for k in 0..=10 {
            let dx = k as f64 * SULLIVAN_STEP / 10.0;
            let y = hermite(dx, f(x0), f(x1), df(x0), df(x1));
            assert!((y - f(x0 + dx)).abs() < 1e-13);
        }
    }

    /// H′ = exp(−x + 3 Ein) and Ein′ = (1 − e^(−x))/x hold on the table
    /// (central differences, physics.md §2 definitions).
    #[test]
    fn table_satisfies_its_differential_equations() {
        let t = sullivan();
        let h = 1e-4;
        for x in [0.3, 1.7, 4.2, 9.9, 25.0] {
            let dh = (t.h(x + h) - t.h(x - h)) / (2.0 * h);
            let de = (t.ein(x + h) - t.ein(x - h)) / (2.0 * h);
            assert!((dh - h_prime(x, t.ein(x))).abs() < 1e-7 * (1.0 + dh.abs()));
            assert!((de - ein_prime(x)).abs() < 1e-7);
        }
    }

    /// V̂(0) = 0 for every model (physics.md §2).
    #[test]
    fn zero_on_the_axis() {
        for model in VortexModel::ALL {
            assert_eq!(model.v_hat(0.0), 0.0);
            assert!(model.v_hat(1e-12).abs() < 1e-11);
        }
    }
}
