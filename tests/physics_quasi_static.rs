//! The quasi-static response to an encounter (`physics::quasi_static`):
//! the 42-DOF model's static equilibrium under the encounter's loads at each
//! instant. Its limits (a steady wind; a slow vortex), its symmetry, and the
//! equilibrium follower against a fresh Newton solve.

use tornado_guard::physics::aero::{StripCar, strip_count};
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::encounter::Encounter;
use tornado_guard::physics::quasi_static::{
    SAMPLES_PER_CORE_TIME, quasi_static_response, quasi_static_response_sampled,
};
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::simulation::{EncounterSettings, simulate_encounter};
use tornado_guard::physics::vehicle::Vehicle;
use tornado_guard::physics::vehicle::equilibrium::{Follower, solve};

fn stock() -> RollingStock {
    serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap()
}

fn table2() -> Encounter {
    serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap()
}

fn d_qs(e: &Encounter) -> f64 {
    quasi_static_response(&stock(), e, Structure::Flat, None)
        .unwrap()
        .d_max
}

/// The steady limit: c_t = 1 makes the encounter the uniform wind of V_max
/// from ψ = 90° (`physics.md` §3), the wind of D_S. Its quasi-static D is
/// the equilibrium under those steady loads, so it must equal the running
/// car's settled D_S from the simulation, but for the creep forces of the
/// running car, which the standing equilibrium does not have: 0.5 % at
/// 120 km/h for this car; standing, they agree to 10⁻⁵ (0.410825 against
/// 0.410827, too slow a run for the suite at the 0.1 ms standing step).
#[test]
fn a_steady_wind_gives_the_settled_steady_response() {
    let settings = EncounterSettings {
        step_s: Some(2e-3),
        ..Default::default()
    };
    let mut e = table2();
    e.c_t = Some(1.0);
    e.psi_deg = 90.0;
    let d_s = simulate_encounter(&stock(), &e, Structure::Flat, None, &settings)
        .unwrap()
        .d_s
        .d
        .wheel;
    let qs = d_qs(&e);
    assert!(
        (qs / d_s - 1.0).abs() <= 0.01,
        "D_qs {qs} against D_S {d_s}"
    );
}

/// The slow limit: a large vortex (R_c = 80 m: the loads rise over
/// R_c/V_r ≈ 2.2 s, against the 1.46 s period of the car's lower sway mode)
/// loads the car nearly quasi-statically, so the dynamic D_max is its D_qs
/// within 1 % (`vehicle-model.md` V10: DAF → 1 for a rise of 3 s and more).
/// A small one (R_c = 10 m, 0.27 s) does not: its D_max is well above D_qs.
#[test]
fn a_slow_vortex_is_quasi_static_and_a_fast_one_is_not() {
    let settings = EncounterSettings {
        step_s: Some(2e-3),
        ..Default::default()
    };
    let ratio = |core_radius_m: f64| {
        let mut e = table2();
        e.core_radius_m = core_radius_m;
        e.c_t = Some(0.5);
        e.psi_deg = 90.0;
        e.y_m = 0.0;
        let r = simulate_encounter(&stock(), &e, Structure::Flat, None, &settings).unwrap();
        r.d_max.filtered.wheel / d_qs(&e)
    };
    let slow = ratio(80.0);
    assert!((slow - 1.0).abs() < 0.01, "R_c 80 m: D_max/D_qs = {slow}");
    let fast = ratio(10.0);
    assert!(fast > 1.3, "R_c 10 m: D_max/D_qs = {fast}");
}

