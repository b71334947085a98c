//! One dynamic-check case, trimmed against full (issue 17): the encounter
//! simulation of [`Span::Trimmed`] (equilibrium start, trimmed pass, D_S as
//! an equilibrium) against the reference [`Span::Full`] (settle, the whole
//! window ±X₀, D_S by its run), case by case over the study's parameter
//! space: both shipped cars, flat ground, embankment and bridge, the three
//! vortex models, R_c 20–100 m, V_max 20–45 m/s, c_t 0.1–0.6, ψ 0–180°,
//! y across ±R_c, running speeds from 0 to the car's maximum.
//!
//! Prints one Markdown row per case (D_max filtered of the worst wheel, its
//! |Δ|, D_S, simulated seconds and wall milliseconds of one core for each
//! span) and a summary. The cases are drawn from a fixed seed, so every run
//! draws the same ones.
//!
//! `cargo bench --bench dynamic_case [-- --cases N --repeat R --only K,…]`
//! (R: the trimmed run's wall time is the median of R runs, default 3;
//! `--only`: just these cases of the N drawn).
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::encounter::{DEFAULT_AIR_DENSITY, Encounter};
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::simulation::{
    EncounterError, EncounterResult, EncounterSettings, RunLimits, Span, simulate_encounter,
};
use tornado_guard::physics::vortex::VortexModel;

struct Case {
    stock: usize,
    structure: Structure,
    encounter: Encounter,
}

fn stocks() -> [RollingStock; 2] {
    [
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json"))
            .expect("fixture"),
        serde_json::from_str(include_str!("../data/rolling-stock/shinkansen-car.json"))
            .expect("fixture"),
    ]
}

/// The k-th case: every fourth at a fixed low speed (0, 10, 25 km/h in
/// turn), the others uniform up to the car's maximum.
fn draw(rng: &mut ChaCha8Rng, k: usize, stocks: &[RollingStock; 2]) -> Case {
    let stock = k % 2;
    let max = stocks[stock].max_speed_kmh;
    let speed = if k % 4 == 3 {
        [0.0, 10.0, 25.0][(k / 4) % 3]
    } else {
        rng.random_range(25.0..=max)
    };
    let core = rng.random_range(20.0..100.0_f64);
    Case {
        stock,
        structure: [Structure::Flat, Structure::Embankment, Structure::Bridge][k % 3],
        encounter: Encounter {
            model: VortexModel::ALL[(k / 2) % 3],
            core_radius_m: core.round(),
            v_max_ms: rng.random_range(20.0..45.0_f64).round(),
            c_t: Some((rng.random_range(0.1..0.6_f64) * 100.0).round() / 100.0),
            v_m_ms: None,
            train_speed_kmh: speed.round(),
            psi_deg: rng.random_range(0.0..180.0_f64).round(),
            y_m: (rng.random_range(-1.0..=1.0_f64) * core).round(),
            rotation: 1,
            air_density_kg_m3: DEFAULT_AIR_DENSITY,
        },
    }
}

/// The reference (full) run's length limits, lifted so that it runs every
/// case the trimmed run is compared with: 3 000 s and 30 M steps.
const REFERENCE_LIMITS: RunLimits = RunLimits {
    max_simulated_s: 3_000.0,
    max_steps: 30_000_000,
};

/// One run: the trimmed span under the service's limits, the full span
/// under [`REFERENCE_LIMITS`].
fn run(
    stock: &RollingStock,
    case: &Case,
    span: Span,
) -> (Result<EncounterResult, EncounterError>, f64) {
    let limits = match span {
        Span::Full => REFERENCE_LIMITS,
        Span::Trimmed => RunLimits::default(),
    };
    let settings = EncounterSettings {
        span,
        limits,
        ..EncounterSettings::default()
    };
    let start = Instant::now();
    let r = simulate_encounter(stock, &case.encounter, case.structure, None, &settings);
    (r, start.elapsed().as_secs_f64() * 1e3)
}

/// An error's first 70 characters.
fn short(text: &str) -> String {
    let cut: String = text.chars().take(70).collect();
    if cut.len() < text.len() {
        format!("{cut}…")
    } else {
        cut
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// `--only 5,6,13`: run only these cases of the draw (the others are
/// drawn and skipped, so each keeps its number).
fn only() -> Option<Vec<usize>> {
    let args: Vec<String> = std::env::args().collect();
    let i = args.iter().position(|a| a == "--only")?;
    let list = args.get(i + 1)?;
    Some(
        list.split(',')
            .filter_map(|k| k.trim().parse().ok())
            .collect(),
    )
}

fn main() {
    let (n, repeat) = (arg("--cases", 32), arg("--repeat", 3).max(1));
    let only = only();
    let stocks = stocks();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    println!(
        "| # | car | structure | model | R_c m | V_max m/s | c_t | V km/h | ψ ° | y m | D_max full | D_max trimmed | abs(ΔD_max) | D_S full | D_S trimmed | sim s full | sim s trimmed | ms full | ms trimmed |"
    );
    println!("|{}", " --- |".repeat(19));
    let (mut worst, mut mismatches, mut times) = (0.0_f64, 0, Vec::new());
    for k in 0..n {
        let case = draw(&mut rng, k, &stocks);
        if only.as_ref().is_some_and(|o| !o.contains(&k)) {
            continue;
        }
        let stock = &stocks[case.stock];
        let (full, ms_full) = run(stock, &case, Span::Full);
        let mut trimmed_ms = Vec::new();
        let mut trimmed = None;
        for _ in 0..repeat {
            let (r, ms) = run(stock, &case, Span::Trimmed);
            trimmed_ms.push(ms);
            trimmed = Some(r);
        }
        let trimmed = trimmed.expect("repeat ≥ 1");
        let ms_trim = median(trimmed_ms);
        times.push(ms_trim);
        let e = &case.encounter;
        let head = format!(
            "| {k} | {} | {} | {:?} | {} | {} | {} | {} | {} | {} ",
            stock.id,
            case.structure.as_str(),
            e.model,
            e.core_radius_m,
            e.v_max_ms,
            e.c_t.unwrap_or(0.0),
            e.train_speed_kmh,
            e.psi_deg,
            e.y_m
        );
        match (&full, &trimmed) {
            (Ok(a), Ok(b)) => {
                let d = (a.d_max.filtered.wheel - b.d_max.filtered.wheel).abs();
                worst = worst.max(d);
                println!(
                    "{head}| {:.6} | {:.6} | {d:.1e} | {:.6} | {:.6} | {:.2} | {:.2} | {ms_full:.0} | {ms_trim:.1} |",
                    a.d_max.filtered.wheel,
                    b.d_max.filtered.wheel,
                    a.d_s.d.wheel,
                    b.d_s.d.wheel,
                    a.simulated_s,
                    b.simulated_s,
                );
            }
            (a, b) => {
                let says = |r: &Result<EncounterResult, EncounterError>| match r {
                    Ok(r) => format!("{:.6}", r.d_max.filtered.wheel),
                    Err(e) => format!("error: {}", short(&e.to_string())),
                };
                if a.is_ok() != b.is_ok() {
                    mismatches += 1;
                }
                println!(
                    "{head}| {} | {} | — | — | — | — | — | {ms_full:.0} | {ms_trim:.1} |",
                    says(a),
                    says(b)
                );
            }
        }
    }
    println!(
        "\n{} cases: max abs(ΔD_max) {worst:.2e} over the cases both spans simulated; {mismatches} \
         where only one did; trimmed wall time median {:.1} ms, max {:.1} ms",
        times.len(),
        median(times.clone()),
        times.iter().copied().fold(0.0, f64::max)
    );
}
