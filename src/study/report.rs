//! `report.md` of `study paper`: for each of the paper's nine findings its
//! statement, this product's numbers and figure, and the verdict with its
//! reason ([`crate::study::verdicts`]); the vehicle and coefficient data
//! used, said to be representative; how the study ran.

use crate::physics::coefficients::{CoefficientSet, Structure};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::simulation::{SETTLE_HOLD_S, SETTLE_RAMP_S, STEADY_AVERAGE_S};
use crate::physics::vehicle::{Vehicle, modes};
use crate::study::paper::Kind;
use crate::study::row::{Quantity, Row};
use crate::study::run::RunSettings;
use crate::study::search::{self, Objective, SearchResult, SearchSettings};
use crate::study::verdicts::{CurveData, FigureData, Finding};
use std::fmt::Write;

/// What the report says about how the study ran.
pub struct RunSummary<'a> {
    pub stock: &'a RollingStock,
    pub structure: Structure,
    pub settings: RunSettings,
    /// Rows over all figures, and distinct simulations.
    pub rows: usize,
    pub simulations: usize,
}

/// The verdict table: finding, figure, verdict, reason (Markdown).
pub fn verdict_table(findings: &[Finding]) -> String {
    let mut s = String::from(
        "| # | paper's finding | figure | verdict | reason | where it differs |\n\
         | --- | --- | --- | --- | --- | --- |\n",
    );
    for f in findings {
        let _ = writeln!(
            s,
            "| {} | {} | [{}]({}) | **{}** | {} | {} |",
            f.number,
            f.statement.replace('|', "\\|"),
            f.figure,
            figure_file(f),
            f.verdict.as_str(),
            f.reason().replace('|', "\\|"),
            f.likely_reason().replace('|', "\\|")
        );
    }
    s
}

/// The short verdict table: finding, verdict, how many checks hold (Markdown).
pub fn summary_table(findings: &[Finding]) -> String {
    let mut s = String::from(
        "| # | paper's finding | verdict | checks | failed checks differ in |\n\
             | --- | --- | --- | --- | --- |\n",
    );
    for f in findings {
        let held = f.checks.iter().filter(|c| c.holds == Some(true)).count();
        let open = f.checks.iter().filter(|c| c.holds.is_none()).count();
        let _ = writeln!(
            s,
            "| {} | {} | **{}** | {held} of {} hold{} | {} |",
            f.number,
            f.statement.replace('|', "\\|"),
            f.verdict.as_str(),
            f.checks.len(),
            if open > 0 {
                format!(", {open} not evaluable (no D)")
            } else {
                String::new()
            },
            f.loci_summary()
        );
    }
    s
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:.3}"))
}

/// A compact table of a curve: per point, the varied value, D_max, D_S,
/// DAF, D_HBN, D_qs and DAF's two factors, lift-off or the failure.
fn curve_table(c: &CurveData) -> String {
    let mut s = format!(
        "| {} | D_max | D_S | DAF | D_HBN | D_qs | load factor | dynamic factor | note |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        c.varied.label()
    );
    for r in &c.rows {
        let x = r.point().get(c.varied);
        let x = if c.varied == crate::study::grid::Parameter::Model {
            format!("{:?}", r.model)
        } else {
            format!("{x}")
        };
        let _ = writeln!(
            s,
            "| {x} | {} | {} | {} | {} | {} | {} | {} | {} |",
            fmt(r.get(Quantity::DMax)),
            fmt(r.get(Quantity::DS)),
            fmt(r.get(Quantity::Daf)),
            fmt(r.get(Quantity::DHbn)),
            fmt(r.get(Quantity::DQs)),
            fmt(r.get(Quantity::LoadFactor)),
            fmt(r.get(Quantity::DynamicFactor)),
            note(r)
        );
    }
    s
}

fn note(r: &Row) -> String {
    if !r.is_ok() {
        let first = r
            .status
            .as_str()
            .split(':')
            .take(2)
            .collect::<Vec<_>>()
            .join(":");
        return format!("no D ({first})");
    }
    let mut notes = Vec::new();
    if r.lifted() {
        notes.push(format!(
            "wheel lift ({:.3} s)",
            r.lift_off_longest_s.unwrap_or_default()
        ));
    }
    if !r.quasi_static_error.is_empty() {
        notes.push(format!("no D_qs ({})", r.quasi_static_error));
    }
    notes.join("; ")
}

