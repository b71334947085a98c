//! Criterion benchmark of the load evaluation (`physics.md` §4): one
//! evaluation over all strips, and a full 20 s load time series at the
//! default step, for the paper's Table 2 encounter (validation.md §2 Case A).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tornado_guard::physics::aero::{StripCar, strip_count};
use tornado_guard::physics::coefficients::CoefficientSet;
use tornado_guard::physics::encounter::Encounter;
use tornado_guard::physics::load_series::DEFAULT_DT;

fn inputs() -> (Encounter, CoefficientSet) {
    let encounter = serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap();
    let set = serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ))
    .unwrap();
    (encounter, set)
}

fn bench(c: &mut Criterion) {
    let (encounter, set) = inputs();
    let kin = encounter.kinematics().unwrap();
    for n in [
        strip_count(set.reference_length_m, encounter.core_radius_m),
        80,
    ] {
        let car = StripCar::new(&set, encounter.air_density_kg_m3, n);
        c.bench_function(&format!("loads: one evaluation, {n} strips"), |b| {
            b.iter(|| kin.loads(&car, black_box(0.37)))
        });
        let steps = (20.0 / DEFAULT_DT).round() as i64;
        c.bench_function(
            &format!("loads: 20 s series at dt = {DEFAULT_DT} s, {n} strips"),
            |b| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for k in 0..=steps {
                        let l = kin.loads(&car, -10.0 + k as f64 * DEFAULT_DT);
                        acc += l.f_s;
                    }
                    black_box(acc)
                })
            },
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
