//! `tornado-guard risk …`: the tornado risk of a line (`risk`, `docs/risk.md`).
//!
//! - `risk climatology --record ZIP (--state OK | --bbox LAT0,LAT1,LON0,LON1)`:
//!   the region's statistics as JSON;
//! - `risk run --line LINE --rolling-stock FILE… --record ZIP --state OK
//!   --out DIR`: the Monte Carlo run; writes `DIR/sections.csv`,
//!   `DIR/result.json`, `DIR/risk-along-line.svg`, and with `--sweep`
//!   `DIR/sweep.csv` and `DIR/risk-vs-detection.svg`; with `--dynamic K`
//!   the 42-DOF model on the K worst crossings (`DIR/dynamic.json`).

use crate::ops::assess::IndexedNetwork;
use crate::ops::config::DecisionConfig;
use crate::ops::line::Line;
use crate::physics::rolling_stock::RollingStock;
use crate::risk::climatology::{Climatology, Region};
use crate::risk::dynamic::simulate_crossing;
use crate::risk::estimate::{RiskConfig, Run};
use crate::risk::line_model::{LineModel, network_of};
use crate::risk::tally::RiskResult;
use crate::risk::{plot, record, report, sweep};
use anyhow::{Context, anyhow, bail};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct RiskArgs {
    #[command(subcommand)]
    pub command: RiskCommand,
}

#[derive(Debug, Subcommand)]
pub enum RiskCommand {
    /// Statistics of a region of the SPC tornado record.
    Climatology(RegionArgs),
    /// Monte Carlo: annual overturning probability per section, with and without the rule.
    Run(Box<RunArgs>),
}

#[derive(Debug, Args)]
pub struct RegionArgs {
    /// The SPC record (1950-2018-torn-aspath.zip).
    #[arg(long, default_value = "tests/fixtures/spc/1950-2018-torn-aspath.zip")]
    pub record: PathBuf,
    /// A state (two letters), by the tornadoes' start.
    #[arg(long, conflicts_with = "bbox")]
    pub state: Option<String>,
    /// The state's area, km² (else the Census table).
    #[arg(long)]
    pub area_km2: Option<f64>,
    /// A box LAT_MIN,LAT_MAX,LON_MIN,LON_MAX, degrees.
    #[arg(long, value_delimiter = ',', num_args = 4)]
    pub bbox: Option<Vec<f64>>,
    #[arg(long, default_value_t = 1950)]
    pub from_year: i32,
    #[arg(long, default_value_t = 2018)]
    pub to_year: i32,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub region: RegionArgs,
    /// A line document (the sample line, an imported one).
    #[arg(long)]
    pub line: PathBuf,
    /// Rolling stock documents the line names.
    #[arg(long, num_args = 1.., required = true)]
    pub rolling_stock: Vec<PathBuf>,
    /// A JSON RiskConfig (rules, traffic, radar); flags below override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A JSON DecisionConfig for the rule's `ops::assess` (default: the
    /// service's defaults); a run of the HTTP endpoint records the one it used.
    #[arg(long)]
    pub decisions: Option<PathBuf>,
    #[arg(long)]
    pub tornadoes: Option<u64>,
    #[arg(long)]
    pub seed: Option<u64>,
    /// Radar detection probability (the rule's p).
    #[arg(long)]
    pub detection_probability: Option<f64>,
    #[arg(long)]
    pub lead_time_s: Option<f64>,
    #[arg(long)]
    pub position_error_m: Option<f64>,
    /// Run without the rule.
    #[arg(long)]
    pub no_rule: bool,
    /// Threads (default: rayon's, one per core); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Simulate the K worst crossings with the 42-DOF model.
    #[arg(long, default_value_t = 0)]
    pub dynamic: usize,
    /// Also sweep detection probability × lead time, with this many tornadoes per run.
    #[arg(long)]
    pub sweep: Option<u64>,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: RiskArgs) -> anyhow::Result<()> {
    match args.command {
        RiskCommand::Climatology(a) => {
            let c = climatology(&a)?;
            println!("{}", serde_json::to_string_pretty(&c.statistics)?);
            Ok(())
        }
        RiskCommand::Run(a) => run_risk(&a),
    }
}

