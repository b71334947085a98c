//! The paper's nine findings (`validation.md` §5): each statement, quoted,
//! with the checks that make it measurable on the study's data.

use crate::study::grid::TABLE2;
use crate::study::paper::Kind;
use crate::study::row::Quantity;
use crate::study::verdicts::check::{Check, Finding, check, split};
use crate::study::verdicts::data::{CurveData, StudyData};
use crate::study::verdicts::measure::{SAME, TOL_D};
use crate::study::verdicts::notes::{margin_notes, study_notes};
use crate::study::verdicts::shapes::{
    about_constant, at_end, d_max_small_at_daf_peak, differs, growing, interior_peak, largest_in,
    located, model_largest, small_for_negative,
};

/// The paper's statements, `validation.md` §5 (quoted).
pub const STATEMENTS: [&str; 9] = [
    "Figure 5: of the three vortex models, Burgers–Rott gives the largest D_max and DAF.",
    "Figure 6: D_max and DAF are largest for R_c of about 20–30 m; smaller vortices expose the car too briefly, larger ones rise too slowly.",
    "Figure 7: D_max grows with V_max (15–30 m/s); DAF stays about constant.",
    "Figure 8: D_max is smallest near c_t ≈ 0.6 and largest at c_t = 0; DAF is smallest at c_t = 1 and grows as c_t falls.",
    "Figure 9: D_max and DAF grow with the running speed V_v (0–120 km/h).",
    "Figure 10: D_max is largest near ψ ≈ +60°; DAF is largest near ψ ≈ 0°, where D_max is small; for negative ψ both are small; responses differ between +ψ and −ψ.",
    "Figure 11: D_max is largest near y ≈ +0.6 R_c; responses differ between +y and −y.",
    "Table 2: the most severe combination, after adjusting interacting parameters, is Burgers–Rott, R_c = 30 m, V_max = 30 m/s, V_m = 0.4 V_max, V_v = 120 km/h, ψ = 70°, y = 0.5 R_c.",
    "Figure 12 (Table 2 conditions, V_v from 0 to 120 km/h): D_max ≈ D_S at low speed and D_max > D_S as speed grows (DAF rises with speed); D_HBN > D_max at every speed — the RTRI equation evaluates the vortex on the safe side.",
];

/// All nine findings, in the paper's order.
pub fn evaluate(data: &StudyData) -> Vec<Finding> {
    vec![
        finding1(data),
        finding2(data),
        finding3(data),
        finding4(data),
        finding5(data),
        finding6(data),
        finding7(data),
        finding8(data),
        finding9(data),
    ]
}

/// Finding `number` shown by one figure: `checks(curve)` on each of its
/// curves, in order, with the figure's notes.
fn per_curve(
    d: &StudyData,
    number: u8,
    figure: &'static str,
    checks: impl Fn(&CurveData) -> Vec<Check>,
) -> Finding {
    let all = d.curves(figure).iter().flat_map(checks).collect();
    let statement = STATEMENTS[usize::from(number) - 1];
    Finding::new(
        number,
        (figure, Kind::OneAtATime),
        statement,
        all,
        study_notes(d, figure),
    )
}

pub(super) fn finding1(d: &StudyData) -> Finding {
    per_curve(d, 1, "fig05", |c| {
        vec![
            model_largest(c, Quantity::DMax, ""),
            model_largest(c, Quantity::Daf, ""),
        ]
    })
}

pub(super) fn finding2(d: &StudyData) -> Finding {
    let (band, paper) = ((15.0, 35.0), "for R_c about 20–30 m");
    per_curve(d, 2, "fig06", |c| {
        vec![
            largest_in(c, Quantity::DMax, band, paper),
            largest_in(c, Quantity::Daf, band, paper),
            interior_peak(
                c,
                Quantity::DMax,
                "smaller vortices too brief, larger too slow",
            ),
        ]
    })
}

pub(super) fn finding3(d: &StudyData) -> Finding {
    per_curve(d, 3, "fig07", |c| {
        vec![
            growing(c, Quantity::DMax, false, "grows with V_max"),
            about_constant(c, Quantity::Daf),
        ]
    })
}

pub(super) fn finding4(d: &StudyData) -> Finding {
    per_curve(d, 4, "fig08", |c| {
        vec![
            located(c, Quantity::DMax, false, (0.45, 0.75), "near c_t ≈ 0.6"),
            at_end(c, Quantity::DMax, true, 0.0),
            at_end(c, Quantity::Daf, false, 1.0),
            growing(c, Quantity::Daf, true, "grows as c_t falls"),
        ]
    })
}

pub(super) fn finding5(d: &StudyData) -> Finding {
    per_curve(d, 5, "fig09", |c| {
        vec![
            growing(c, Quantity::DMax, false, "grows with V_v"),
            growing(c, Quantity::Daf, false, "grows with V_v"),
        ]
    })
}

pub(super) fn finding6(d: &StudyData) -> Finding {
    per_curve(d, 6, "fig10", |c| {
        vec![
            largest_in(c, Quantity::DMax, (45.0, 75.0), "near ψ ≈ +60°"),
            largest_in(c, Quantity::Daf, (-15.0, 15.0), "near ψ ≈ 0°"),
            d_max_small_at_daf_peak(c),
            small_for_negative(c, Quantity::DMax),
            small_for_negative(c, Quantity::Daf),
            differs(c, Quantity::DMax, "ψ"),
        ]
    })
}

