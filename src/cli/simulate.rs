//! `tornado-guard simulate`: the encounter simulation of the 42-DOF model
//! (`physics.md` §3, §6): D_max, D_S, DAF, lift-off and the simulated
//! duration as JSON, or the time series as CSV; optionally an SVG of the
//! wheel loads and D(t) with the load history.

use super::common::{Panel, field_errors, plot_panels, read_json};
use crate::physics::coefficients::{CoefficientSet, Structure};
use crate::physics::encounter::Encounter;
use crate::physics::input::Input;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::simulation::{
    EncounterResult, EncounterSettings, SeriesPoint, simulate_encounter_with_progress,
};
use anyhow::anyhow;
use plotters::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The summary (`d_max`, `d_s`, `daf`, `lift_off`, `simulated_s`, …).
    Json,
    /// The decimated time series of the pass.
    Csv,
}

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Rolling stock JSON file (`data/rolling-stock/*.json` format).
    #[arg(long)]
    pub vehicle: PathBuf,
    /// Encounter JSON (`data/encounters/*.json` format).
    #[arg(long)]
    pub encounter: PathBuf,
    /// Structure whose coefficient set of the vehicle is used
    /// (flat, embankment, bridge, cutting, tunnel).
    #[arg(long, default_value = "flat")]
    pub structure: String,
    /// A coefficient set JSON file to use instead of the vehicle's.
    #[arg(long)]
    pub coefficients: Option<PathBuf>,
    /// RK4 step, s [default: 0.001, smaller below 72 km/h down to 0.0001
    /// standing: 0.1 ms × max(V, V_r)/V_r].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Output format on standard output.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    pub format: Format,
    /// Include the decimated time series in the JSON output.
    #[arg(long)]
    pub series: bool,
    /// Draw the wheel loads and D(t) with the load history into this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// No progress on standard error.
    #[arg(long)]
    pub quiet: bool,
}

/// Parse a structure name as the JSON files spell it.
pub fn parse_structure(name: &str) -> anyhow::Result<Structure> {
    serde_json::from_value(serde_json::Value::String(name.to_string())).map_err(|_| {
        let names: Vec<&str> = Structure::ALL.iter().map(|s| s.as_str()).collect();
        anyhow!(
            "--structure: unknown structure `{name}` (one of {})",
            names.join(", ")
        )
    })
}

/// Read the inputs and run the simulation; `series` asks for the time series.
pub fn compute(args: &SimulateArgs, series: bool) -> anyhow::Result<EncounterResult> {
    let stock: RollingStock = read_json(&args.vehicle)?;
    let encounter: Encounter = read_json(&args.encounter)?;
    let coefficients: Option<CoefficientSet> =
        args.coefficients.as_deref().map(read_json).transpose()?;
    let structure = parse_structure(&args.structure)?;
    let settings = EncounterSettings {
        step_s: args.dt,
        include_series: series,
        ..EncounterSettings::default()
    };
    let mut last = -1;
    let quiet = args.quiet;
    let mut progress = |fraction: f64| {
        let percent = (fraction * 100.0).floor() as i32;
        if !quiet && percent / 10 > last / 10 {
            eprintln!("simulate: {percent:>3} %");
            last = percent;
        }
        true
    };
    let result = simulate_encounter_with_progress(
        &stock,
        &encounter,
        structure,
        coefficients.as_ref(),
        &settings,
        &mut progress,
    );
    match result {
        Ok(r) => Ok(r),
        Err(crate::physics::simulation::EncounterError::Invalid(errors)) => Err(field_errors(
            errors
                .into_iter()
                .map(|e| e.under(Input::request_root))
                .collect(),
        )),
        Err(e) => Err(e.into()),
    }
}

/// Run the command: read, simulate, print, plot.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let need_series = args.series || args.format == Format::Csv || args.plot.is_some();
    let mut result = compute(args, need_series)?;
    if let Some(path) = &args.plot {
        plot(path, &result)?;
    }
    if !args.series && args.format == Format::Json {
        result.series = None;
    }
    if let Err(e) = print(&result, args.format)
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        return Err(e.into());
    }
    Ok(())
}

