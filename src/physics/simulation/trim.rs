//! The trimmed span of an encounter ([`Span::Trimmed`](super::Span)): where
//! the loads first and last differ from their values at the window's ends.
//!
//! Before the first time the loads differ from their window-start value by
//! more than [`TRIM_LOAD_FRACTION`] of their scale they vary slowly, and a
//! car settled on them follows them quasi-statically; the run therefore
//! starts there from the car following them (its steady state under those
//! loads, moving as the loads move: `equilibrium::following_state`) instead
//! of settling on the window-start loads and running through the approach.
//! After the last time they differ from their window-end value by as much,
//! [`TRIM_TAIL_S`] of free motion ends the run.

use super::settings::{TRIM_LOAD_FRACTION, TRIM_TAIL_S};
use crate::physics::aero::{Loads, StripCar};
use crate::physics::encounter::{Kinematics, TimeWindow};

/// Samples of the scan per core-radius crossing time R_c / V_r.
const SCAN_PER_CORE_TIME: f64 = 20.0;

/// The trimmed pass [t_a, t_b] within `window` (t = 0 at closest approach):
/// the loads are scanned every R_c / (20 V_r); t_a is the scan point before
/// the first one whose loads differ from L(t_start) by more than
/// [`TRIM_LOAD_FRACTION`] of the scale, t_b is [`TRIM_TAIL_S`] after the
/// scan point after the last one that differs from L(t_end) by as much,
/// both within the window. Loads that never differ by as much from one end
/// put that end at ∓`TRIM_TAIL_S` about closest approach.
pub(super) fn trimmed_span(kin: &Kinematics, car: &StripCar, window: &TimeWindow) -> (f64, f64) {
    let dt = kin.vortex.spec.core_radius / (SCAN_PER_CORE_TIME * kin.relative_speed());
    let n = ((window.t_end - window.t_start) / dt).ceil().max(1.0) as usize;
    let times: Vec<f64> = (0..=n)
        .map(|k| (window.t_start + k as f64 * dt).min(window.t_end))
        .collect();
    let loads: Vec<Loads> = times.iter().map(|&t| kin.loads(car, t)).collect();
    let far = car.loads(&kin.far_field(), kin.train_speed, 0.0);
    let scale = kin.load_scale(car, &far);
    let differs = |l: &Loads, from: &Loads| l.deviation_from(from, &scale) > TRIM_LOAD_FRACTION;
    let first = loads.iter().position(|l| differs(l, &loads[0]));
    let last = loads.iter().rposition(|l| differs(l, &loads[n]));
    let a = first.map_or(-TRIM_TAIL_S, |f| times[f.saturating_sub(1)]);
    let b = last.map_or(TRIM_TAIL_S, |l| times[(l + 1).min(n)] + TRIM_TAIL_S);
    let a = a.max(window.t_start);
    (a, b.min(window.t_end).max(a))
}
