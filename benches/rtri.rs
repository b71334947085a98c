//! RTRI detailed equation (reconstructed): cost of one D evaluation, of U_cr
//! at a fixed direction and at the worst direction, and of the safe-speed
//! search. Shipped commuter lead car on flat ground, straight track.
//!
//! `cargo bench --bench rtri -- --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::rtri::{Condition, RtriCase, Section, WindSide};

fn case(section: Section) -> RtriCase {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/rolling-stock/commuter-lead-car.json");
    let vehicle = RollingStock::load(&path).expect("shipped vehicle");
    RtriCase::new(&vehicle, Structure::Flat, section).expect("flat-ground set")
}

fn benches(c: &mut Criterion) {
    let straight = case(Section::STRAIGHT);
    let curve = case(Section::curve(400.0, 0.105));
    let point = Condition {
        wind_speed_ms: 30.0,
        direction_deg: 90.0,
        train_speed_ms: 100.0 / 3.6,
        wind_side: WindSide::Straight,
    };
    c.bench_function("d_evaluation", |b| {
        b.iter(|| straight.evaluate(black_box(&point)))
    });
    c.bench_function("critical_wind_at_90deg_100kmh", |b| {
        b.iter(|| {
            straight.critical_wind_speed(black_box(90.0), 100.0 / 3.6, WindSide::Straight, 1.0)
        })
    });
    c.bench_function("critical_wind_worst_direction_100kmh", |b| {
        b.iter(|| straight.worst_direction(black_box(100.0 / 3.6), 1.0))
    });
    c.bench_function("critical_wind_worst_direction_curve_both_sides_0kmh", |b| {
        b.iter(|| curve.worst_direction(black_box(0.0), 1.0))
    });
    c.bench_function("worst_d_30ms_120kmh", |b| {
        b.iter(|| straight.worst_d(black_box(30.0), 120.0 / 3.6))
    });
    c.bench_function("safe_speed_30ms_dops_0.8_line_120kmh", |b| {
        b.iter(|| straight.safe_speed(black_box(30.0), 0.8, 120.0, 5.0))
    });
}

criterion_group!(rtri, benches);
criterion_main!(rtri);