fn print(result: &EncounterResult, format: Format) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    match format {
        Format::Json => {
            serde_json::to_writer(&mut out, result)?;
            writeln!(out)?;
        }
        Format::Csv => write_csv(&mut out, result.series.as_deref().unwrap_or_default())?,
    }
    out.flush()
}

/// CSV with the columns of [`SeriesPoint::csv_columns`], one row per point.
pub fn write_csv(out: &mut impl Write, rows: &[SeriesPoint]) -> std::io::Result<()> {
    writeln!(out, "{}", SeriesPoint::csv_columns().join(","))?;
    for row in rows {
        writeln!(out, "{}", row.csv_values().join(","))?;
    }
    Ok(())
}

/// The time axis of every panel.
const X_LABEL: &str = "t [s] (0: closest approach)";

const WHEEL_COLOURS: [RGBColor; 4] = [
    RGBColor(200, 30, 30),
    RGBColor(230, 130, 20),
    RGBColor(30, 90, 200),
    RGBColor(30, 150, 60),
];

/// Wheel loads (kN), D(t) of the windward side, then F_S, F_L (kN) and
/// M_R, M_Y, M_Z (kN·m) against t.
fn plot(path: &Path, result: &EncounterResult) -> anyhow::Result<()> {
    let rows = result.series.as_deref().unwrap_or_default();
    if rows.is_empty() {
        return Err(anyhow!("no time series to plot"));
    }
    let col = |f: &dyn Fn(&SeriesPoint) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let t = col(&|r| r.t_s);
    let windward = match result.d_max.side {
        crate::physics::simulation::Side::Left => 0,
        crate::physics::simulation::Side::Right => 1,
    };
    let side_name = ["left", "right"][windward];
    let mut loads = Vec::new();
    let mut d = Vec::new();
    for (axle, base) in WHEEL_COLOURS.iter().enumerate() {
        for s in 0..2 {
            let w = 2 * axle + s;
            let name = format!("P{}{}", axle + 1, ["L", "R"][s]);
            let mut colour = *base;
            if s != windward {
                colour = RGBColor(colour.0 / 2 + 100, colour.1 / 2 + 100, colour.2 / 2 + 100);
            }
            loads.push((name, colour, col(&|r| r.wheel_loads_n[w] / 1e3)));
        }
        let w = 2 * axle + windward;
        d.push((format!("D axle {}", axle + 1), *base, col(&|r| r.d[w])));
    }
    let panels = [
        Panel {
            title: format!(
                "Wheel loads (windward {side_name} side dark); lift-off: {}",
                if result.lift_off.occurred {
                    "wheel lift"
                } else {
                    "none"
                }
            ),
            x_label: X_LABEL,
            y_label: "kN",
            curves: loads,
            stroke_width: 1,
        },
        Panel {
            title: format!(
                "D(t), {side_name} wheels (unfiltered); D_max {:.3} filtered, D_S {:.3}",
                result.d_max.filtered.wheel, result.d_s.d.wheel
            ),
            x_label: X_LABEL,
            y_label: "D [-]",
            curves: d,
            stroke_width: 1,
        },
        Panel {
            title: "Aerodynamic forces".into(),
            x_label: X_LABEL,
            y_label: "kN",
            curves: vec![
                ("F_S".into(), RED, col(&|r| r.f_s_n / 1e3)),
                ("F_L".into(), BLUE, col(&|r| r.f_l_n / 1e3)),
            ],
            stroke_width: 1,
        },
        Panel {
            title: "Aerodynamic moments".into(),
            x_label: X_LABEL,
            y_label: "kN·m",
            curves: vec![
                ("M_R".into(), RED, col(&|r| r.m_r_nm / 1e3)),
                ("M_Y".into(), GREEN, col(&|r| r.m_y_nm / 1e3)),
                ("M_Z".into(), BLUE, col(&|r| r.m_z_nm / 1e3)),
            ],
            stroke_width: 1,
        },
    ];
    plot_panels(path, (900, 1200), &t, &panels)
}
