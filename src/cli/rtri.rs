//! `tornado-guard rtri`: the RTRI detailed equation (reconstructed) at one
//! point (D with its terms, U_cr, the worst direction), and `rtri curve`:
//! U_cr against running speed, as a table, JSON and an SVG plot.

use super::common::field_errors;
use crate::physics::coefficients::Structure;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::report::{
    CaseInfo, CurvePoint, CurveReport, CurveRequest, DirectionMode, RtriReport, RtriRequest,
};
use crate::physics::rtri::{
    AIR_DENSITY_KG_M3, CriticalWind, DValue, Displacements, SuspensionResponse, WindSide,
};
use anyhow::{Context, bail};
use clap::{Args, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

/// `rtri [OPTIONS]` evaluates one point; `rtri curve [OPTIONS]` draws the curve.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct RtriArgs {
    #[command(subcommand)]
    pub command: Option<RtriCommand>,
    #[command(flatten)]
    pub point: PointArgs,
}

#[derive(Debug, Subcommand)]
pub enum RtriCommand {
    /// Critical wind speed against running speed, 0 to the vehicle's maximum
    /// (the characteristic wind curve).
    Curve(CurveArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Json,
    Table,
}

/// Vehicle, structure, section and limit (shared by both forms).
#[derive(Debug, Args)]
pub struct CaseArgs {
    /// Rolling stock JSON file, e.g. data/rolling-stock/commuter-lead-car.json.
    #[arg(long, required = true)]
    pub vehicle: Option<PathBuf>,
    /// Track structure: selects the vehicle's coefficient set.
    #[arg(long, default_value = "flat")]
    pub structure: Structure,
    /// Curve radius in m (omit for straight track); both wind sides are evaluated.
    #[arg(long)]
    pub curve_radius_m: Option<f64>,
    /// Cant in m (needs --curve-radius-m).
    #[arg(long, default_value_t = 0.0)]
    pub cant_m: f64,
    /// Wheel load reduction limit D_lim for the critical wind speed.
    #[arg(long, default_value_t = 1.0)]
    pub limit: f64,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// One evaluation point.
#[derive(Debug, Args)]
pub struct PointArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Wind speed U in m/s.
    #[arg(long, required = true)]
    pub wind_speed: Option<f64>,
    /// Train speed V in km/h.
    #[arg(long, required = true)]
    pub train_speed_kmh: Option<f64>,
    /// Wind direction β in degrees from the heading (90: crosswind); default 90.
    #[arg(long, conflicts_with = "worst_direction")]
    pub direction_deg: Option<f64>,
    /// Evaluate D at the direction that maximises it.
    #[arg(long)]
    pub worst_direction: bool,
}

/// The characteristic wind curve.
#[derive(Debug, Args)]
pub struct CurveArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Speed step in km/h.
    #[arg(long, default_value_t = 10.0)]
    pub step_kmh: f64,
    /// Also draw the curve into this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Run `rtri` or `rtri curve`.
pub fn run(args: RtriArgs) -> anyhow::Result<()> {
    match args.command {
        Some(RtriCommand::Curve(curve)) => run_curve(curve),
        None => run_point(args.point),
    }
}

fn load_vehicle(case: &CaseArgs) -> anyhow::Result<RollingStock> {
    let path = case.vehicle.as_deref().context("--vehicle is required")?;
    RollingStock::load(path).with_context(|| format!("vehicle {}", path.display()))
}

fn run_point(p: PointArgs) -> anyhow::Result<()> {
    let (Some(wind_speed_ms), Some(train_speed_kmh)) = (p.wind_speed, p.train_speed_kmh) else {
        bail!("--wind-speed and --train-speed-kmh are required");
    };
    let request = RtriRequest {
        vehicle: load_vehicle(&p.case)?,
        structure: p.case.structure,
        curve_radius_m: p.case.curve_radius_m,
        cant_m: p.case.cant_m,
        wind_speed_ms,
        train_speed_kmh,
        direction_deg: p.direction_deg,
        worst_direction: p.worst_direction,
        d_limit: p.case.limit,
        air_density_kg_m3: AIR_DENSITY_KG_M3,
    };
    let report = request.run().map_err(field_errors)?;
    match p.case.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&report)?),
        Format::Table => print!("{}", point_table(&report)),
    }
    Ok(())
}