/// The file a finding links to: its figure's SVG, or Table 2's CSV.
fn figure_file(f: &Finding) -> String {
    if f.kind == Kind::Table2 {
        "table2.csv".into()
    } else {
        format!("{}.svg", f.figure)
    }
}

/// A row of a finding's check table; a part of a failed check is indented.
fn check_row(s: &mut String, c: &crate::study::verdicts::Check, indent: &str) {
    let _ = writeln!(
        s,
        "| {indent}{} | {} | {} |",
        c.claim.replace('|', "\\|"),
        match c.holds {
            Some(true) => "yes",
            Some(false) => "**no**",
            None => "not evaluable",
        },
        match c.spread {
            Some(x) => format!("{}; max/min along the curve {x:.3}", c.evidence),
            None => c.evidence.clone(),
        }
        .replace('|', "\\|")
    );
}

fn finding_section(s: &mut String, f: &Finding, figure: Option<&FigureData>) {
    let _ = writeln!(s, "## Finding {}\n", f.number);
    let _ = writeln!(s, "> {}\n", f.statement);
    if f.kind != Kind::Table2 {
        let _ = writeln!(s, "![{}]({}.svg)\n", f.figure, f.figure);
    }
    let _ = writeln!(s, "Data: [`{}.csv`]({}.csv).\n", f.figure, f.figure);
    s.push_str("| check | holds | numbers |\n| --- | --- | --- |\n");
    for c in &f.checks {
        check_row(s, c, "");
        for part in &c.parts {
            check_row(s, part, "↳ ");
        }
    }
    let _ = writeln!(
        s,
        "\n**Verdict: {}** — {}.\n",
        f.verdict.as_str(),
        f.reason()
    );
    let why = f.likely_reason();
    if !why.is_empty() {
        let _ = writeln!(s, "**Where it differs:** {why}.\n");
    }
    for n in &f.notes {
        let _ = writeln!(s, "- {n}");
    }
    if !f.notes.is_empty() {
        s.push('\n');
    }
    if let Some(fig) = figure {
        for c in &fig.curves {
            let _ = writeln!(
                s,
                "<details><summary>{}: every point</summary>\n\n{}\n</details>\n",
                c.label,
                curve_table(c)
            );
        }
    }
}

