//! `tornado-guard loads`: the aerodynamic load time series of one encounter
//! (`physics.md` §3–4), as JSON or CSV, optionally drawn as an SVG.

use crate::physics::coefficients::{CoefficientSet, FieldError};
use crate::physics::encounter::Encounter;
use crate::physics::load_series::{DEFAULT_DT, LoadSample, LoadSeries, load_series};
use anyhow::{Context, anyhow};
use plotters::prelude::*;
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The shipped default: commuter lead car on flat ground (`reference-data.md` §3).
const DEFAULT_COEFFICIENTS: &str =
    include_str!("../../data/coefficients/commuter-lead-car-flat.json");

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Json,
    Csv,
}

#[derive(Debug, clap::Args)]
pub struct LoadsArgs {
    /// Encounter JSON (model, core_radius_m, v_max_ms, c_t or v_m_ms,
    /// train_speed_kmh, psi_deg, y_m, rotation).
    #[arg(long)]
    pub encounter: PathBuf,
    /// Aerodynamic coefficient set JSON [default: shipped commuter-lead-car-flat].
    #[arg(long)]
    pub coefficients: Option<PathBuf>,
    /// Sampling step, s.
    #[arg(long, default_value_t = DEFAULT_DT)]
    pub dt: f64,
    /// Output format on standard output.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    pub format: Format,
    /// Also draw F_S*(t) and the loads into this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Run the command: read, compute, print, plot.
pub fn run(args: &LoadsArgs) -> anyhow::Result<()> {
    let encounter: Encounter = read_json(&args.encounter)?;
    let coefficients: CoefficientSet = match &args.coefficients {
        Some(path) => read_json(path)?,
        None => serde_json::from_str(DEFAULT_COEFFICIENTS).context("shipped coefficient set")?,
    };
    let series = load_series(&encounter, &coefficients, args.dt).map_err(field_errors)?;
    if let Err(e) = print(&series, args.format)
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        return Err(e.into());
    }
    if let Some(path) = &args.plot {
        plot(path, &series)?;
    }
    Ok(())
}

/// Print the series on standard output (a closed pipe, as with `| head`,
/// is the caller's business).
fn print(series: &LoadSeries, format: Format) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    match format {
        Format::Json => {
            serde_json::to_writer(&mut out, series)?;
            writeln!(out)?;
        }
        Format::Csv => write_csv(&mut out, &series.series)?,
    }
    out.flush()
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

fn field_errors(errors: Vec<FieldError>) -> anyhow::Error {
    let lines: Vec<String> = errors.iter().map(|e| format!("  {e}")).collect();
    anyhow!("invalid input:\n{}", lines.join("\n"))
}

/// CSV with the columns of [`LoadSample::CSV_COLUMNS`], one row per sample.
pub fn write_csv(out: &mut impl Write, rows: &[LoadSample]) -> std::io::Result<()> {
    writeln!(out, "{}", LoadSample::CSV_COLUMNS.join(","))?;
    for row in rows {
        writeln!(out, "{}", row.csv_values().join(","))?;
    }
    Ok(())
}

/// A padded value range of the given series (at least ±1 around a constant).
fn value_range<'a>(values: impl Iterator<Item = &'a [f64]>) -> Range<f64> {
    let (lo, hi) = values
        .flat_map(|v| v.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return -1.0..1.0;
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    (lo - pad)..(hi + pad)
}

/// One panel: several named curves over t, one unit.
struct Panel<'a> {
    title: &'a str,
    y_label: &'a str,
    curves: Vec<(&'a str, RGBColor, Vec<f64>)>,
}

/// Draw F_S*(t), then F_S and F_L in kN, then M_R, M_Y and M_Z in kN·m.
fn plot(path: &Path, series: &LoadSeries) -> anyhow::Result<()> {
    let rows = &series.series;
    let col = |f: fn(&LoadSample) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let t = col(|r| r.t_s);
    let panels = [
        Panel {
            title: "Dimensionless side force F_S* (paper eq. 9)",
            y_label: "F_S* [-]",
            curves: vec![("F_S*", RED, col(|r| r.f_s_star.unwrap_or(f64::NAN)))],
        },
        Panel {
            title: "Forces",
            y_label: "kN",
            curves: vec![
                ("F_S", RED, col(|r| r.f_s_n / 1e3)),
                ("F_L", BLUE, col(|r| r.f_l_n / 1e3)),
            ],
        },
        Panel {
            title: "Moments",
            y_label: "kN·m",
            curves: vec![
                ("M_R", RED, col(|r| r.m_r_nm / 1e3)),
                ("M_Y", GREEN, col(|r| r.m_y_nm / 1e3)),
                ("M_Z", BLUE, col(|r| r.m_z_nm / 1e3)),
            ],
        },
    ];
    let root = SVGBackend::new(path, (900, 960)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    for (area, panel) in root.split_evenly((3, 1)).iter().zip(&panels) {
        draw_panel(area, &t, panel)?;
    }
    root.present().map_err(plot_error)?;
    Ok(())
}

fn plot_error(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing the plot: {e}")
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    t: &[f64],
    panel: &Panel,
) -> anyhow::Result<()> {
    let t_range = value_range(std::iter::once(t));
    let t_range = (t[0].min(t_range.start))..(t[t.len() - 1].max(t_range.end));
    let finite: Vec<Vec<f64>> = panel
        .curves
        .iter()
        .map(|(_, _, v)| v.iter().copied().filter(|x| x.is_finite()).collect())
        .collect();
    let y_range = value_range(finite.iter().map(Vec::as_slice));
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(t_range, y_range)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.y_label)
        .draw()
        .map_err(plot_error)?;
    for (name, colour, values) in &panel.curves {
        let points = t
            .iter()
            .copied()
            .zip(values.iter().copied())
            .filter(|(_, y)| y.is_finite());
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(plot_error)?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}
