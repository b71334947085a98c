//! `tornado-guard study`: the paper's parameter study (`paper`), the worst
//! encounter over the whole space (`worst-case`) and any user grid
//! (`sweep`), on every core, with a progress bar and resumable CSVs
//! (`crate::study`). SVGs are drawn here (plotters).

use super::common::{Panel, field_errors, plot_panels, read_json};
use super::simulate::parse_structure;
use crate::physics::rolling_stock::RollingStock;
use crate::study::grid::{GridSpec, Parameter, Point, TABLE2};
use crate::study::paper::{self, Figure, Kind};
use crate::study::report::{self, RunSummary};
use crate::study::resume::{Progress, ResultFile};
use crate::study::row::{Quantity, Row};
use crate::study::run::{RunSettings, Runner, STUDY_MAX_STEP_S};
use crate::study::search::{self, Objective, SearchResult, SearchSettings};
use crate::study::verdicts::{self, CurveData, FigureData, StudyData};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The shipped commuter lead car (`reference-data.md` §1), the paper's vehicle type.
const SHIPPED_VEHICLE: &str = include_str!("../../data/rolling-stock/commuter-lead-car.json");

#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: StudyCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum StudyCommand {
    /// The paper's study: Figures 5–12 and Table 2, a CSV and an SVG per
    /// figure, and report.md with a verdict on each of its nine findings.
    Paper(CommonArgs),
    /// The largest D_max and the largest DAF over all seven parameters
    /// together (coarse grid, then compass search), against Table 2.
    WorstCase(WorstCaseArgs),
    /// Any grid of encounters: a JSON spec of a base point and axes.
    Sweep(SweepArgs),
}

#[derive(Debug, clap::Args)]
pub struct CommonArgs {
    /// Output directory (created; CSVs in it are resumed).
    #[arg(long)]
    pub out: PathBuf,
    /// Rolling stock JSON [default: the shipped commuter lead car].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Structure of the vehicle's coefficient set.
    #[arg(long, default_value = "flat")]
    pub structure: String,
    /// Cap of the speed-dependent RK4 step, s.
    #[arg(long, default_value_t = STUDY_MAX_STEP_S)]
    pub max_step: f64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, clap::Args)]
pub struct WorstCaseArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Best coarse points each objective's search starts from.
    #[arg(long, default_value_t = 2)]
    pub starts: usize,
    /// Most evaluations of one search.
    #[arg(long, default_value_t = SearchSettings::default().max_evaluations)]
    pub max_evaluations: usize,
    /// Step halvings after which a search stops.
    #[arg(long, default_value_t = SearchSettings::default().halvings)]
    pub halvings: u32,
}

#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// The grid (`study::grid::GridSpec` JSON: name, base, axes).
    #[arg(long)]
    pub spec: PathBuf,
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    match args.command {
        StudyCommand::Paper(a) => run_paper(&a),
        StudyCommand::WorstCase(a) => run_worst_case(&a),
        StudyCommand::Sweep(a) => run_sweep(&a),
    }
}

/// The runner of the common arguments; the output directory created.
fn prepare(a: &CommonArgs) -> anyhow::Result<Runner> {
    let stock: RollingStock = match &a.vehicle {
        Some(path) => read_json(path)?,
        None => serde_json::from_str(SHIPPED_VEHICLE).context("the shipped vehicle")?,
    };
    let errors = stock.validate();
    if !errors.is_empty() {
        return Err(field_errors(
            errors.into_iter().map(|e| e.under("/vehicle")).collect(),
        ));
    }
    if !(a.max_step.is_finite()
        && a.max_step > 0.0
        && a.max_step <= crate::physics::simulation::MAX_STEP_S)
    {
        anyhow::bail!(
            "--max-step must be > 0 and <= {}",
            crate::physics::simulation::MAX_STEP_S
        );
    }
    let settings = RunSettings {
        max_step_s: a.max_step,
        ..RunSettings::default()
    };
    let runner = Runner::new(stock, parse_structure(&a.structure)?, settings)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    Ok(runner)
}

/// A progress bar on stderr (hidden with --quiet): simulations done of
/// those to run, the elapsed time and the estimate of the time left.
fn progress_bar(total: usize, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(total as u64),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:8} [{elapsed_precise}] {wide_bar} {pos}/{len} simulations, {eta} left",
        )
        .expect("a valid template"),
    );
    bar
}

/// Reused rows leave the bar's length; simulated ones advance it.
fn tick(bar: &ProgressBar, p: Progress) {
    match p {
        Progress::Reused => bar.dec_length(1),
        Progress::Computed => bar.inc(1),
    }
}

/// Run `points` into `DIR/NAME.csv`, resuming what is there.
fn run_file(
    runner: &Runner,
    path: &Path,
    points: &[Point],
    bar: &ProgressBar,
) -> anyhow::Result<Vec<Row>> {
    let mut file = ResultFile::open(path)?;
    let rows = file
        .run(points, runner, &|p| tick(bar, p))
        .with_context(|| format!("writing {}", path.display()))?;
    file.finish()?;
    Ok(rows)
}

