//! The shape checks of one curve, each a claim of the paper in measurable
//! form ([`measure`](crate::study::verdicts::measure)), made on the
//! quantity and, when it fails, on its parts.

use crate::study::row::Quantity;
use crate::study::verdicts::check::{Check, check, split};
use crate::study::verdicts::data::{CurveData, MODEL_NAMES};
use crate::study::verdicts::measure::{
    CONSTANT_SPREAD, DIFFER, Extremum, SMALL_FRACTION, TOL_DAF, asymmetry, at, grows, maximum,
    minimum, relative_spread, tol,
};

/// The evidence with the count of the curve's points that have no value.
fn with_missing(curve: &CurveData, q: Quantity, evidence: String) -> String {
    let missing = curve.rows.iter().filter(|r| r.get(q).is_none()).count();
    if missing == 0 {
        evidence
    } else {
        format!(
            "{evidence} ({missing} of {} points without {})",
            curve.rows.len(),
            q.label()
        )
    }
}

/// The check `"{curve}: {claim(q)}"` of `test(q, series of q)` on the
/// curve, made on `q` and, when it fails, on each of q's parts; the
/// evidence counts the points without a value.
fn shape(
    curve: &CurveData,
    q: Quantity,
    claim: impl Fn(Quantity) -> String,
    test: impl Fn(Quantity, Vec<(f64, f64)>) -> Option<(bool, String)>,
) -> Check {
    split(curve, q, q.parts(), |q| {
        check(format!("{}: {}", curve.label, claim(q)), || {
            let (holds, evidence) = test(q, curve.series(q))?;
            Some((holds, with_missing(curve, q, evidence)))
        })
    })
}

fn extreme(s: &[(f64, f64)], q: Quantity, largest: bool) -> Option<Extremum> {
    if largest {
        maximum(s, tol(q))
    } else {
        minimum(s, tol(q))
    }
}

fn word(largest: bool) -> &'static str {
    if largest { "largest" } else { "smallest" }
}

/// "q is largest (or smallest) `paper`": the centre of the tied values within [lo, hi].
pub(super) fn located(
    curve: &CurveData,
    q: Quantity,
    largest: bool,
    (lo, hi): (f64, f64),
    paper: &str,
) -> Check {
    let w = word(largest);
    shape(
        curve,
        q,
        |q| {
            format!(
                "{} {w} {paper} (centre of the tied values within {lo}…{hi})",
                q.label()
            )
        },
        |q, s| {
            let e = extreme(&s, q, largest)?;
            Some((
                (lo..=hi).contains(&e.centre()),
                format!("{w} {}", e.describe()),
            ))
        },
    )
}

/// "q is largest `paper`", the centre of the tied values within `band`.
pub(super) fn largest_in(curve: &CurveData, q: Quantity, band: (f64, f64), paper: &str) -> Check {
    located(curve, q, true, band, paper)
}

/// "q grows along the curve" (or, `reverse`, as the parameter falls).
pub(super) fn growing(curve: &CurveData, q: Quantity, reverse: bool, words: &str) -> Check {
    shape(
        curve,
        q,
        |q| format!("{} {words}", q.label()),
        |q, mut s| {
            if reverse {
                s.reverse();
            }
            grows(&s, tol(q))
        },
    )
}

/// Burgers–Rott (index 1) at least as large as the others, within tolerance.
pub(super) fn model_largest(curve: &CurveData, q: Quantity, suffix: &str) -> Check {
    shape(
        curve,
        q,
        |q| format!("Burgers–Rott gives the largest {}{suffix}", q.label()),
        |q, s| {
            let br = at(&s, 1.0)?;
            let others = s
                .iter()
                .filter(|(x, _)| *x != 1.0)
                .map(|&(_, v)| v)
                .reduce(f64::max)?;
            let values: Vec<String> = s
                .iter()
                .map(|&(x, v)| format!("{} {v:.3}", MODEL_NAMES[x as usize]))
                .collect();
            let tied = (br - others).abs() <= tol(q);
            Some((
                br >= others - tol(q),
                format!("{}{}", values.join(", "), if tied { " (tied)" } else { "" }),
            ))
        },
    )
}