fn run_curve(c: CurveArgs) -> anyhow::Result<()> {
    let request = CurveRequest {
        vehicle: load_vehicle(&c.case)?,
        structure: c.case.structure,
        curve_radius_m: c.case.curve_radius_m,
        cant_m: c.case.cant_m,
        d_limit: c.case.limit,
        air_density_kg_m3: AIR_DENSITY_KG_M3,
        step_kmh: c.step_kmh,
    };
    let report = request.run().map_err(field_errors)?;
    match c.case.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&report)?),
        Format::Table => print!("{}", curve_table(&report)),
    }
    if let Some(path) = c.plot {
        plot_curve(&report, &path).with_context(|| format!("plot {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn header(info: &CaseInfo) -> String {
    let track = match info.curve_radius_m {
        None => "straight track".to_string(),
        Some(r) => format!("curve R = {} m, cant {} m", r.abs(), info.cant_m),
    };
    format!(
        "{} ({})\nvehicle {} (data_quality: {}), structure {} (coefficients {}, {}), {track}\n",
        info.model,
        info.model_version,
        info.vehicle_id,
        info.data_quality,
        info.structure,
        info.coefficient_set_id,
        info.coefficient_data_quality,
    )
}

fn side_name(side: WindSide) -> &'static str {
    match side {
        WindSide::Straight => "straight track",
        WindSide::TowardOuterRail => "wind toward the outer rail",
        WindSide::TowardInnerRail => "wind toward the inner rail",
    }
}

fn d_text(d: DValue) -> String {
    match d {
        DValue::Finite(d) => format!("{d:.4}"),
        DValue::UnstableSuspension => "infinity (suspension statically unstable)".into(),
    }
}

fn critical_text(c: &CriticalWind) -> String {
    match c {
        CriticalWind::Root { speed_ms, .. } => format!("{speed_ms:.3} m/s"),
        CriticalWind::AtLimitWithoutWind => "0 m/s (D at the limit without wind)".into(),
        CriticalWind::AboveSearchRange { upper_ms } => format!("above {upper_ms} m/s"),
    }
}

fn opt_ms(u: Option<f64>) -> String {
    u.map_or_else(|| "> 150".into(), |u| format!("{u:.3}"))
}

fn point_table(r: &RtriReport) -> String {
    let t = &r.terms;
    let mut out = header(&r.info);
    out += &format!(
        "wind {} m/s from {:.2} deg ({}), train {} km/h, {}\n\n",
        r.wind_speed_ms,
        r.direction_deg,
        match r.direction_mode {
            DirectionMode::Given => "given",
            DirectionMode::WorstForD => "worst for D",
        },
        r.train_speed_kmh,
        side_name(r.wind_side),
    );
    out += &format!("D = {}   (limit {})\n", d_text(r.d), r.info.d_limit);
    out += &format!(
        "critical wind speed U_cr = {} at the worst direction {:.2} deg ({})\n",
        critical_text(&r.critical_wind),
        r.worst_direction_deg,
        side_name(r.worst_wind_side),
    );
    out += &format!(
        "U_cr at {:.2} deg = {}\n\nterms\n",
        r.direction_deg,
        critical_text(&r.critical_wind_at_direction)
    );
    let rows = [
        ("relative wind speed U_r", t.relative_wind_speed_ms, "m/s"),
        ("yaw angle psi", t.yaw_angle_deg, "deg"),
        ("dynamic pressure q", t.dynamic_pressure_pa, "Pa"),
        ("C_S(psi)", t.c_s, ""),
        ("C_L(psi)", t.c_l, ""),
        ("C_M(psi), rail level", t.c_m, ""),
        ("side force F_S", t.side_force_n, "N"),
        ("lift F_L", t.lift_n, "N"),
        ("rolling moment M_R", t.rolling_moment_nm, "N m"),
        ("vibration alpha", t.vibration_alpha, ""),
        ("cant angle theta", t.cant_angle_deg, "deg"),
        (
            "unbalanced accel. a_u",
            t.unbalanced_acceleration_ms2,
            "m/s2",
        ),
        ("normal accel. g_n", t.normal_acceleration_ms2, "m/s2"),
        ("body lateral force F_yB", t.body_lateral_force_n, "N"),
        ("body normal load W_B", t.body_normal_load_n, "N"),
    ];
    for (name, value, unit) in rows {
        out += &format!("  {name:<28} {value:>14.6} {unit}\n");
    }
    out += &suspension_rows(&t.suspension);
    out += &format!(
        "\ncomparison: rigid D = {}, rigid U_cr at {:.2} deg = {} m/s, Kunieda D = {:.4}\n",
        d_text(r.comparison.rigid_d),
        r.direction_deg,
        opt_ms(r.comparison.rigid_critical_wind_speed_ms),
        r.comparison.kunieda_d,
    );
    out
}

fn suspension_rows(s: &SuspensionResponse) -> String {
    let row = |name: &str, v: f64, unit: &str| format!("  {name:<28} {v:>14.6} {unit}\n");
    match s {
        SuspensionResponse::Rigid {
            overturning_moment_nm,
        } => row(
            "overturning moment M",
            *overturning_moment_nm,
            "N m (rigid)",
        ),
        SuspensionResponse::Flexible {
            displacements:
                Displacements {
                    secondary_lateral_m,
                    stopper_contact,
                    secondary_roll_rad,
                    primary_lateral_m,
                    primary_roll_rad,
                    body_cg_shift_m,
                    bogie_cg_shift_m,
                },
            overturning_moment_nm,
        } => [
            row("secondary lateral y2", *secondary_lateral_m, "m"),
            format!(
                "  {:<28} {:>14}\n",
                "stopper contact",
                if *stopper_contact { "yes" } else { "no" }
            ),
            row("secondary roll phi2", *secondary_roll_rad, "rad"),
            row("primary lateral y1", *primary_lateral_m, "m"),
            row("primary roll phi1", *primary_roll_rad, "rad"),
            row("body CG shift dy_B", *body_cg_shift_m, "m"),
            row("bogie CG shift dy_T", *bogie_cg_shift_m, "m"),
            row("overturning moment M", *overturning_moment_nm, "N m"),
        ]
        .concat(),
        SuspensionResponse::Unstable {
            stage,
            roll_denominator_nm,
        } => format!(
            "  suspension UNSTABLE ({stage:?} roll denominator {roll_denominator_nm:.1} N m <= 0): D = infinity\n"
        ),
    }
}

fn curve_table(r: &CurveReport) -> String {
    let mut out = header(&r.info);
    out += &format!(
        "critical wind speed at D = {} against running speed\n\n",
        r.info.d_limit
    );
    out += "  V [km/h] | U_cr at 90 deg [m/s] | U_cr worst [m/s] | worst beta [deg] | wind side\n";
    out += "  ---------+----------------------+------------------+------------------+----------\n";
    for p in &r.points {
        out += &format!(
            "  {:>8.1} | {:>20} | {:>16} | {:>16.2} | {}\n",
            p.train_speed_kmh,
            opt_ms(p.critical_wind_speed_90_ms),
            opt_ms(p.critical_wind_speed_ms),
            p.worst_direction_deg,
            side_name(p.worst_wind_side),
        );
    }
    out
}

/// Draw U_cr (at 90° and at the worst direction) against running speed.
fn plot_curve(r: &CurveReport, path: &Path) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let series = |f: fn(&CurvePoint) -> Option<f64>| -> Vec<(f64, f64)> {
        r.points
            .iter()
            .filter_map(|p| f(p).map(|u| (p.train_speed_kmh, u)))
            .collect()
    };
    let at90 = series(|p| p.critical_wind_speed_90_ms);
    let worst = series(|p| p.critical_wind_speed_ms);
    let u_max = at90.iter().chain(&worst).map(|p| p.1).fold(10.0, f64::max);
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let caption = format!(
        "Characteristic wind curve, {} - {} ({}), {}, D = {}",
        r.info.model, r.info.vehicle_id, r.info.data_quality, r.info.structure, r.info.d_limit
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..r.max_speed_kmh, 0.0..(u_max * 1.1).ceil())?;
    chart
        .configure_mesh()
        .x_desc("running speed [km/h]")
        .y_desc("critical wind speed U_cr [m/s]")
        .draw()?;
    chart
        .draw_series(LineSeries::new(at90, &BLUE))?
        .label("wind at 90 deg")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(LineSeries::new(worst, &RED))?
        .label("worst wind direction")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::cli::{Cli, Command};
    use clap::Parser;

    use super::*;

    fn parse(args: &[&str]) -> Result<RtriArgs, clap::Error> {
        let cli = Cli::try_parse_from(args)?;
        match cli.command {
            Command::Rtri(a) => Ok(*a),
            other => panic!("{other:?}"),
        }
    }

    /// `tornado-guard rtri --vehicle v.json --wind-speed 30`, then `rest`.
    fn parse_point(rest: &[&str]) -> Result<RtriArgs, clap::Error> {
        let mut args = vec![
            "tornado-guard",
            "rtri",
            "--vehicle",
            "v.json",
            "--wind-speed",
            "30",
        ];
        args.extend_from_slice(rest);
        parse(&args)
    }

    #[test]
    fn both_forms_parse() {
        let point = parse_point(&[
            "--train-speed-kmh",
            "100",
            "--worst-direction",
            "--format",
            "json",
        ])
        .unwrap();
        assert!(point.command.is_none());
        assert_eq!(point.point.wind_speed, Some(30.0));
        assert!(point.point.worst_direction);
        assert_eq!(point.point.case.format, Format::Json);
        let curve = parse(&[
            "tornado-guard",
            "rtri",
            "curve",
            "--vehicle",
            "v.json",
            "--structure",
            "bridge",
            "--plot",
            "out.svg",
        ])
        .unwrap();
        let Some(RtriCommand::Curve(c)) = curve.command else {
            panic!("curve expected");
        };
        assert_eq!(c.case.structure, Structure::Bridge);
        assert_eq!(c.plot.as_deref(), Some(Path::new("out.svg")));
    }

    #[test]
    fn point_form_requires_its_arguments() {
        assert!(parse(&["tornado-guard", "rtri", "--vehicle", "v.json"]).is_err());
        assert!(
            parse_point(&[
                "--train-speed-kmh",
                "0",
                "--direction-deg",
                "90",
                "--worst-direction",
            ])
            .is_err()
        );
        assert!(parse(&["tornado-guard", "rtri", "curve"]).is_err());
    }

    /// The curve plot is written as SVG text with the model named.
    #[test]
    fn plot_writes_an_svg() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("data/rolling-stock/commuter-lead-car.json");
        let request = CurveRequest {
            vehicle: RollingStock::load(&path).unwrap(),
            structure: Structure::Flat,
            curve_radius_m: None,
            cant_m: 0.0,
            d_limit: 1.0,
            air_density_kg_m3: AIR_DENSITY_KG_M3,
            step_kmh: 40.0,
        };
        let report = request.run().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("curve.svg");
        plot_curve(&report, &svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg"));
        assert!(text.contains("RTRI detailed equation (reconstructed)"));
        assert!(text.contains("polyline"));
    }
}