fn climatology(a: &RegionArgs) -> anyhow::Result<Climatology> {
    let region = match (&a.state, &a.bbox) {
        (Some(code), None) => Region::State {
            code: code.clone(),
            area_km2: a.area_km2,
        },
        (None, Some(b)) => Region::Box {
            lat_min: b[0],
            lat_max: b[1],
            lon_min: b[2],
            lon_max: b[3],
        },
        _ => bail!("give --state or --bbox"),
    };
    let bytes =
        std::fs::read(&a.record).with_context(|| format!("reading {}", a.record.display()))?;
    let records = record::read_zip(&bytes)?;
    tracing::info!(records = records.len(), "SPC record read");
    Climatology::of(&records, region, (a.from_year, a.to_year)).map_err(|e| anyhow!(e))
}

fn config_of(a: &RunArgs) -> anyhow::Result<RiskConfig> {
    let mut c: RiskConfig = match &a.config {
        Some(p) => serde_json::from_str(&std::fs::read_to_string(p)?)
            .with_context(|| format!("{}", p.display()))?,
        None => RiskConfig::default(),
    };
    c.tornadoes = a.tornadoes.unwrap_or(c.tornadoes);
    c.seed = a.seed.unwrap_or(c.seed);
    c.worst_kept = c.worst_kept.max(a.dynamic);
    if a.no_rule {
        c.radar = None;
    } else {
        let mut r = c.radar.unwrap_or_default();
        r.detection_probability = a.detection_probability.unwrap_or(r.detection_probability);
        r.lead_time_s = a.lead_time_s.unwrap_or(r.lead_time_s);
        r.position_error_m = a.position_error_m.unwrap_or(r.position_error_m);
        c.radar = Some(r);
    }
    Ok(c)
}

