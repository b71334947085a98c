//! The largest RK4 step a car allows (`vehicle-model.md` §2, step size).
//!
//! RK4 applied to ẏ = λ y multiplies y by the stability function
//! R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, z = hλ, at each step: a mode is
//! integrated stably while |R(hλ)| ≤ 1. The car's λ are the eigenvalues of
//! the Jacobian J = ∂f/∂y of its 84 first-order equations at the static
//! equilibrium, by central differences, with the dampers and the creep at
//! the car's running speed. Its step limit is the smallest, over the modes
//! that decay or oscillate undamped, of the first h along the ray hλ where
//! |R| exceeds 1: 2√2/ω for an undamped mode λ = iω, 2.785/|λ| for a real
//! decay (the creep of a standing wheelset). A mode that grows in the
//! physics itself (Re λ > 0, e.g. hunting above its critical speed) is no
//! limit of the step and is left out.
//!
//! A step beyond the limit is not run: between the limit and the point
//! where the run blows up, RK4 returns wheel loads that are wrong but
//! finite (at 5 ms the Table 2 encounter showed lift-off on every wheel).
//! The limit is a necessary condition only. The linearisation at rest
//! knows nothing of a flange or bump-stop contact entered later; their
//! springs are far softer than the wheel–rail contact, whose vertical mode
//! sets the limit of a running car. The run's runaway checks still apply.

use super::Vehicle;
use super::bodies::{N_STATE, State};
use super::equilibrium::Equilibrium;
use crate::physics::aero::Loads;
use nalgebra::{Complex, DMatrix, Schur};

/// Central-difference step of the Jacobian (m, rad, m/s, rad/s).
const FD_STEP: f64 = 1e-7;
/// Eigenvalues below this magnitude (s⁻¹) are free or cyclic coordinates
/// (the spin angle, the held longitudinal motion): no limit of the step.
const FREE_EIGENVALUE: f64 = 1e-3;
/// A real part up to this fraction of |λ| above zero is the differences'
/// noise on an undamped mode, taken as neutral; more is a growing mode.
const NEUTRAL_REAL_PART: f64 = 1e-6;
/// Convergence tolerance and iteration bound of nalgebra's Schur
/// decomposition. It has no exceptional shifts and stalls now and then on
/// the car's repeated eigenvalues (four equal wheelsets): at machine
/// epsilon the standing Shinkansen car's did not converge in 10⁵
/// iterations. At 1e-10 (of ‖J‖, far below the accuracy a step limit
/// needs) the balanced matrix, or else the plain one, converged for both
/// shipped cars at every speed from 0 to 360 km/h.
const SCHUR_TOLERANCE: f64 = 1e-10;
const SCHUR_ITERATIONS: usize = 10_000;
/// |z| beyond which no z is in RK4's stability region (its boundary
/// reaches |z| ≈ 2.9 at most).
const REGION_RADIUS: f64 = 4.0;

/// The step limit of a car and the mode that sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimit {
    /// The largest stable RK4 step, s.
    pub max_step_s: f64,
    /// The eigenvalue λ of the limiting mode, s⁻¹.
    pub eigenvalue: Complex<f64>,
}

impl StepLimit {
    /// The limiting mode in words: its frequency, or its decay rate when
    /// it does not oscillate.
    pub fn mode(&self) -> String {
        let (re, im) = (self.eigenvalue.re, self.eigenvalue.im.abs());
        if im > re.abs() {
            format!(
                "a mode at {:.0} Hz (damping ratio {:.3})",
                im / std::f64::consts::TAU,
                -re / self.eigenvalue.norm()
            )
        } else {
            format!("a non-oscillating mode decaying at {:.3e} s⁻¹", -re)
        }
    }
}

/// |R(z)| of RK4's stability function R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
pub fn rk4_amplification(z: Complex<f64>) -> f64 {
    (Complex::new(1.0, 0.0) + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))).norm()
}