/// Mirror symmetry (σ, y, ψ) → (−σ, −y, −ψ) mirrors the loads
/// (`validation.md` §2) and the symmetric car: the same D_qs on a wheel of
/// the other side.
#[test]
fn mirror_symmetry_swaps_the_side() {
    let mut e = table2();
    let a = quasi_static_response(&stock(), &e, Structure::Flat, None).unwrap();
    e.rotation = -e.rotation;
    e.y_m = -e.y_m;
    e.psi_deg = -e.psi_deg;
    let b = quasi_static_response(&stock(), &e, Structure::Flat, None).unwrap();
    assert!((a.d_max - b.d_max).abs() < 1e-6, "{a:?} vs {b:?}");
    assert_ne!(a.wheel % 2, b.wheel % 2, "the other side");
    assert!((a.t_s - b.t_s).abs() < 1e-9);
    assert!(a.d_max > 0.5 && a.d_max < 1.0, "a real load: {a:?}");
}

/// The follower (chord iterations from the previous solution) gives the
/// equilibrium a fresh Newton solve gives, at every instant of a pass.
#[test]
fn the_follower_finds_the_equilibrium_newton_finds() {
    let stock = stock();
    let e = table2();
    let kin = e.kinematics().unwrap();
    let set = stock.coefficients(Structure::Flat).unwrap();
    let car = StripCar::new(
        set,
        e.air_density_kg_m3,
        strip_count(set.reference_length_m, e.core_radius_m),
    );
    let vehicle = Vehicle::from_rolling_stock(&stock)
        .unwrap()
        .with_load_reference_height(set.moment_reference_height_m);
    let p0 = vehicle.design_wheel_load();
    let mut follower = Follower::new(&vehicle);
    for k in 0..=120 {
        let t = -3.0 + 0.05 * k as f64;
        let loads = kin.loads(&car, t);
        let followed = follower.solve(&loads).unwrap().wheel_loads();
        if k % 10 == 0 {
            let fresh = solve(&vehicle, &loads).unwrap().wheel_loads();
            for (a, b) in followed.iter().zip(&fresh) {
                assert!(
                    (a - b).abs() < 1e-6 * p0,
                    "t {t}: {followed:?} vs {fresh:?}"
                );
            }
        }
    }
    assert!(
        follower.refreshes() < 60,
        "the chord iterations do most of the work: {} Jacobians for 121 solves",
        follower.refreshes()
    );
}

/// A stationary vortex (c_t = 0) of R_c = 20 m on the basic crossing loads
/// the standing equilibrium until a wheel's tangential force reaches its
/// friction limit: Newton then stalls at a floor of a fraction of a newton
/// in a wheelset's spin moment (0.285 N here, just above the strict 10⁻⁶ W
/// of the gravity equilibrium). The follower accepts the floor up to 10⁻⁵ W
/// and says how large it was; the wheel loads do not depend on it.
#[test]
fn a_saturated_wheel_leaves_a_reported_floor() {
    let mut e = table2();
    e.core_radius_m = 20.0;
    e.c_t = Some(0.0);
    e.psi_deg = 90.0;
    e.y_m = 0.0;
    let qs = quasi_static_response(&stock(), &e, Structure::Flat, None).unwrap();
    let weight = 9.80665 * (18_000.0 + 2.0 * 5_500.0);
    assert!(qs.max_residual <= 1e-5 * weight, "{qs:?}");
    assert!(qs.d_max > 0.6 && qs.d_max < 1.0, "{qs:?}");
}

/// The sampling finds the peak: twice as many samples of L(t) move D_qs
/// of the Table 2 encounter and of a small fast vortex by less than 10⁻³.
#[test]
fn the_sampling_finds_the_peak() {
    let mut small = table2();
    small.core_radius_m = 10.0;
    for e in [table2(), small] {
        let at = |n: f64| {
            quasi_static_response_sampled(&stock(), &e, Structure::Flat, None, n)
                .unwrap()
                .d_max
        };
        let (coarse, fine) = (at(SAMPLES_PER_CORE_TIME), at(2.0 * SAMPLES_PER_CORE_TIME));
        assert!(
            (coarse - fine).abs() < 1e-3 * fine,
            "R_c {}: {coarse} against {fine}",
            e.core_radius_m
        );
    }
}