fn run_risk(a: &RunArgs) -> anyhow::Result<()> {
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()?;
    }
    let config = config_of(a)?;
    let climatology = climatology(&a.region)?;
    let line: Line = serde_json::from_str(&std::fs::read_to_string(&a.line)?)
        .with_context(|| format!("{}", a.line.display()))?;
    line.validate()
        .map_err(|e| anyhow!("{}: {e:?}", a.line.display()))?;
    let stock = a
        .rolling_stock
        .iter()
        .map(|p| {
            RollingStock::from_json(&std::fs::read_to_string(p)?)
                .map_err(|e| anyhow!("{}: {e}", p.display()))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let network = IndexedNetwork::new(network_of(line, stock.clone()));
    let model = LineModel::new(&network).map_err(|e| anyhow!(e))?;
    let decision: DecisionConfig = match &a.decisions {
        Some(p) => serde_json::from_str(&std::fs::read_to_string(p)?)
            .with_context(|| format!("{}", p.display()))?,
        None => DecisionConfig::default(),
    };
    decision.validate().map_err(|e| anyhow!(e))?;
    let run =
        Run::new(&config, &model, &climatology, &network, &decision).map_err(|e| anyhow!(e))?;
    std::fs::create_dir_all(&a.out)?;
    let started = std::time::Instant::now();
    let bar = progress_bar(config.tornadoes, a.quiet);
    let sums = run.sums(&|n| bar.inc(n));
    bar.finish_and_clear();
    let result = run.result(&sums);
    tracing::info!(
        elapsed_s = started.elapsed().as_secs_f64(),
        tornadoes = config.tornadoes,
        "risk run done"
    );
    write_outputs(&a.out, &result, &climatology)?;
    if a.dynamic > 0 {
        write_dynamic(a, &sums, &model, &network, &stock)?;
    }
    if let Some(n) = a.sweep {
        let c = RiskConfig {
            tornadoes: n,
            ..config.clone()
        };
        write_sweep(a, &c, &model, &climatology, &network, &decision)?;
    }
    println!("{}", serde_json::to_string_pretty(&summary(&result))?);
    Ok(())
}

/// The 42-DOF model on the `--dynamic` worst crossings, into `dynamic.json`.
fn write_dynamic(
    a: &RunArgs,
    sums: &crate::risk::tally::Sums,
    model: &LineModel,
    network: &IndexedNetwork,
    stock: &[RollingStock],
) -> anyhow::Result<()> {
    let dynamic: Vec<_> = sums
        .worst
        .iter()
        .take(a.dynamic)
        .filter_map(|w| {
            let s = &model.sections[w.section];
            let section = network.lines[0]
                .line
                .features
                .iter()
                .find(|f| f.id == s.id)?;
            let id = section.properties.rolling_stock.first()?;
            let vehicle = stock.iter().find(|v| &v.id == id)?;
            Some(simulate_crossing(
                w,
                s,
                vehicle,
                section.properties.structure.kind,
            ))
        })
        .collect();
    std::fs::write(
        a.out.join("dynamic.json"),
        serde_json::to_string_pretty(&dynamic)?,
    )?;
    Ok(())
}

/// The `--sweep` grid into `sweep.csv` and `risk-vs-detection.svg`.
fn write_sweep(
    a: &RunArgs,
    c: &RiskConfig,
    model: &LineModel,
    climatology: &Climatology,
    network: &IndexedNetwork,
    decision: &DecisionConfig,
) -> anyhow::Result<()> {
    let (ps, leads) = (
        [0.0, 0.25, 0.5, 0.75, 0.83, 0.9, 1.0],
        [120.0, 300.0, 600.0, 900.0],
    );
    let bar = progress_bar(c.tornadoes * (ps.len() * leads.len()) as u64, a.quiet);
    let points = sweep::sweep(
        c,
        model,
        climatology,
        network,
        decision,
        (&ps, &leads),
        &|k| bar.inc(k),
    )
    .map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    let mut w = csv::Writer::from_path(a.out.join("sweep.csv"))?;
    for p in &points {
        w.serialize(p)?;
    }
    w.flush()?;
    let title = format!(
        "{}: residual risk against the radar",
        region_name(climatology)
    );
    let svg = plot::against_detection(&points, &title).map_err(|e| anyhow!(e))?;
    std::fs::write(a.out.join("risk-vs-detection.svg"), svg)?;
    Ok(())
}

fn region_name(c: &Climatology) -> String {
    match &c.region {
        crate::risk::climatology::Region::State { code, .. } => format!("{code} climatology"),
        crate::risk::climatology::Region::Box { .. } => "box climatology".into(),
    }
}

/// The line's figures without the sections.
fn summary(r: &RiskResult) -> serde_json::Value {
    let mut v = serde_json::to_value(r).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.remove("sections");
    }
    v
}

fn write_outputs(out: &Path, result: &RiskResult, climatology: &Climatology) -> anyhow::Result<()> {
    std::fs::write(out.join("sections.csv"), report::sections_csv(result)?)?;
    let json = serde_json::json!({"climatology": climatology.statistics, "region": climatology.region, "result": result});
    std::fs::write(
        out.join("result.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    let svg = plot::along_line(
        result,
        &format!(
            "Annual overturning probability per section, {}",
            region_name(climatology)
        ),
    )
    .map_err(|e| anyhow!(e))?;
    std::fs::write(out.join("risk-along-line.svg"), svg)?;
    Ok(())
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    let target = if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    bar.set_style(
        ProgressStyle::with_template(
            "[{elapsed_precise}] {wide_bar} {pos}/{len} tornadoes, {eta} left",
        )
        .expect("a valid template"),
    );
    bar
}
