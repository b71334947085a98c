//! Criterion benchmark of the load evaluation (`physics.md` §4): one
//! evaluation over all strips, and a full 20 s load time series at the
//! default step, for the paper's Table 2 encounter (validation.md §2 Case A).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tornado_guard::physics::aero::{StripCar, strip_count};
use tornado_guard::physics::coefficients::CoefficientSet;
use tornado_guard::physics::encounter::Encounter;
use tornado_guard::physics::load_series::DEFAULT_DT;
use tornado_guard::physics::vortex::VortexModel;

fn inputs() -> (Encounter, CoefficientSet) {
    let encounter = serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap();
    let set = serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ))
    .unwrap();
    (encounter, set)
}

/// One evaluation of all strips at t = 0.37 s, per vortex model, with the
/// spec's strip count (N = 20 here) and with Case A's 80 strips.
fn one_evaluation(c: &mut Criterion) {
    let (mut encounter, set) = inputs();
    let rule = strip_count(set.reference_length_m, encounter.core_radius_m);
    for model in VortexModel::ALL {
        encounter.model = model;
        let kin = encounter.kinematics().unwrap();
        for n in [rule, 80] {
            let car = StripCar::new(&set, encounter.air_density_kg_m3, n);
            c.bench_function(&format!("one evaluation/{model:?}/{n} strips"), |b| {
                b.iter(|| kin.loads(&car, black_box(0.37)))
            });
        }
    }
}

/// A 20 s load time series (t = −10 … +10 s) at the default step, Case A.
fn series_20s(c: &mut Criterion) {
    let (encounter, set) = inputs();
    let kin = encounter.kinematics().unwrap();
    let steps = (20.0 / DEFAULT_DT).round() as i64;
    for n in [
        strip_count(set.reference_length_m, encounter.core_radius_m),
        80,
    ] {
        let car = StripCar::new(&set, encounter.air_density_kg_m3, n);
        c.bench_function(
            &format!("20 s series, dt = {DEFAULT_DT} s/BurgersRott/{n} strips"),
            |b| {
                b.iter(|| {
                    (0..=steps)
                        .map(|k| kin.loads(&car, -10.0 + k as f64 * DEFAULT_DT).f_s)
                        .sum::<f64>()
                })
            },
        );
    }
}

criterion_group!(benches, one_evaluation, series_20s);
criterion_main!(benches);
