//! The encounter simulation of the 42-DOF model (`physics.md` §3, §6):
//! a regression on the shipped Table 2 encounter, and properties that must
//! hold whatever the numbers are.

use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::encounter::{DEFAULT_AIR_DENSITY, Encounter};
use tornado_guard::physics::input::Input;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::simulation::{
    EncounterError, EncounterResult, EncounterSettings, Side, Span, SteadyMethod,
    simulate_encounter,
};
use tornado_guard::physics::vortex::VortexModel;

fn stock() -> RollingStock {
    serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap()
}

fn table2() -> Encounter {
    serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap()
}

fn run(encounter: &Encounter, settings: &EncounterSettings) -> EncounterResult {
    simulate_encounter(&stock(), encounter, Structure::Flat, None, settings).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Regression values: what this code gives for the shipped Table 2
/// encounter (`validation.md` §2 Case A) with the shipped commuter lead car
/// on flat ground, at the default step (1 ms, lift-off sub-steps of 0.1 ms),
/// after the 42-DOF model passed V1–V12. They are not from the paper (it
/// gives no D for this car); they pin the behaviour so that a change shows.
/// The tolerance (1e-6) is far below the step error (|ΔD| ≈ 2e-4 against
/// h/4) and far above rounding.
#[test]
fn table2_regression() {
    let r = run(&table2(), &EncounterSettings::default());
    let tol = 1e-6;
    let f = r.d_max.filtered;
    let u = r.d_max.unfiltered;
    let pinned = [
        ("d_max filtered wheel", f.wheel, REG_F_WHEEL),
        ("d_max filtered bogie", f.bogie, REG_F_BOGIE),
        ("d_max filtered side", f.side, REG_F_SIDE),
        ("d_max unfiltered side", u.side, REG_U_SIDE),
        ("d_s wheel", r.d_s.d.wheel, REG_DS_WHEEL),
        ("d_s side", r.d_s.d.side, REG_DS_SIDE),
        ("lift-off longest", r.lift_off.longest_s, REG_LIFT_LONGEST),
        ("simulated_s", r.simulated_s, REG_SIMULATED),
    ];
    for (what, got, want) in pinned {
        assert!(close(got, want, tol), "{what}: got {got}, pinned {want}");
    }
    // wheel lift: D = 1 exactly, the wording, on the windward (right) side
    // of a wind from the right (F_S > 0 dominant)
    assert_eq!(f.wheel, 1.0);
    assert!(r.lift_off.occurred);
    assert_eq!(r.lift_off.events.len(), REG_LIFT_EVENTS);
    assert_eq!(r.lift_off.wording, Some("wheel lift"));
    assert_eq!(r.d_max.side, Side::Right);
    assert_eq!(r.d_s.wind_from, Side::Right);
    assert!(r.lift_off.events.iter().all(|e| e.side == Side::Right));
    let daf = r.daf.unwrap();
    assert!(close(daf.wheel, f.wheel / r.d_s.d.wheel, 1e-15));
    assert!(close(daf.side, f.side / r.d_s.d.side, 1e-15));
    assert_eq!(r.strips, 20); // N = max(20, ⌈10 L / R_c⌉) = max(20, 7), physics.md §4
    assert_eq!(r.settle_s, 15.0);
    assert!(r.window.within_tolerance);
    assert_eq!(r.window.x0, 1050.0); // 35 R_c: the 2 % far-field criterion, physics.md §3
}

/// Regression pins: this model's own output (no external reference). Moved
/// when the speed hold was added (the car no longer coasts against the creep
/// running resistance, `docs/vehicle-model.md` "Long runs"): filtered side
/// 0.980409312 → 0.980464463, unfiltered side 0.994534995 → 0.994537888,
/// D_S wheel 0.768701190 → 0.768748005, D_S side 0.765030630 → 0.765032759.
const REG_F_WHEEL: f64 = 1.0;
const REG_F_BOGIE: f64 = 1.0;
const REG_F_SIDE: f64 = 0.9804644633986825;
const REG_U_SIDE: f64 = 0.9945378875379879;
const REG_DS_WHEEL: f64 = 0.7687480047211109;
const REG_DS_SIDE: f64 = 0.7650327592085564;
/// Longest lift-off (axle 2, right), s, and the number of lift-off events
/// (the front bogie's two right wheels bounce as they touch down).
const REG_LIFT_LONGEST: f64 = 0.185;
const REG_LIFT_EVENTS: usize = 10;
/// Settle 15 s + the window 2 X₀ / V_r = 2 · 1050 m / 39.0989 m/s = 53.71 s.
const REG_SIMULATED: f64 = 68.71;

/// D ≤ 1 by definition with unilateral contact (`physics.md` §6): every
/// wheel, filtered and not, and every point of the series, in an encounter
/// that lifts a wheel (Table 2).
#[test]
fn d_never_exceeds_one() {
    let settings = EncounterSettings {
        step_s: Some(2e-3),
        include_series: true,
        ..Default::default()
    };
    let r = run(&table2(), &settings);
    assert!(
        r.lift_off.occurred,
        "the case must reach D = 1 to test the bound"
    );
    for w in &r.wheels {
        assert!(w.d_max <= 1.0 && w.d_max_filtered <= 1.0, "{w:?}");
        assert!(w.min_load_n >= 0.0);
    }
    let series = r.series.unwrap();
    assert!(series.len() > 100);
    assert!(series.iter().flat_map(|p| &p.d).all(|d| *d <= 1.0));
    assert!(series.iter().any(|p| p.d.contains(&1.0)));
}

/// A quasi-steady encounter: c_t = 1 makes the "vortex" a uniform wind of
/// V_max from ψ = 90° (`physics.md` §3), the D_S wind itself; the train at
/// the same V_v. After the settle the encounter's D_max can exceed the
/// settled mean only by the residual oscillation: DAF = 1 within 0.5 %
/// (1.0007 here; it was 1.016 with a 2 s hold, see `SETTLE_HOLD_S`).
#[test]
fn daf_is_one_for_a_quasi_steady_encounter() {
    let mut e = table2();
    e.c_t = Some(1.0);
    e.psi_deg = 90.0;
    e.v_max_ms = 25.0;
    let r = run(&e, &EncounterSettings::default());
    assert_eq!(r.d_s.wind_from, Side::Right);
    let daf = r.daf.unwrap();
    for (what, x) in [
        ("wheel", daf.wheel),
        ("bogie", daf.bogie),
        ("side", daf.side),
    ] {
        assert!(close(x, 1.0, 0.005), "DAF {what} = {x}");
    }
    assert!(r.d_s.d.wheel > 0.3, "a real load: D_S = {:?}", r.d_s.d);
}

/// Mirror symmetry (σ, y, ψ) → (−σ, −y, −ψ) mirrors the loads
/// (`validation.md` §2) and the symmetric car: each side's D_max of one run
/// is the other side's of the mirrored run, and D_S comes from the other side.
#[test]
fn mirror_symmetry_swaps_the_sides() {
    let settings = EncounterSettings {
        step_s: Some(2e-3),
        ..Default::default()
    };
    let mut e = table2();
    e.v_max_ms = 25.0; // no lift-off: the comparison is not at D = 1
    let a = run(&e, &settings);
    e.rotation = -e.rotation;
    e.y_m = -e.y_m;
    e.psi_deg = -e.psi_deg;
    let b = run(&e, &settings);
    assert_ne!(a.d_s.wind_from, b.d_s.wind_from);
    assert_ne!(a.d_max.side, b.d_max.side);
    for s in 0..2 {
        let (x, y) = (a.d_max.filtered_by_side[s], b.d_max.filtered_by_side[1 - s]);
        for (p, q) in [(x.wheel, y.wheel), (x.bogie, y.bogie), (x.side, y.side)] {
            assert!(close(p, q, 1e-6), "side {s}: {p} vs {q}");
        }
    }
    assert!(close(a.d_max.filtered.wheel, b.d_max.filtered.wheel, 1e-6));
    assert!(close(a.d_s.d.side, b.d_s.d.side, 1e-6));
    assert!(a.d_max.filtered.wheel < 1.0);
}

/// A step beyond RK4's stability limit (≈ 2.3 ms for the 190 Hz
/// A step beyond the car's RK4 stability limit (2.448 ms for the commuter
/// car at 120 km/h, `tests/physics_stability.rs`) is refused before the run,
/// as the step (`/dt_s` of a request): between the limit and a blow-up RK4 returns finite but wrong
/// wheel loads (at 5 ms this encounter showed lift-off on every wheel).
#[test]
fn unstable_step_is_refused_before_the_run() {
    for h in [9e-3, 5e-3, 2.5e-3] {
        let settings = EncounterSettings {
            step_s: Some(h),
            ..Default::default()
        };
        match simulate_encounter(&stock(), &table2(), Structure::Flat, None, &settings) {
            Err(EncounterError::Invalid(e)) => {
                assert_eq!(e.len(), 1);
                assert_eq!((e[0].input, e[0].error.pointer.as_str()), (Input::Step, ""));
                assert!(
                    e[0].error.message.contains("stability limit"),
                    "{}",
                    e[0].error.message
                );
            }
            other => panic!("{h} s: expected a refusal, got {other:?}"),
        }
    }
}

/// Bad input is refused naming the input and the JSON pointer of the field
/// within it (`input/pointer` here); the work is bounded.
#[test]
fn bad_input_names_the_field() {
    let pointers = |r: Result<EncounterResult, EncounterError>| match r {
        Err(EncounterError::Invalid(e)) => e
            .into_iter()
            .map(|f| format!("{}{}", f.input.as_str(), f.error.pointer))
            .collect::<Vec<_>>(),
        other => panic!("expected invalid input, got {other:?}"),
    };
    let s = EncounterSettings::default();
    let mut e = table2();
    e.core_radius_m = -1.0;
    let p = pointers(simulate_encounter(&stock(), &e, Structure::Flat, None, &s));
    assert_eq!(p, ["encounter/core_radius_m"]);
    let p = pointers(simulate_encounter(
        &stock(),
        &table2(),
        Structure::Tunnel,
        None,
        &s,
    ));
    assert_eq!(p, ["structure"]);
    let tiny = EncounterSettings {
        step_s: Some(1e-6),
        ..s
    };
    let p = pointers(simulate_encounter(
        &stock(),
        &table2(),
        Structure::Flat,
        None,
        &tiny,
    ));
    assert_eq!(p, ["step_s"]);
    let mut slow = table2();
    // R_c = 3 km: the window is at least 2 · 8 R_c / V_r ≈ 48 km / 34 m/s > 300 s
    slow.c_t = Some(0.01);
    slow.core_radius_m = 3000.0;
    let p = pointers(simulate_encounter(
        &stock(),
        &slow,
        Structure::Flat,
        None,
        &s,
    ));
    assert_eq!(p, ["encounter"]);
    let mut v = stock();
    v.body_mass_kg = f64::NAN;
    let p = pointers(simulate_encounter(&v, &table2(), Structure::Flat, None, &s));
    assert_eq!(p, ["vehicle/body_mass_kg"]);
}

/// The dynamic check's [`Span::Trimmed`] against the full run it stands
/// for, on case 2 of `benches/dynamic_case.rs` (commuter lead car on a
/// bridge, Burgers–Rott R_c = 26 m, V_max = 25 m/s, c_t = 0.24, 93 km/h,
/// ψ = 63°, y = 26 m): the bench measured |ΔD_max| = 1.9e-5 on 17 s of
/// simulated time against 99 s. The bound is the issue-17 criterion (1e-3);
/// what the test pins beyond it: the span is recorded, the trimmed run is
/// shorter than a third of the full one, and D_S comes from the equilibrium.
#[test]
fn trimmed_span_agrees_with_the_full_run() {
    let encounter = Encounter {
        model: VortexModel::BurgersRott,
        core_radius_m: 26.0,
        v_max_ms: 25.0,
        c_t: Some(0.24),
        v_m_ms: None,
        train_speed_kmh: 93.0,
        psi_deg: 63.0,
        y_m: 26.0,
        rotation: 1,
        air_density_kg_m3: DEFAULT_AIR_DENSITY,
    };
    let at = |span| {
        let settings = EncounterSettings {
            span,
            ..EncounterSettings::default()
        };
        simulate_encounter(&stock(), &encounter, Structure::Bridge, None, &settings).unwrap()
    };
    let (full, trimmed) = (at(Span::Full), at(Span::Trimmed));
    let delta = (full.d_max.filtered.wheel - trimmed.d_max.filtered.wheel).abs();
    assert!(delta <= 1e-3, "|ΔD_max| = {delta:e}");
    assert_eq!((full.span, trimmed.span), (Span::Full, Span::Trimmed));
    assert!(
        trimmed.simulated_s < full.simulated_s / 3.0,
        "trimmed {} s against full {} s",
        trimmed.simulated_s,
        full.simulated_s
    );
    assert_eq!(full.d_s.method, SteadyMethod::SettledRun);
    assert_eq!(trimmed.d_s.method, SteadyMethod::Equilibrium);
    let ds = (full.d_s.d.wheel - trimmed.d_s.d.wheel).abs();
    assert!(ds <= 1e-3, "|ΔD_S| = {ds:e}");
    // the trimmed pass lies within the full window
    assert!(trimmed.pass_s[0] >= full.pass_s[0] && trimmed.pass_s[1] <= full.pass_s[1]);
}

/// A car that does not stand the steady wind has D_S = 1, not a failed
/// run: case 32 of `benches/dynamic_case.rs` (commuter lead car on a
/// bridge, Burgers–Rott R_c = 21 m, V_max = 36 m/s, c_t = 0.18, 36 km/h,
/// ψ = 15°, y = 20 m) was a runaway at t = 6.353 s of the D_S run (a steady
/// 36 m/s wind from the side, `physics.md` §6) at steps of 0.5, 0.25 and
/// 0.125 ms alike, every windward wheel unloaded and the body rolled
/// 0.52 rad (`docs/vehicle-model.md` "Trimmed span"), in both spans. The
/// encounter itself, a vortex passing in seconds, keeps every wheel on the
/// rail: its D_max is what it is, D_S = 1 and DAF = D_max.
#[test]
fn a_car_overturned_by_the_steady_wind_has_d_s_one() {
    let encounter = Encounter {
        model: VortexModel::BurgersRott,
        core_radius_m: 21.0,
        v_max_ms: 36.0,
        c_t: Some(0.18),
        v_m_ms: None,
        train_speed_kmh: 36.0,
        psi_deg: 15.0,
        y_m: 20.0,
        rotation: 1,
        air_density_kg_m3: DEFAULT_AIR_DENSITY,
    };
    for span in [Span::Trimmed, Span::Full] {
        let settings = EncounterSettings {
            span,
            ..EncounterSettings::default()
        };
        let r = simulate_encounter(&stock(), &encounter, Structure::Bridge, None, &settings)
            .unwrap_or_else(|e| panic!("{span:?}: {e}"));
        assert_eq!(r.d_s.method, SteadyMethod::Overturned, "{span:?}");
        assert_eq!(r.ended_s, None, "{span:?}: the encounter runs to its end");
        assert_eq!(r.d_s.d.wheel, 1.0);
        let d = r.d_max.filtered.wheel;
        assert!(d > 0.0 && d < 1.0, "{span:?}: D_max {d}");
        let daf = r.daf.expect("D_S > 0").wheel;
        assert!((daf - d).abs() < 1e-12);
    }
}

/// An encounter that overturns the car is the wheel lift it is, not a
/// numerical failure: case 14 of `benches/dynamic_case.rs` (commuter lead
/// car on a bridge, Burgers–Rott R_c = 67 m, V_max = 44 m/s, c_t = 0.47,
/// 45 km/h, ψ = 31°, y = −4 m) left the model's range during the pass, a
/// wheel off the rail, at 3.657 s in both spans. The run ends there: D = 1,
/// the lift-off and its wording, `ended_s` before the pass's end.
#[test]
fn an_encounter_that_overturns_the_car_ends_as_a_wheel_lift() {
    let encounter = Encounter {
        model: VortexModel::BurgersRott,
        core_radius_m: 67.0,
        v_max_ms: 44.0,
        c_t: Some(0.47),
        v_m_ms: None,
        train_speed_kmh: 45.0,
        psi_deg: 31.0,
        y_m: -4.0,
        rotation: 1,
        air_density_kg_m3: DEFAULT_AIR_DENSITY,
    };
    let settings = EncounterSettings {
        span: Span::Trimmed,
        ..EncounterSettings::default()
    };
    let r = simulate_encounter(&stock(), &encounter, Structure::Bridge, None, &settings).unwrap();
    let ended = r.ended_s.expect("the run ends early");
    assert!((ended - 3.657).abs() < 0.2, "ended at {ended} s");
    assert!(ended < r.pass_s[1]);
    assert!(r.lift_off.occurred);
    assert_eq!(r.lift_off.wording, Some("wheel lift"));
    assert_eq!(r.d_max.filtered.wheel, 1.0);
    assert_eq!(serde_json::to_value(&r).unwrap()["ended_s"], ended);
}
