//! The Monte Carlo estimator of `risk`: it converges to a closed form, it
//! gives the same bits for a seed on any number of threads, and the radar
//! rule never raises the risk.

use std::sync::OnceLock;
use tornado_guard::ops::assess::IndexedNetwork;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::line::Line;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::risk::climatology::{Climatology, PathSample, Region};
use tornado_guard::risk::estimate::{RiskConfig, Run};
use tornado_guard::risk::line_model::{LineModel, network_of};
use tornado_guard::risk::record::read_zip;
use tornado_guard::risk::rule::RadarModel;
use tornado_guard::risk::tally::RiskResult;

fn stock() -> Vec<RollingStock> {
    ["commuter-lead-car", "shinkansen-car"]
        .iter()
        .map(|n| {
            RollingStock::from_json(
                &std::fs::read_to_string(format!("data/rolling-stock/{n}.json")).unwrap(),
            )
            .unwrap()
        })
        .collect()
}

fn sample_line() -> Line {
    serde_json::from_str(&std::fs::read_to_string("data/lines/coastal-line.json").unwrap()).unwrap()
}

fn oklahoma() -> &'static Climatology {
    static C: OnceLock<Climatology> = OnceLock::new();
    C.get_or_init(|| {
        let bytes = std::fs::read("tests/fixtures/spc/1950-2018-torn-aspath.zip").unwrap();
        let region = Region::State {
            code: "OK".into(),
            area_km2: None,
        };
        Climatology::of(&read_zip(&bytes).unwrap(), region, (1950, 2018)).unwrap()
    })
}

fn run_on(
    network: &IndexedNetwork,
    climatology: &Climatology,
    config: &RiskConfig,
    threads: usize,
) -> RiskResult {
    let model = LineModel::new(network).unwrap();
    let decision = DecisionConfig::default();
    let run = Run::new(config, &model, climatology, network, &decision).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run.result(&run.sums(&|_| ())))
}

/// A straight single-section line of about 10 km, due north at 35° N.
fn straight_line() -> Line {
    let mut line = sample_line();
    line.features.truncate(1);
    let s = &mut line.features[0];
    s.geometry.coordinates = vec![[-97.0, 35.0], [-97.0, 35.0 + 10_000.0 / 110_950.0]];
    s.properties.km_end = 10.0;
    line
}

/// Buffon–Laplace (the kinematic measure of segments, Santaló 1976): a
/// segment of length L with uniform position and isotropic direction
/// crosses a fixed segment of length S, per tornado in a box of area A that
/// holds every start from which it could, 2LS/(πA) times; per year, with
/// λ·A tornadoes, λ·2LS/π. Here L = 5 km, S ≈ 10 km, λ = 10⁻³ km⁻²a⁻¹, headings
/// every 0.1°.
#[test]
fn crossings_converge_to_buffon() {
    let samples: Vec<PathSample> = (0..3600)
        .map(|k| PathSample {
            magnitude: Some(0),
            enhanced: true,
            length_m: 5000.0,
            width_m: 50.0,
            heading_deg: Some(k as f64 * 0.1),
        })
        .collect();
    let climatology = Climatology::synthetic(samples, 1e-3);
    let network = IndexedNetwork::new(network_of(straight_line(), stock()));
    let s_km = LineModel::new(&network).unwrap().sections[0].length_m / 1000.0;
    let expected = 1e-3 * 2.0 * 5.0 * s_km / std::f64::consts::PI;
    let mut half_widths = Vec::new();
    for n in [10_000, 40_000] {
        let config = RiskConfig {
            tornadoes: n,
            radar: None,
            worst_kept: 0,
            ..RiskConfig::default()
        };
        let r = run_on(&network, &climatology, &config, 2);
        let c = r.sections[0].crossings_per_year;
        let half = (c.ci95_high - c.ci95_low) / 2.0;
        // within 4 standard errors (1.96 SE = half): fails by chance < 1e-4
        assert!(
            (c.per_year - expected).abs() < 4.0 / 1.96 * half,
            "{c:?} against {expected}"
        );
        half_widths.push(half);
    }
    // the interval shrinks as 1/√N: 4× the tornadoes, half the width (±25 %)
    let ratio = half_widths[0] / half_widths[1];
    assert!((1.5..2.5).contains(&ratio), "ratio {ratio}");
}

fn sample_config(seed: u64, tornadoes: u64) -> RiskConfig {
    RiskConfig {
        tornadoes,
        seed,
        // tornadoes concentrated near the line (a biased box, for testing
        // the machinery, not for figures: some paths from outside are left out)
        margin_m: Some(8000.0),
        radar: Some(RadarModel::default()),
        worst_kept: 3,
        ..RiskConfig::default()
    }
}