pub(super) fn finding7(d: &StudyData) -> Finding {
    per_curve(d, 7, "fig11", |c| {
        vec![
            largest_in(c, Quantity::DMax, (0.4, 0.8), "near y ≈ +0.6 R_c"),
            differs(c, Quantity::DMax, "y"),
        ]
    })
}

/// Table 2 against the study's own optima and its largest D_max.
pub(super) fn finding8(d: &StudyData) -> Finding {
    let on = |figure: &str, check: &dyn Fn(&CurveData) -> Check| -> Vec<Check> {
        d.curves(figure).iter().map(check).collect()
    };
    let d_max = Quantity::DMax;
    let mut checks = [
        on("fig05", &|c| {
            model_largest(c, d_max, " (Table 2: Burgers–Rott)")
        }),
        on("fig06", &|c| {
            largest_in(c, d_max, (20.0, 40.0), "near Table 2's R_c = 30 m")
        }),
        on("fig07", &|c| at_end(c, d_max, true, TABLE2.v_max_ms)),
        on("fig09", &|c| at_end(c, d_max, true, TABLE2.train_speed_kmh)),
        on("fig10", &|c| {
            largest_in(c, d_max, (55.0, 85.0), "near Table 2's ψ = 70°")
        }),
        on("fig11", &|c| {
            largest_in(c, d_max, (0.3, 0.7), "near Table 2's y = 0.5 R_c")
        }),
    ]
    .concat();
    checks.push(table2_most_severe(d));
    let mut notes = study_notes(d, "table2");
    let failed: usize = d
        .figures
        .iter()
        .flat_map(|f| f.rows())
        .filter(|r| !r.is_ok())
        .count();
    if failed > 0 {
        notes.push(format!(
            "{failed} rows of the whole study have no D (see the other findings); they cannot \
             be compared with Table 2"
        ));
    }
    notes.push(
        "c_t = 0.4 is the paper's choice for realism (observed winter tornadoes), not a \
         maximum of Figure 8, so it is not checked; `study worst-case` searches all seven \
         parameters together"
            .into(),
    );
    Finding::new(8, ("table2", Kind::Table2), STATEMENTS[7], checks, notes)
}

/// Table 2's D_max is the largest of every simulation of the study.
fn table2_most_severe(d: &StudyData) -> Check {
    check(
        "Table 2's D_max is the largest of every encounter of this study with a D".into(),
        || {
            let table2 = d.curves("table2").first()?.rows.first()?;
            let t = table2.d_max?;
            let (worst, at) = d
                .figures
                .iter()
                .flat_map(|f| f.rows())
                .filter_map(|r| r.d_max.map(|v| (v, r)))
                .max_by(|a, b| a.0.total_cmp(&b.0))?;
            Some((
                t >= worst - TOL_D,
                format!(
                    "Table 2 D_max {t:.3}{}; largest {worst:.3} ({})",
                    if table2.lifted() { " (wheel lift)" } else { "" },
                    at.point().describe(false)
                ),
            ))
        },
    )
}

pub(super) fn finding9(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    let mut notes = study_notes(d, "fig12");
    if let Some(c) = d.curves("fig12").first() {
        checks.push(check(
            format!("D_max ≈ D_S at the lowest speed (|DAF − 1| ≤ {SAME})"),
            || {
                let &(v, first) = c.series(Quantity::Daf).first()?;
                Some((
                    (first - 1.0).abs() <= SAME,
                    format!("DAF {first:.3} at {v} km/h"),
                ))
            },
        ));
        checks.push(growing(c, Quantity::Daf, false, "rises with speed"));
        checks.push(check("D_max > D_S at the highest speed".into(), || {
            let r = c.rows.last()?;
            let (m, s) = (r.d_max?, r.d_s?);
            Some((
                m > s + TOL_D,
                format!("D_max {m:.3}, D_S {s:.3} at {} km/h", r.train_speed_kmh),
            ))
        }));
        checks.push(hbn_above(c));
        notes.extend(margin_notes(c));
    }
    Finding::new(9, ("fig12", Kind::Comparison), STATEMENTS[8], checks, notes)
}

/// D_HBN > D_max at every speed (every speed needs both); when it fails,
/// also D_HBN > D_qs: whether the RTRI equation covers the car's static
/// response to the vortex and not its dynamics, or neither.
fn hbn_above(c: &CurveData) -> Check {
    split(c, Quantity::DMax, &[Quantity::DQs], |q| {
        check(format!("D_HBN > {} at every speed", q.label()), || {
            let pairs: Vec<(f64, f64, f64)> = c
                .rows
                .iter()
                .map(|r| Some((r.train_speed_kmh, r.get(q)?, r.d_hbn?)))
                .collect::<Option<_>>()?;
            let below: Vec<String> = pairs
                .iter()
                .filter(|(_, m, h)| h <= m)
                .map(|(v, m, h)| format!("{v} km/h (D_HBN {h:.3} ≤ {} {m:.3})", q.label()))
                .collect();
            Some((
                below.is_empty(),
                if below.is_empty() {
                    format!("at all {} speeds", pairs.len())
                } else {
                    format!(
                        "not at {} of {} speeds: {}",
                        below.len(),
                        pairs.len(),
                        below.join(", ")
                    )
                },
            ))
        })
    })
}