fn data_section(s: &mut String, stock: &RollingStock, set: Option<&CoefficientSet>) {
    s.push_str("## Vehicle and coefficient data used\n\n");
    let _ = writeln!(
        s,
        "These are the shipped **representative** data sets (`reference-data.md`), typical \
         values and not measurements of a real car, and not the paper's vehicle or wind-tunnel \
         coefficients (which the paper does not publish). Every number in this report is this \
         product's model with these data; a disagreement with the paper can come from the data \
         as much as from the model.\n"
    );
    let _ = writeln!(
        s,
        "- Vehicle `{}` ({}), data quality `{}`: body {} kg, bogie {} kg (incl. wheelsets of {} kg), \
         h_B {} m, h_T {} m, b {} m, body {} × {} × {} m; secondary {} springs k_y {} N/m, \
         k_z {} N/m at ±{} m, h₂ {} m, stopper {} m at {} N/m; primary {} springs k_y {} N/m, \
         k_z {} N/m at ±{} m; α(V) = {} + {}·V[km/h]; 42-DOF parameters beyond these: {}.",
        stock.id,
        stock.name,
        stock.data_quality,
        stock.body_mass_kg,
        stock.bogie_mass_kg,
        stock.wheelset_mass_kg,
        stock.body_cg_height_m,
        stock.bogie_cg_height_m,
        stock.contact_half_distance_m,
        stock.body_length_m,
        stock.body_width_m,
        stock.body_height_m,
        stock.secondary.count,
        stock.secondary.lateral_stiffness_n_per_m,
        stock.secondary.vertical_stiffness_n_per_m,
        stock.secondary.half_spacing_m,
        stock.secondary.height_m,
        stock.secondary.stopper_clearance_m,
        stock.secondary.stopper_stiffness_n_per_m,
        stock.primary.count,
        stock.primary.lateral_stiffness_n_per_m,
        stock.primary.vertical_stiffness_n_per_m,
        stock.primary.half_spacing_m,
        stock.vibration.alpha0,
        stock.vibration.alpha1_per_kmh,
        if stock.dynamics.is_some() {
            "the file's `dynamics`"
        } else {
            "`vehicle-model.md` §3 defaults"
        }
    );
    if let Some(modes) = sway_modes(stock) {
        let _ = writeln!(
            s,
            "- The car body's sway modes (lateral + roll, the ones a side load excites; \
             undamped, standing, `tornado-guard modes`): {modes}. The dampers are those of \
             `vehicle-model.md` §3 (secondary lateral 20 kN·s/m per air spring)."
        );
    }
    if let Some(c) = set {
        let at90 = |v: &[f64]| {
            c.yaw_deg
                .iter()
                .position(|&y| y == 90.0)
                .map_or(f64::NAN, |i| v[i])
        };
        let _ = writeln!(
            s,
            "- Coefficients `{}` ({}), data quality `{}`: L {} m, H {} m, A {} m², moment \
             reference {} m above rail; at 90° C_S {}, C_L {}, C_M {}; source: {}.",
            c.id,
            c.structure.as_str(),
            c.data_quality,
            c.reference_length_m,
            c.reference_height_m,
            c.reference_area_m2,
            c.moment_reference_height_m,
            at90(&c.c_s),
            at90(&c.c_l),
            at90(&c.c_m),
            c.source
        );
    }
    s.push('\n');
}

/// The body sway modes of the car's eigen-analysis, "name f Hz (period T s)".
fn sway_modes(stock: &RollingStock) -> Option<String> {
    let vehicle = Vehicle::from_rolling_stock(stock).ok()?;
    let eq = vehicle.static_equilibrium().ok()?;
    let listed: Vec<String> = modes::analyse(&vehicle, &eq)
        .modes
        .iter()
        .filter(|m| m.name.starts_with("body") && m.name.contains("sway"))
        .map(|m| {
            format!(
                "{} {:.3} Hz (period {:.2} s)",
                m.name,
                m.frequency_hz,
                1.0 / m.frequency_hz
            )
        })
        .collect();
    (!listed.is_empty()).then(|| listed.join(", "))
}

fn method_section(s: &mut String, run: &RunSummary) {
    let _ = writeln!(
        s,
        "## How the study ran\n\n\
         - One encounter simulation of the 42-DOF model per point (`physics::simulation`): \
         settle {SETTLE_RAMP_S} s ramp + {SETTLE_HOLD_S} s hold of the window's start loads, \
         the pass, and the steady-wind run for D_S ({SETTLE_RAMP_S} + {SETTLE_HOLD_S} s, then \
         {STEADY_AVERAGE_S} s averaged). D_max and D_S are the filtered worst wheel \
         (`physics.md` §6); DAF = D_max / D_S; D_HBN is the RTRI detailed equation \
         (reconstructed) at U = V_max, β = 90°, V_v, straight track.\n\
         - D_qs, the quasi-static response (`physics::quasi_static`): the car's static \
         equilibrium under the encounter's loads at each instant of the pass ({} samples per \
         R_c/V_r), its largest D (worst wheel). It splits the amplification exactly: DAF = \
         (D_qs/D_S) · (D_max/D_qs), the **load factor** (how much more the encounter's worst \
         instant loads the car than the steady wind of V_max at 90°) times the **dynamic \
         factor** (what the car's inertia, damping and modes add over its static response to \
         the same load history). A check that fails is made again on the parts (D_qs for \
         D_max; both factors for DAF, rows marked ↳): where they fail says whether this \
         product differs from the paper in the quasi-static response or in the dynamics.\n\
         - RK4 step: 0.1 ms × max(V_v, V_r)/V_r, capped at {} s (1.67 ms at 120 km/h, 0.1 ms \
         standing); lift-off sub-steps {}; runs up to {} s simulated and {} steps (longer \
         ones are refused, and their rows say so).\n\
         - Rotation counter-clockwise (σ = +1), ρ = 1.225 kg/m³, structure `{}`.\n\
         - {} rows in the figure CSVs, {} distinct simulations (a point shared by figures is \
         simulated once).\n",
        crate::physics::quasi_static::SAMPLES_PER_CORE_TIME,
        run.settings.max_step_s,
        run.settings.event_substeps,
        run.settings.limits.max_simulated_s,
        run.settings.limits.max_steps,
        run.structure.as_str(),
        run.rows,
        run.simulations
    );
}

