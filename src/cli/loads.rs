//! `tornado-guard loads`: the aerodynamic load time series of one encounter
//! (`physics.md` §3–4), as JSON or CSV, optionally drawn as an SVG.

use super::common::{Panel, field_errors, plot_panels, read_json};
use crate::physics::coefficients::CoefficientSet;
use crate::physics::encounter::Encounter;
use crate::physics::input::Input;
use crate::physics::load_series::{DEFAULT_DT, LoadSample, LoadSeries, load_series};
use anyhow::Context;
use plotters::prelude::*;
use std::io::Write;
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

/// The pointer roots of the inputs in this command's messages: the
/// encounter file's fields as they are, the others as in the request body
/// ([`Input::request_root`]: the set's under `/coefficients`, `--dt` as `/dt_s`).
fn input_root(input: Input) -> &'static str {
    match input {
        Input::Encounter => "",
        other => other.request_root(),
    }
}

/// Run the command: read, compute, print, plot.
pub fn run(args: &LoadsArgs) -> anyhow::Result<()> {
    let encounter: Encounter = read_json(&args.encounter)?;
    let coefficients: CoefficientSet = match &args.coefficients {
        Some(path) => read_json(path)?,
        None => serde_json::from_str(DEFAULT_COEFFICIENTS).context("shipped coefficient set")?,
    };
    let series = load_series(&encounter, &coefficients, args.dt)
        .map_err(|e| field_errors(e.into_iter().map(|e| e.under(input_root)).collect()))?;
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

/// CSV with the columns of [`LoadSample::CSV_COLUMNS`], one row per sample.
pub fn write_csv(out: &mut impl Write, rows: &[LoadSample]) -> std::io::Result<()> {
    writeln!(out, "{}", LoadSample::CSV_COLUMNS.join(","))?;
    for row in rows {
        writeln!(out, "{}", row.csv_values().join(","))?;
    }
    Ok(())
}

/// Draw F_S*(t), then F_S and F_L in kN, then M_R, M_Y and M_Z in kN·m.
fn plot(path: &Path, series: &LoadSeries) -> anyhow::Result<()> {
    let rows = &series.series;
    let col = |f: fn(&LoadSample) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let t = col(|r| r.t_s);
    let panels = [
        Panel {
            title: "Dimensionless side force F_S* (paper eq. 9)".into(),
            x_label: "t [s]",
            y_label: "F_S* [-]",
            curves: vec![("F_S*".into(), RED, col(|r| r.f_s_star.unwrap_or(f64::NAN)))],
            stroke_width: 2,
        },
        Panel {
            title: "Forces".into(),
            x_label: "t [s]",
            y_label: "kN",
            curves: vec![
                ("F_S".into(), RED, col(|r| r.f_s_n / 1e3)),
                ("F_L".into(), BLUE, col(|r| r.f_l_n / 1e3)),
            ],
            stroke_width: 2,
        },
        Panel {
            title: "Moments".into(),
            x_label: "t [s]",
            y_label: "kN·m",
            curves: vec![
                ("M_R".into(), RED, col(|r| r.m_r_nm / 1e3)),
                ("M_Y".into(), GREEN, col(|r| r.m_y_nm / 1e3)),
                ("M_Z".into(), BLUE, col(|r| r.m_z_nm / 1e3)),
            ],
            stroke_width: 2,
        },
    ];
    plot_panels(path, (900, 960), &t, &panels)
}