/// A figure's rows split into its curves.
fn figure_data(figure: &Figure, rows: Vec<Row>) -> FigureData {
    let mut rows = rows.into_iter();
    FigureData {
        id: figure.id.into(),
        curves: figure
            .curves
            .iter()
            .map(|c| CurveData {
                label: c.label.clone(),
                varied: figure.varied,
                rows: rows.by_ref().take(c.points.len()).collect(),
            })
            .collect(),
    }
}

fn run_paper(a: &CommonArgs) -> anyhow::Result<()> {
    let runner = prepare(a)?;
    let started = Instant::now();
    let figures = paper::figures();
    let total: usize = figures.iter().map(|f| f.points().len()).sum();
    let bar = progress_bar(total, a.quiet);
    let mut data = Vec::new();
    for figure in &figures {
        bar.set_message(figure.id);
        let path = a.out.join(format!("{}.csv", figure.id));
        let rows = run_file(&runner, &path, &figure.points(), &bar)?;
        let d = figure_data(figure, rows);
        if figure.kind != Kind::Table2 {
            plot_figure(
                &a.out.join(format!("{}.svg", figure.id)),
                figure.title,
                figure.kind,
                &d,
            )?;
        }
        data.push(d);
    }
    bar.finish_and_clear();
    let findings = verdicts::evaluate(&StudyData { figures: &data });
    let summary = RunSummary {
        stock: runner.stock(),
        structure: runner.structure(),
        settings: runner.settings(),
        rows: total,
        simulations: runner.distinct(),
    };
    let text = report::paper_report(&findings, &data, &summary);
    let path = a.out.join("report.md");
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "study paper: {total} rows, {} distinct encounters, {} simulated in this run, {:.1} s; \
         {} written",
        runner.distinct(),
        runner.simulated(),
        started.elapsed().as_secs_f64(),
        path.display()
    );
    print!("{}", report::summary_table(&findings));
    Ok(())
}

fn run_worst_case(a: &WorstCaseArgs) -> anyhow::Result<()> {
    let runner = prepare(&a.common)?;
    let started = Instant::now();
    let settings = SearchSettings {
        halvings: a.halvings,
        max_evaluations: a.max_evaluations,
    };
    let coarse_points = search::coarse_grid();
    let budget = coarse_points.len() + 1 + 2 * a.starts * settings.max_evaluations;
    let bar = progress_bar(budget, a.common.quiet);
    bar.set_message("coarse");
    let coarse = run_file(
        &runner,
        &a.common.out.join("coarse.csv"),
        &coarse_points,
        &bar,
    )?;
    bar.set_message("search");
    let path = a.common.out.join("search.csv");
    let mut file = ResultFile::open(&path)?;
    let mut evaluate = |pts: &[Point]| file.run(pts, &runner, &|p| tick(&bar, p));
    let table2 = evaluate(&[TABLE2])?.remove(0);
    let mut results: Vec<(Objective, Vec<SearchResult>)> = Vec::new();
    for objective in [Objective::DMax, Objective::Daf] {
        let mut found = Vec::new();
        for start in search::best_rows(&coarse, objective, a.starts) {
            found.push(search::compass_search(
                start,
                objective,
                settings,
                &mut evaluate,
            )?);
        }
        results.push((objective, found));
    }
    file.finish()?;
    bar.finish_and_clear();
    let searched = crate::study::resume::read_rows(&path)?;
    let text = report::worst_case_report(&report::WorstCase {
        coarse: &coarse,
        searched: &searched,
        table2: &table2,
        results: &results,
        settings,
        stock: runner.stock(),
    });
    let out = a.common.out.join("worst-case.md");
    std::fs::write(&out, &text).with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "study worst-case: {} coarse + {} search evaluations, {} distinct encounters, {} \
         simulated in this run, {:.1} s; {} written",
        coarse.len(),
        searched.len(),
        runner.distinct(),
        runner.simulated(),
        started.elapsed().as_secs_f64(),
        out.display()
    );
    print!("{}", report::worst_case_summary(&table2, &results));
    Ok(())
}