/// The whole `report.md`.
pub fn paper_report(findings: &[Finding], figures: &[FigureData], run: &RunSummary) -> String {
    let mut s = String::from(
        "# The paper's parameter study, reproduced\n\n\
         Nagumo & Misu (`../shared/spec/paper-nagumo-misu.md`) §3–4: Figures 5–12 and Table 2, \
         one parameter at a time from the Table 1 basic values, with this product's model and \
         the shipped data. Each verdict is computed from the CSVs by `study::verdicts`; a \
         finding this product does not reproduce is reported as such.\n\n",
    );
    s.push_str(&verdict_table(findings));
    s.push('\n');
    data_section(&mut s, run.stock, run.stock.coefficients(run.structure));
    method_section(&mut s, run);
    for f in findings {
        let figure = figures.iter().find(|d| d.id == f.figure);
        finding_section(&mut s, f, figure);
    }
    s
}

/// What `worst-case.md` reports.
pub struct WorstCase<'a> {
    pub coarse: &'a [Row],
    /// Every search evaluation, in order (Table 2 first).
    pub searched: &'a [Row],
    pub table2: &'a Row,
    /// Per objective, the search from each start.
    pub results: &'a [(Objective, Vec<SearchResult>)],
    pub settings: SearchSettings,
    pub stock: &'a RollingStock,
}

/// The best row of an objective's searches.
fn best_of(objective: Objective, found: &[SearchResult]) -> Option<&Row> {
    found
        .iter()
        .map(|r| &r.best)
        .max_by(|a, b| objective.compare(a, b))
}

fn parameters_table(s: &mut String, rows: &[(&str, &Row)]) {
    let head: Vec<&str> = rows.iter().map(|(n, _)| *n).collect();
    let _ = writeln!(s, "| | {} |", head.join(" | "));
    let _ = writeln!(s, "|---{}|", " | ---".repeat(rows.len()));
    let line = |s: &mut String, name: &str, f: &dyn Fn(&Row) -> String| {
        let cells: Vec<String> = rows.iter().map(|(_, r)| f(r)).collect();
        let _ = writeln!(s, "| {name} | {} |", cells.join(" | "));
    };
    line(s, "vortex model", &|r| format!("{:?}", r.model));
    line(s, "R_c [m]", &|r| format!("{}", r.core_radius_m));
    line(s, "V_max [m/s]", &|r| format!("{}", r.v_max_ms));
    line(s, "c_t", &|r| format!("{}", r.c_t));
    line(s, "V_v [km/h]", &|r| format!("{}", r.train_speed_kmh));
    line(s, "ψ [°]", &|r| format!("{}", r.psi_deg));
    line(s, "y / R_c", &|r| format!("{}", r.y_over_rc));
    line(s, "D_max", &|r| fmt(r.d_max));
    line(s, "lift-off, longest [s]", &|r| {
        r.lift_off_longest_s.map_or("—".into(), |t| {
            if r.lifted() {
                format!("{t:.3}")
            } else {
                "none".into()
            }
        })
    });
    line(s, "D_max side-averaged", &|r| fmt(r.d_max_side));
    line(s, "D_S", &|r| fmt(r.d_s));
    line(s, "DAF", &|r| fmt(r.daf));
    line(s, "D_qs (quasi-static)", &|r| fmt(r.d_qs));
    line(s, "load factor D_qs/D_S", &|r| fmt(r.load_factor));
    line(s, "dynamic factor D_max/D_qs", &|r| fmt(r.dynamic_factor));
    line(s, "D_HBN (β = 90°)", &|r| fmt(r.d_hbn));
    line(s, "status", &|r| r.status.as_str().to_string());
}

