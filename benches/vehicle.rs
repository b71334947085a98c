//! Speed of the 42-DOF model (`vehicle-model.md` §5): a 20 s encounter-length
//! run under a ramped steady side load (U = 25 m/s equivalent, C_S = 1.0,
//! C_L = 0.5, C_M = 0.55, raised-cosine rise over 3 s, then held) at
//! 120 km/h, RK4 at fixed steps; plus the cost of one step, of one
//! right-hand side and of the car's RK4 step limit (its Jacobian and
//! eigenvalues), which every encounter simulation computes once. Before
//! measuring, prints |ΔD_max| against a step four times smaller (the
//! accuracy condition of the speed target). Then the whole encounter
//! simulation of the shipped Table 2 encounter.
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::encounter::Encounter;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::simulation::{DEFAULT_STEP_S, EncounterSettings, simulate_encounter};
use tornado_guard::physics::vehicle::integrate::{self, Method, Settings};
use tornado_guard::physics::vehicle::{Loads, Vehicle, stability};

const DURATION_S: f64 = 20.0;
const STEPS: [f64; 3] = [2e-3, 1e-3, 5e-4];

fn vehicle() -> Vehicle {
    let stock: RollingStock =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json"))
            .expect("fixture");
    Vehicle::from_rolling_stock(&stock)
        .expect("vehicle")
        .with_speed(120.0 / 3.6)
        .expect("speed")
}

fn loads(t: f64) -> Loads {
    let q = 0.5 * 1.225 * 25.0 * 25.0;
    let full = Loads {
        f_s: q * 73.0,
        f_l: q * 73.0 * 0.5,
        m_r: q * 73.0 * 3.65 * 0.55,
        m_y: 0.0,
        m_z: 0.0,
    };
    full.scaled(integrate::raised_cosine(t, 0.0, 3.0))
}

fn d_max(v: &Vehicle, h: f64) -> f64 {
    let eq = v.static_equilibrium().expect("equilibrium");
    let settings = Settings {
        method: Method::Rk4,
        step: h,
        duration: DURATION_S,
        average_from: None,
        trace_every: 0,
        event_substeps: 1,
    };
    integrate::simulate(v, &eq.state, &loads, &settings)
        .expect("simulation")
        .response
        .d_max_filtered
        .wheel
}

fn bench(c: &mut Criterion) {
    let v = vehicle();
    for h in STEPS {
        let (coarse, fine) = (d_max(&v, h), d_max(&v, h / 4.0));
        println!(
            "accuracy h = {} ms: D_max {coarse:.6}, at h/4 {fine:.6}, |ΔD_max| = {:.2e}",
            h * 1e3,
            (coarse - fine).abs()
        );
    }
    let eq = v.static_equilibrium().expect("equilibrium");
    let mut group = c.benchmark_group("vehicle");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    for h in STEPS {
        let settings = Settings {
            method: Method::Rk4,
            step: h,
            duration: DURATION_S,
            average_from: None,
            trace_every: 0,
            event_substeps: 1,
        };
        group.bench_function(format!("encounter_20s_rk4_h{}us", (h * 1e6) as u32), |b| {
            b.iter(|| {
                integrate::simulate(&v, black_box(&eq.state), &loads, &settings)
                    .expect("simulation")
            })
        });
    }
    let (k1, s1) = v.derivative(&eq.state, &loads(1.0));
    group.bench_function("rk4_step", |b| {
        b.iter(|| integrate::rk4_step(&v, &loads, 1.0, black_box(&eq.state), (&k1, &s1), 5e-4))
    });
    group.bench_function("derivative", |b| {
        b.iter(|| v.derivative(black_box(&eq.state), &loads(1.0)))
    });
    group.bench_function("step_limit/jacobian", |b| {
        b.iter(|| stability::jacobian(&v, black_box(&eq.state)))
    });
    group.bench_function("step_limit/whole", |b| {
        b.iter(|| stability::rk4_step_limit(&v, black_box(&eq)).expect("converges"))
    });
    group.finish();
}

/// The shipped Table 2 encounter (`validation.md` §2 Case A) with the
/// shipped commuter car: the whole `simulate_encounter` (settle 15 s, pass
/// 53.7 s, steady D_S run 20 s: 88.7 s simulated), at the default step and
/// at 2 ms. Prints |ΔD_max| against a step four times smaller first.
fn bench_encounter(c: &mut Criterion) {
    let stock: RollingStock =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json"))
            .expect("fixture");
    let encounter: Encounter =
        serde_json::from_str(include_str!("../data/encounters/table2.json")).expect("fixture");
    let run = |h: f64| {
        let settings = EncounterSettings {
            step_s: Some(h),
            ..EncounterSettings::default()
        };
        simulate_encounter(&stock, &encounter, Structure::Flat, None, &settings)
            .expect("simulation")
    };
    let steps = [DEFAULT_STEP_S, 2e-3];
    for h in steps {
        let (a, b) = (run(h), run(h / 4.0));
        let (fa, fb) = (a.d_max.filtered, b.d_max.filtered);
        println!(
            "encounter h = {} ms: D_max filtered wheel/bogie/side {:.6}/{:.6}/{:.6}, at h/4 \
             {:.6}/{:.6}/{:.6}, max |ΔD_max| {:.2e}; D_S wheel {:.6} vs {:.6}; longest lift-off \
             {:.4} s vs {:.4} s; simulated {:.2} s + steady run",
            h * 1e3,
            fa.wheel,
            fa.bogie,
            fa.side,
            fb.wheel,
            fb.bogie,
            fb.side,
            [fa.wheel - fb.wheel, fa.bogie - fb.bogie, fa.side - fb.side]
                .iter()
                .fold(0.0_f64, |m, d| m.max(d.abs())),
            a.d_s.d.wheel,
            b.d_s.d.wheel,
            a.lift_off.longest_s,
            b.lift_off.longest_s,
            a.simulated_s
        );
    }
    let mut group = c.benchmark_group("encounter");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    for h in steps {
        group.bench_function(format!("table2_h{}us", (h * 1e6) as u32), |b| {
            b.iter(|| run(black_box(h)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_encounter);
criterion_main!(benches);