fn run_sweep(a: &SweepArgs) -> anyhow::Result<()> {
    let spec: GridSpec = read_json(&a.spec)?;
    let points = spec.points().map_err(field_errors)?;
    let runner = prepare(&a.common)?;
    let started = Instant::now();
    let bar = progress_bar(points.len(), a.common.quiet);
    bar.set_message(spec.name.clone());
    let path = a.common.out.join(format!("{}.csv", spec.name));
    let rows = run_file(&runner, &path, &points, &bar)?;
    bar.finish_and_clear();
    if let Some(last) = spec.axes.last() {
        let data = sweep_curves(&spec, last.parameter, rows.clone());
        plot_figure(
            &a.common.out.join(format!("{}.svg", spec.name)),
            &spec.name,
            Kind::OneAtATime,
            &data,
        )?;
    }
    let ok = rows.iter().filter(|r| r.is_ok()).count();
    eprintln!(
        "study sweep: {} rows ({ok} with results), {} simulated in this run, {:.1} s; {} written",
        rows.len(),
        runner.simulated(),
        started.elapsed().as_secs_f64(),
        path.display()
    );
    if let Some(worst) = search::best_rows(&rows, Objective::DMax, 1).first() {
        println!(
            "largest D_max {:.4} (DAF {}) at {}",
            worst.d_max.unwrap_or(f64::NAN),
            worst.daf.map_or("—".into(), |d| format!("{d:.4}")),
            serde_json::to_string(&worst.point())?
        );
    }
    Ok(())
}

/// A sweep's rows as curves over its last (fastest) axis, one per
/// combination of the other axes' values.
fn sweep_curves(spec: &GridSpec, varied: Parameter, rows: Vec<Row>) -> FigureData {
    let per_curve = spec
        .axes
        .last()
        .and_then(|a| a.expand().ok())
        .map_or(1, |v| v.len().max(1));
    let others: Vec<Parameter> = spec.axes[..spec.axes.len() - 1]
        .iter()
        .map(|a| a.parameter)
        .collect();
    let curves = rows
        .chunks(per_curve)
        .map(|chunk| {
            let p = chunk[0].point();
            let label = others
                .iter()
                .map(|&o| {
                    if o == Parameter::Model {
                        format!("{:?}", p.model)
                    } else {
                        format!("{} {}", o.label(), p.get(o))
                    }
                })
                .collect::<Vec<_>>()
                .join(", ");
            CurveData {
                label: if label.is_empty() {
                    spec.name.clone()
                } else {
                    label
                },
                varied,
                rows: chunk.to_vec(),
            }
        })
        .collect();
    FigureData {
        id: spec.name.clone(),
        curves,
    }
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 90, 200),
    RGBColor(30, 150, 60),
    RGBColor(230, 130, 20),
    RGBColor(120, 40, 160),
    RGBColor(90, 90, 90),
];

/// D_max and DAF against the varied parameter, a curve per curve of the
/// figure (the paper's layout); for Figure 12 D_max, D_S and D_HBN in the
/// upper panel. Points without a value (no D) are left out.
fn plot_figure(path: &Path, title: &str, kind: Kind, data: &FigureData) -> anyhow::Result<()> {
    let Some(first) = data.curves.first() else {
        return Ok(());
    };
    let varied = first.varied;
    let x: Vec<f64> = first.rows.iter().map(|r| r.point().get(varied)).collect();
    let values = |c: &CurveData, q: Quantity| -> Vec<f64> {
        c.rows
            .iter()
            .map(|r| r.get(q).unwrap_or(f64::NAN))
            .collect()
    };
    let lifted: usize = data
        .curves
        .iter()
        .flat_map(|c| &c.rows)
        .filter(|r| r.lifted())
        .count();
    let failed: usize = data
        .curves
        .iter()
        .flat_map(|c| &c.rows)
        .filter(|r| !r.is_ok())
        .count();
    let x_label = if varied == Parameter::Model {
        "vortex model: 0 Rankine, 1 Burgers-Rott, 2 Sullivan"
    } else {
        varied.label()
    };
    let upper = if kind == Kind::Comparison {
        let c = first;
        vec![
            (
                "D_max (vortex)".to_string(),
                COLOURS[0],
                values(c, Quantity::DMax),
            ),
            (
                "D_S (steady V_max)".to_string(),
                COLOURS[1],
                values(c, Quantity::DS),
            ),
            (
                "D_HBN (RTRI, V_max)".to_string(),
                COLOURS[2],
                values(c, Quantity::DHbn),
            ),
        ]
    } else {
        data.curves
            .iter()
            .zip(COLOURS.iter().cycle())
            .map(|(c, &colour)| (c.label.clone(), colour, values(c, Quantity::DMax)))
            .collect()
    };
    let lower = data
        .curves
        .iter()
        .zip(COLOURS.iter().cycle())
        .map(|(c, &colour)| (c.label.clone(), colour, values(c, Quantity::Daf)))
        .collect();
    let panels = [
        Panel {
            title: format!(
                "{title}: wheel load reduction rate ({lifted} with wheel lift, D = 1; {failed} without D)"
            ),
            x_label,
            y_label: "D [-]",
            curves: upper,
            stroke_width: 2,
        },
        Panel {
            title: format!("{title}: DAF = D_max / D_S"),
            x_label,
            y_label: "DAF [-]",
            curves: lower,
            stroke_width: 2,
        },
    ];
    plot_panels(path, (900, 900), &x, &panels)
}