/// The one-paragraph comparison of an objective's best with Table 2.
fn comparison(objective: Objective, best: &Row, table2: &Row) -> String {
    let order = objective.compare(best, table2);
    let (b, t) = match objective {
        Objective::DMax => (best.d_max, table2.d_max),
        Objective::Daf => (best.daf, table2.daf),
    };
    let what = match objective {
        Objective::DMax => "D_max (ties at 1 broken by the lift-off duration)",
        Objective::Daf => "DAF",
    };
    let verdict = if order.is_gt() {
        "the search found an encounter more severe than Table 2's"
    } else {
        "no encounter found is more severe than Table 2's"
    };
    format!(
        "{}: {verdict} — {what} {} against Table 2's {}.",
        objective.name(),
        fmt(b),
        fmt(t)
    )
}

/// The short comparison printed by `study worst-case`.
pub fn worst_case_summary(table2: &Row, results: &[(Objective, Vec<SearchResult>)]) -> String {
    let mut s = String::new();
    for (objective, found) in results {
        if let Some(best) = best_of(*objective, found) {
            let _ = writeln!(
                s,
                "{} (model {})",
                comparison(*objective, best, table2),
                best.point().describe(true)
            );
        }
    }
    s
}

/// The whole `worst-case.md`.
pub fn worst_case_report(w: &WorstCase) -> String {
    let mut s = String::from(
        "# The worst encounter over the whole parameter space\n\n\
         All seven parameters of the paper's Table 1 together, within its ranges (R_c 10–100 m, \
         V_max 15–30 m/s, c_t 0–1, V_v 0–120 km/h, ψ −90–90°, y −R_c–R_c, three vortex models): \
         a coarse grid (`study::search::coarse_grid`), then a compass search from its best points \
         for each objective, compared with the paper's Table 2. Vehicle: `",
    );
    let _ = writeln!(
        s,
        "{}` (data quality `{}`: representative values, not the paper's vehicle).\n",
        w.stock.id, w.stock.data_quality
    );
    let _ = writeln!(
        s,
        "- Coarse grid: {} encounters ([`coarse.csv`](coarse.csv)); search: {} evaluations \
         ([`search.csv`](search.csv), Table 2 first); each search stops after {} step halvings \
         or {} evaluations.\n",
        w.coarse.len(),
        w.searched.len(),
        w.settings.halvings,
        w.settings.max_evaluations
    );
    for (objective, found) in w.results {
        let Some(best) = best_of(*objective, found) else {
            continue;
        };
        let _ = writeln!(s, "## {}\n", objective.name());
        let _ = writeln!(s, "{}\n", comparison(*objective, best, w.table2));
        parameters_table(&mut s, &[("found", best), ("Table 2", w.table2)]);
        s.push('\n');
        for (i, r) in found.iter().enumerate() {
            let _ = writeln!(
                s,
                "- search {}: {} evaluations, {} moves, final steps {:?} (R_c, V_max, c_t, V_v, ψ, y/R_c)",
                i + 1,
                r.evaluations,
                r.moves,
                r.steps
            );
        }
        s.push('\n');
        let top = search::best_rows(w.coarse, *objective, 5);
        let _ = writeln!(s, "Best coarse-grid points:\n");
        let named: Vec<(String, &Row)> = top
            .iter()
            .enumerate()
            .map(|(i, r)| (format!("#{}", i + 1), r))
            .collect();
        let refs: Vec<(&str, &Row)> = named.iter().map(|(n, r)| (n.as_str(), *r)).collect();
        parameters_table(&mut s, &refs);
        s.push('\n');
    }
    let all: Vec<&Row> = w.coarse.iter().chain(w.searched).collect();
    let notes = crate::study::verdicts::data_notes(&all);
    if !notes.is_empty() {
        s.push_str("## What the data say about themselves\n\n");
        for n in notes {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}