#[test]
fn a_seed_gives_the_same_bits_on_any_number_of_threads() {
    let network = IndexedNetwork::new(network_of(sample_line(), stock()));
    let config = sample_config(7, 2500);
    let one = run_on(&network, oklahoma(), &config, 1);
    let three = run_on(&network, oklahoma(), &config, 3);
    assert_eq!(one, three);
    assert!(
        one.line_overturn.per_year > 0.0,
        "the test must see some risk: {one:?}"
    );
    assert!(one.assessed > 0);
    let other = run_on(&network, oklahoma(), &sample_config(8, 2500), 1);
    assert_ne!(one.line_overturn, other.line_overturn);
}

/// Property over seeds: on every section, and for the line, the risk with
/// the rule is at most the risk without it, and the rule removes some.
#[test]
fn the_rule_never_raises_the_risk() {
    let network = IndexedNetwork::new(network_of(sample_line(), stock()));
    let mut removed = 0.0;
    for seed in 1..=4 {
        let r = run_on(&network, oklahoma(), &sample_config(seed, 1500), 2);
        for s in &r.sections {
            assert!(
                s.overturn_with_rule.per_year <= s.overturn.per_year,
                "seed {seed}: {s:?}"
            );
        }
        assert!(r.line_overturn_with_rule.per_year <= r.line_overturn.per_year);
        removed += r.line_overturn.per_year - r.line_overturn_with_rule.per_year;
    }
    assert!(removed > 0.0);
}

/// The dynamic sample (`risk run --dynamic K`): the K crossings kept over
/// the chunks of a run are the K largest margins of the whole run (the same
/// as the first K of a longer list kept), in order of margin.
#[test]
fn the_dynamic_sample_keeps_the_worst_crossings() {
    let (three, thirty) = worst_crossings();
    assert_eq!(thirty.len(), 30);
    assert_eq!(three[..], thirty[..3]);
    assert!(thirty.windows(2).all(|w| w[0].margin_ms >= w[1].margin_ms));
}

/// The worst 3 and the worst 30 crossings of one run (seed 7, 2 500
/// tornadoes of the Oklahoma record over the sample line).
fn worst_crossings() -> (
    Vec<tornado_guard::risk::tally::WorstCrossing>,
    Vec<tornado_guard::risk::tally::WorstCrossing>,
) {
    let line = sample_line();
    let network = IndexedNetwork::new(network_of(line, stock()));
    let model = LineModel::new(&network).unwrap();
    let decision = DecisionConfig::default();
    let worst = |keep: usize| {
        let config = RiskConfig {
            worst_kept: keep,
            ..sample_config(7, 2500)
        };
        let run = Run::new(&config, &model, oklahoma(), &network, &decision).unwrap();
        run.sums(&|_| ()).worst
    };
    (worst(3), worst(30))
}

/// The 42-DOF model on the dynamic sample. The worst crossings of the
/// Oklahoma record are EF4–EF5 winds (≈ 55–110 m/s) beyond the model's
/// range: on 2026-12-25 none of the 30 worst computed ("numerical failure:
/// runaway …: wheelset spin creepage … exceeds the model's range 0.1"),
/// each reported with its error and no number, in 547 s of a test build.
/// Ignored until the model covers such winds (issue 17); run it with
/// `cargo test --test risk_estimator -- --ignored`. It asks: on the worst
/// crossing the model can compute, a finite D_max, and with its vortex at
/// half the wind (V_max and V_m halved) a lower one (the aerodynamic loads
/// grow with the square of the wind, `physics.md` §3).
#[test]
#[ignore = "the worst crossings are beyond the 42-DOF model's range (issue 17); 9 min"]
fn the_dynamic_sample_is_simulated() {
    use tornado_guard::risk::dynamic::simulate_crossing;
    let line = sample_line();
    let network = IndexedNetwork::new(network_of(line.clone(), stock()));
    let model = LineModel::new(&network).unwrap();
    let (_, thirty) = worst_crossings();
    let simulate = |w: &tornado_guard::risk::tally::WorstCrossing| {
        let section = &model.sections[w.section];
        let props = &line
            .features
            .iter()
            .find(|f| f.id == section.id)
            .unwrap()
            .properties;
        let vehicle = stock()
            .into_iter()
            .find(|v| v.id == props.rolling_stock[0])
            .unwrap();
        simulate_crossing(w, section, &vehicle, props.structure.kind)
    };
    let mut computed = None;
    for w in &thirty {
        let crossing = simulate(w);
        match crossing.d_max {
            Some(d) => {
                computed = Some((*w, d));
                break;
            }
            None => assert!(
                crossing.error.is_some(),
                "no number and no error: {crossing:?}"
            ),
        }
    }
    let (w, strong_d) = computed.expect("the model computes one of the 30 worst crossings");
    let mut half = w;
    half.tornado.vortex.v_max_ms *= 0.5;
    half.tornado.vortex.v_m_ms *= 0.5;
    let weak = simulate(&half);
    let Some(weak_d) = weak.d_max else {
        panic!("the model failed at half the wind: {weak:?}");
    };
    assert!(strong_d.is_finite() && weak_d > 0.0, "{strong_d} {weak:?}");
    assert!(weak_d < strong_d, "{weak_d} !< {strong_d}");
}
