//! The quasi-static response to an encounter: the 42-DOF model's static
//! equilibrium under the encounter's loads L(t) at each instant of the pass,
//! as if the vortex passed infinitely slowly through the same load history.
//!
//! Its largest D over the pass, D_qs, splits the paper's dynamic
//! amplification factor (eq. 11) into a part of the loads and a part of the
//! car's dynamics, exactly:
//!
//! ```text
//! DAF = D_max / D_S = (D_qs / D_S) · (D_max / D_qs)
//!                      load factor    dynamic factor
//! ```
//!
//! The load factor is how much more the encounter's worst instant loads the
//! car than the steady wind of V_max at 90° does (wind field, coefficients,
//! yaw angle); the dynamic factor is what the car's inertia, suspension and
//! damping add over its own static response to that history (the exposure
//! time and the rise time of the loads against the car's modes). The
//! parameter study uses it to say whether a finding of the paper that this
//! product does not reproduce differs in the loads or in the dynamics.
//!
//! D is that of `physics.md` §6 without the filter (an equilibrium has no
//! dynamics to filter): 1 − P/P₀ of the worst wheel.
//!
//! The equilibrium is the standing car's (V = 0, the wheels stick on their
//! low-speed tangential spring), as in `vehicle-model.md` V4; the loads L(t)
//! carry the running speed through the relative wind. At running speed the
//! lateral wheel–rail forces are creep forces of the motion and a static
//! solve stalls just above the equilibrium tolerance; the wheel loads come
//! from the roll balance of the loads, gravity and the suspension in both.
//! Under a steady wind, D_qs equals the settled D_S of the running car to
//! within 1 % (tested). Pure: no I/O.

use crate::physics::aero::StripCar;
use crate::physics::coefficients::{CoefficientSet, Structure};
use crate::physics::encounter::{Encounter, Kinematics};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::simulation::{EncounterError, EncounterSettings, prepare};
use crate::physics::vehicle::equilibrium::Follower;

/// Samples of L(t) per R_c/V_r, the time the vortex centre takes to move one
/// core radius relative to the car: D_qs(t) varies on that scale, and a
/// smooth peak sampled at a twentieth of its width is found to about 10⁻³
/// of its value (the sampling error of a parabola's top, (Δ/w)²/8 ≈ 3·10⁻⁴;
/// tested against twice as many samples).
pub const SAMPLES_PER_CORE_TIME: f64 = 20.0;
/// At most this many samples over a pass.
pub const MAX_SAMPLES: usize = 20_000;

/// The largest quasi-static D over the pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuasiStatic {
    /// D_qs: the largest 1 − P/P₀ of any wheel over the pass.
    pub d_max: f64,
    /// Time of D_qs, s (t = 0: closest approach).
    pub t_s: f64,
    /// Wheel of D_qs, 2·(axle − 1) + (0 left, 1 right).
    pub wheel: usize,
    /// The largest residual force or moment of an accepted equilibrium, N or N·m.
    pub max_residual: f64,
}

/// The quasi-static response of `stock` to `encounter` (the coefficient set
/// `coefficients`, else the vehicle's for `structure`), sampled over the
/// simulation's window at [`SAMPLES_PER_CORE_TIME`] per R_c/V_r. A steady
/// encounter is one equilibrium. Fails like the simulation on bad input,
/// and with [`EncounterError::Numerical`] where no equilibrium is found
/// (loads beyond static overturning, or Newton failing).
pub fn quasi_static_response(
    stock: &RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&CoefficientSet>,
) -> Result<QuasiStatic, EncounterError> {
    quasi_static_response_sampled(
        stock,
        encounter,
        structure,
        coefficients,
        SAMPLES_PER_CORE_TIME,
    )
}

/// [`quasi_static_response`] with `samples_per_core_time` samples per
/// R_c/V_r (the sampling convergence test uses more).
pub fn quasi_static_response_sampled(
    stock: &RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&CoefficientSet>,
    samples_per_core_time: f64,
) -> Result<QuasiStatic, EncounterError> {
    let p = prepare(
        stock,
        encounter,
        structure,
        coefficients,
        &EncounterSettings::default(),
    )?;
    let car = StripCar::new(p.coefficients, encounter.air_density_kg_m3, p.strips);
    let times = sample_times(&p.kin, &car, encounter.core_radius_m, samples_per_core_time);
    let vehicle = p.vehicle.with_speed(0.0)?;
    let p0 = vehicle.static_equilibrium()?.wheel_loads();
    let mut follower = Follower::new(&vehicle);
    let mut best = QuasiStatic {
        d_max: f64::NEG_INFINITY,
        t_s: 0.0,
        wheel: 0,
        max_residual: 0.0,
    };
    for t in times {
        let eq = follower.solve(&p.kin.loads(&car, t))?;
        best.max_residual = best.max_residual.max(eq.residual);
        let loads = eq.wheel_loads();
        for (w, (p, p0)) in loads.iter().zip(&p0).enumerate() {
            let d = 1.0 - p / p0;
            if d > best.d_max {
                (best.d_max, best.t_s, best.wheel) = (d, t, w);
            }
        }
    }
    Ok(best)
}

/// t_start + k·Δt up to t_end, Δt = (R_c/V_r)/`per_core_time` (at most
/// [`MAX_SAMPLES`] samples); t = 0 alone for a steady encounter.
fn sample_times(
    kin: &Kinematics,
    car: &StripCar,
    core_radius: f64,
    per_core_time: f64,
) -> Vec<f64> {
    if kin.is_steady() {
        return vec![0.0];
    }
    let window = kin.time_window(car);
    let core_time = core_radius / kin.relative_speed();
    let span = window.t_end - window.t_start;
    let n = ((span / core_time * per_core_time).ceil() as usize).clamp(1, MAX_SAMPLES);
    (0..=n)
        .map(|k| window.t_start + span * k as f64 / n as f64)
        .collect()
}