/// The maximum falls off toward both ends of the curve.
pub(super) fn interior_peak(curve: &CurveData, q: Quantity, why: &str) -> Check {
    shape(
        curve,
        q,
        |q| format!("{} falls off on both sides of its peak ({why})", q.label()),
        |q, s| {
            let e = maximum(&s, tol(q))?;
            let (first, last) = (s.first()?, s.last()?);
            Some((
                first.1 < e.value - tol(q) && last.1 < e.value - tol(q),
                format!(
                    "{:.3} at {}, peak {}, {:.3} at {}",
                    first.1,
                    first.0,
                    e.describe(),
                    last.1,
                    last.0
                ),
            ))
        },
    )
}

/// "q about constant": (max − min)/mean at most [`CONSTANT_SPREAD`].
pub(super) fn about_constant(curve: &CurveData, q: Quantity) -> Check {
    shape(
        curve,
        q,
        |q| {
            format!(
                "{} about constant ((max − min)/mean ≤ {CONSTANT_SPREAD})",
                q.label()
            )
        },
        |_, s| {
            let spread = relative_spread(&s)?;
            let (lo, hi) = (minimum(&s, 0.0)?, maximum(&s, 0.0)?);
            Some((
                spread <= CONSTANT_SPREAD,
                format!(
                    "from {} to {}, spread {spread:.3}",
                    lo.describe(),
                    hi.describe()
                ),
            ))
        },
    )
}

/// The extreme is at the curve's end `x` (within tolerance).
pub(super) fn at_end(curve: &CurveData, q: Quantity, largest: bool, x: f64) -> Check {
    let w = word(largest);
    shape(
        curve,
        q,
        |q| format!("{} {w} at {x}", q.label()),
        |q, s| {
            let e = extreme(&s, q, largest)?;
            let there = at(&s, x)?;
            Some((
                (e.x_lo..=e.x_hi).contains(&x),
                format!("{w} {}; {there:.3} at {x}", e.describe()),
            ))
        },
    )
}

/// The largest value over x < 0 is "small": its excess over the baseline
/// (0 for D, 1 for DAF: no amplification) at most SMALL_FRACTION of the
/// curve's largest excess.
pub(super) fn small_for_negative(curve: &CurveData, q: Quantity) -> Check {
    let base = |q: Quantity| if q.is_ratio() { 1.0 } else { 0.0 };
    shape(
        curve,
        q,
        |q| {
            format!(
                "{} small for negative ψ (excess over {} at most {SMALL_FRACTION} × the curve's largest)",
                q.label(),
                base(q)
            )
        },
        |q, s| {
            let all = maximum(&s, 0.0)?;
            let negative: Vec<(f64, f64)> = s.iter().copied().filter(|(x, _)| *x < 0.0).collect();
            let neg = maximum(&negative, 0.0)?;
            let limit = base(q) + SMALL_FRACTION * (all.value - base(q));
            Some((
                neg.value <= limit,
                format!(
                    "largest for ψ < 0 {} (limit {limit:.3}); maximum {}",
                    neg.describe(),
                    all.describe()
                ),
            ))
        },
    )
}

/// "q differs between +x and −x": the largest |f(x) − f(−x)| above [`DIFFER`].
pub(super) fn differs(curve: &CurveData, q: Quantity, what: &str) -> Check {
    shape(
        curve,
        q,
        |q| {
            format!(
                "{} differs between +{what} and −{what} (largest |difference| > {DIFFER})",
                q.label()
            )
        },
        |_, s| {
            let (x, diff) = asymmetry(&s)?;
            Some((
                diff > DIFFER,
                format!("largest |f(x) − f(−x)| = {diff:.3} at x = ±{x}"),
            ))
        },
    )
}

/// D_max where DAF peaks is "small" (≤ SMALL_FRACTION of the largest D_max).
pub(super) fn d_max_small_at_daf_peak(curve: &CurveData) -> Check {
    check(
        format!(
            "{}: D_max small where DAF peaks (≤ {SMALL_FRACTION} × the largest D_max)",
            curve.label
        ),
        || {
            let daf = maximum(&curve.series(Quantity::Daf), TOL_DAF)?;
            let d = curve.series(Quantity::DMax);
            let peak = maximum(&d, 0.0)?;
            let x = daf.x_lo;
            let there = at(&d, x)?;
            Some((
                there <= SMALL_FRACTION * peak.value,
                with_missing(
                    curve,
                    Quantity::DMax,
                    format!(
                        "D_max {there:.3} at ψ = {x}; largest D_max {}",
                        peak.describe()
                    ),
                ),
            ))
        },
    )
}
