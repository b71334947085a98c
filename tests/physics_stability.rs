//! The RK4 step limit of a car (`physics::vehicle::stability`,
//! `docs/vehicle-model.md` §2 "Step size"), checked against what it
//! claims: the limit is set by the car's own modes, it follows the creep's
//! 1/max(V, V_r), and a step just beyond it makes the linearised car's free
//! vibration grow while a step just below it does not. The car is the
//! shipped commuter lead car (`data/rolling-stock/commuter-lead-car.json`).

use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::vehicle::bodies::{N_DOF, N_STATE, State};
use tornado_guard::physics::vehicle::integrate::rk4_step;
use tornado_guard::physics::vehicle::stability::{StepLimit, rk4_step_limit};
use tornado_guard::physics::vehicle::{Loads, Vehicle, modes};

fn commuter(speed_kmh: f64) -> Vehicle {
    let stock: RollingStock =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap();
    Vehicle::from_rolling_stock(&stock)
        .unwrap()
        .with_speed(speed_kmh / 3.6)
        .unwrap()
}

fn limit(vehicle: &Vehicle) -> StepLimit {
    let eq = vehicle.static_equilibrium().unwrap();
    rk4_step_limit(vehicle, &eq).expect("the eigenvalues converge")
}

/// Running, the limit is set by the fastest oscillation, the wheelset on
/// its contact springs: its frequency is the top mode of the undamped modal
/// analysis (`modes::analyse`, an independent computation from the
/// stiffness and mass matrices) within 1 %, and the limit lies between
/// 2√2/|λ| (RK4's extent on the imaginary axis, reached undamped) and
/// 2.95/|λ| (the farthest its stability region reaches).
#[test]
fn the_running_limit_is_the_wheel_on_rail_mode() {
    let car = commuter(120.0);
    let l = limit(&car);
    let eq = car.static_equilibrium().unwrap();
    let top = modes::analyse(&car, &eq).modes.last().unwrap().frequency_hz;
    let f = l.eigenvalue.im.abs() / std::f64::consts::TAU;
    assert!((f / top - 1.0).abs() < 0.01, "{f} Hz against {top} Hz");
    let r = l.eigenvalue.norm();
    assert!(
        l.max_step_s > 8f64.sqrt() / r && l.max_step_s < 2.95 / r,
        "{l:?}"
    );
    assert!(l.mode().contains("190 Hz"), "{}", l.mode());
}

/// Slow, the limit is a non-oscillating creep mode: the creep forces are
/// f·(slip velocity)/max(V, V_r) (`vehicle-model.md` §2), a damping that
/// falls as 1/max(V, V_r). Below V_r = 2 m/s the limit does not change with
/// speed; above, λ·max(V, V_r) is the same at 10 and 40 km/h within 1 %.
#[test]
fn the_slow_limit_follows_the_creep() {
    let (standing, walking) = (limit(&commuter(0.0)), limit(&commuter(5.0)));
    assert_eq!(standing.eigenvalue.im, 0.0);
    assert!((standing.max_step_s / walking.max_step_s - 1.0).abs() < 1e-3);
    let (slow, faster) = (limit(&commuter(10.0)), limit(&commuter(40.0)));
    let (a, b) = (
        -slow.eigenvalue.re * 10.0 / 3.6,
        -faster.eigenvalue.re * 40.0 / 3.6,
    );
    assert!((a / b - 1.0).abs() < 0.01, "{a} against {b}");
    let ratio = faster.max_step_s / slow.max_step_s;
    assert!((ratio / 4.0 - 1.0).abs() < 0.01, "{ratio}");
}

/// The largest velocity deviation from the equilibrium after `steps` RK4
/// steps of `h` of the unloaded car, started from a small deterministic
/// perturbation of every coordinate and rate (1e-9 m, rad, m/s, rad/s).
fn free_vibration(car: &Vehicle, h: f64, steps: usize) -> f64 {
    let eq = car.static_equilibrium().unwrap();
    let unloaded = |_t: f64| Loads::default();
    let mut y: State = eq.state;
    for i in 0..N_STATE {
        y[i] += 1e-9 * ((i * 7919 % 13) as f64 / 6.0 - 1.0);
    }
    for k in 0..steps {
        let (f, snap) = car.derivative(&y, &Loads::default());
        y = rk4_step(car, &unloaded, k as f64 * h, &y, (&f, &snap), h).0;
        car.rebase_spin(&mut y);
    }
    (N_DOF..N_STATE)
        .map(|i| (y[i] - eq.state[i]).abs())
        .fold(
            0.0,
            |a, x| if x.is_nan() { f64::INFINITY } else { a.max(x) },
        )
}

/// The limit is where RK4 turns unstable for the nonlinear car too, from
/// the same perturbation over 2 000 steps: at 0.95 of the limit the
/// velocities stay within 2× of a run at half the limit (the perturbation
/// shared out among the car's modes), at 1.05 of it they grow more than
/// 10³× beyond, standing (the creep mode) and at 120 km/h (the contact mode).
#[test]
fn a_step_beyond_the_limit_grows_and_one_below_does_not() {
    for speed_kmh in [0.0, 120.0] {
        let car = commuter(speed_kmh);
        let h = limit(&car).max_step_s;
        let reference = free_vibration(&car, 0.5 * h, 2_000);
        let below = free_vibration(&car, 0.95 * h, 2_000);
        let beyond = free_vibration(&car, 1.05 * h, 2_000);
        let at = format!(
            "{speed_kmh} km/h: {reference:e} at h_max/2, {below:e} at 0.95 h_max, {beyond:e} at 1.05 h_max"
        );
        assert!(below < 2.0 * reference, "{at}");
        assert!(beyond > 1e3 * reference, "{at}");
    }
}