/// The largest t with |R(t·d)| ≤ 1 on [0, t] for a direction d (|d| = 1,
/// Re d ≤ 0): a scan for the first t where |R| exceeds 1, refined by
/// bisection to 1e-12. 2√2 for d = i, 2.7853 for d = −1.
pub fn rk4_stable_extent(d: Complex<f64>) -> f64 {
    const SCAN: f64 = 1e-3;
    let outside = |t: f64| rk4_amplification(d * t) > 1.0;
    let mut hi = SCAN;
    while !outside(hi) && hi < REGION_RADIUS {
        hi += SCAN;
    }
    let mut lo = hi - SCAN;
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if outside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// J = ∂f/∂y of the car's first-order equations at `state`, unloaded
/// (central differences, [`FD_STEP`]).
pub fn jacobian(vehicle: &Vehicle, state: &State) -> DMatrix<f64> {
    let loads = Loads::default();
    let mut j = DMatrix::zeros(N_STATE, N_STATE);
    for c in 0..N_STATE {
        let (mut yp, mut ym) = (*state, *state);
        yp[c] += FD_STEP;
        ym[c] -= FD_STEP;
        let col = (vehicle.derivative(&yp, &loads).0 - vehicle.derivative(&ym, &loads).0)
            / (2.0 * FD_STEP);
        j.set_column(c, &col);
    }
    j
}

/// D⁻¹ A D with the diagonal D (powers of two, so exact) that makes each
/// row's and column's off-diagonal sums alike: the balancing of LAPACK's
/// `gebal` (Parlett and Reinsch 1969). It keeps the eigenvalues and evens
/// out J's scales (1 in the position rows, up to 10⁶ s⁻² in the others).
pub fn balanced(mut a: DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut changed = true;
    while changed {
        changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&k| k != i).map(|k| a[(k, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&k| k != i).map(|k| a[(i, k)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut f, mut cf, mut rf) = (1.0, c, r);
            while cf < rf / 2.0 {
                (f, cf, rf) = (f * 2.0, cf * 2.0, rf / 2.0);
            }
            while cf > rf * 2.0 {
                (f, cf, rf) = (f / 2.0, cf / 2.0, rf * 2.0);
            }
            if cf + rf < 0.95 * (c + r) {
                changed = true;
                a.row_mut(i).unscale_mut(f);
                a.column_mut(i).scale_mut(f);
            }
        }
    }
    a
}

/// The RK4 step limit of `vehicle` at its running speed, linearised at the
/// static equilibrium `eq`; None when the eigenvalues do not converge (or,
/// which no car on springs gives, when no mode limits the step).
pub fn rk4_step_limit(vehicle: &Vehicle, eq: &Equilibrium) -> Option<StepLimit> {
    let j = jacobian(vehicle, &eq.state);
    let schur = Schur::try_new(balanced(j.clone()), SCHUR_TOLERANCE, SCHUR_ITERATIONS)
        .or_else(|| Schur::try_new(j, SCHUR_TOLERANCE, SCHUR_ITERATIONS))?;
    schur
        .complex_eigenvalues()
        .iter()
        .filter_map(|&lambda| {
            let r = lambda.norm();
            if r < FREE_EIGENVALUE || lambda.re > NEUTRAL_REAL_PART * r {
                return None;
            }
            let d = Complex::new(lambda.re.min(0.0), lambda.im) / r;
            Some(StepLimit {
                max_step_s: rk4_stable_extent(d) / r,
                eigenvalue: lambda,
            })
        })
        .min_by(|a, b| a.max_step_s.total_cmp(&b.max_step_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The imaginary-axis extent of RK4's region is 2√2: |R(iy)|² =
    /// 1 − y⁶/72 + y⁸/576, which is 1 again at y² = 8.
    #[test]
    fn undamped_extent_is_two_root_two() {
        let t = rk4_stable_extent(Complex::new(0.0, 1.0));
        assert!((t - 8f64.sqrt()).abs() < 1e-9, "{t}");
        assert!((rk4_stable_extent(Complex::new(0.0, -1.0)) - t).abs() < 1e-12);
    }

    /// The real extent is the positive root of R(−t) = 1, t = 2.785293563405…
    /// (the well-known real stability interval of RK4, [−2.785, 0]; R(−t)
    /// stays positive, so it never reaches −1).
    #[test]
    fn real_extent_is_the_root_of_r_equals_one() {
        let t = rk4_stable_extent(Complex::new(-1.0, 0.0));
        assert!((t - 2.785_293_563_405_282).abs() < 1e-9, "{t}");
        let r = 1.0 - t + t * t / 2.0 - t.powi(3) / 6.0 + t.powi(4) / 24.0;
        assert!((r - 1.0).abs() < 1e-9, "{r}");
    }

    /// Balancing is a similarity: the eigenvalues stay (here of a 2×2 with
    /// entries of very different size, λ = ±i·10³), the off-diagonal sums
    /// become alike.
    #[test]
    fn balancing_keeps_the_eigenvalues() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e6, 0.0]);
        let b = balanced(a);
        assert!(
            b[(0, 1)].abs() / b[(1, 0)].abs() > 0.25 && b[(0, 1)].abs() / b[(1, 0)].abs() < 4.0
        );
        let eig = Schur::new(b).complex_eigenvalues();
        for l in eig.iter() {
            assert!(l.re.abs() < 1e-9 && (l.im.abs() - 1e3).abs() < 1e-9, "{l}");
        }
    }

    /// Inside the region |R| < 1 (R(z) ≈ e^z for small z); the extent of a
    /// damped direction lies between the real and the imaginary ones' range
    /// and the region is symmetric about the real axis.
    #[test]
    fn amplification_near_zero_is_the_exponential() {
        let z = Complex::new(-0.01, 0.02);
        assert!((rk4_amplification(z) - z.exp().norm()).abs() < 1e-10);
        let d = Complex::new(-0.5, 0.75_f64.sqrt());
        let t = rk4_stable_extent(d);
        assert!(t > 2.5 && t < REGION_RADIUS, "{t}");
        assert_eq!(t, rk4_stable_extent(d.conj()));
    }
}
