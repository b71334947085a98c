//! The verdict on each of the paper's nine findings (`validation.md` §5),
//! computed from the study's rows: every finding is a list of [`Check`]s —
//! a claim of the paper made measurable, whether it holds, and the numbers —
//! and the verdict follows from them alone: all hold → agrees, none →
//! disagrees, else partly.
//!
//! Measurable forms of the paper's words (stated in each check's claim):
//! "largest"/"smallest" within [`TOL_D`] (D) or [`TOL_DAF`] (DAF) of the
//! extreme, the location of a plateau of tied values being its centre;
//! "grows" means the last value exceeds the first by more than the
//! tolerance and no step falls by more than it; "about constant" a spread
//! (max − min)/mean ≤ [`CONSTANT_SPREAD`]; "small" an excess over the baseline (0 for D,
//! 1 for DAF) at most [`SMALL_FRACTION`] of the curve's largest excess; "differ" a largest
//! |f(x) − f(−x)| above [`DIFFER`]; "about the same" |DAF − 1| ≤ [`SAME`].

use crate::physics::simulation::{SETTLE_HOLD_S, SETTLE_RAMP_S};
use crate::study::grid::{Parameter, TABLE2};
use crate::study::row::{Quantity, Row};

/// Tolerance on D: ten times the step error of the study's 2 ms cap
/// (|ΔD_max| ≤ 4.3e-4 against h/4, `BENCHMARKS.md`), rounded up.
pub const TOL_D: f64 = 0.005;
/// Tolerance on DAF.
pub const TOL_DAF: f64 = 0.01;
/// "About constant": (max − min)/mean at most this.
pub const CONSTANT_SPREAD: f64 = 0.10;
/// "Small": at most this fraction of the curve's maximum.
pub const SMALL_FRACTION: f64 = 0.5;
/// "Differ between +x and −x": largest |f(x) − f(−x)| above this.
pub const DIFFER: f64 = 0.05;
/// "About the same" (D_max and D_S): |DAF − 1| at most this.
pub const SAME: f64 = 0.10;

/// One curve's rows with the varied parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveData {
    pub label: String,
    pub varied: Parameter,
    pub rows: Vec<Row>,
}

impl CurveData {
    /// (x, value) of the rows that have the quantity, in row order.
    pub fn series(&self, q: Quantity) -> Vec<(f64, f64)> {
        self.rows
            .iter()
            .filter_map(|r| r.get(q).map(|v| (r.point().get(self.varied), v)))
            .collect()
    }
}

/// A figure's curves.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureData {
    pub id: String,
    pub curves: Vec<CurveData>,
}

impl FigureData {
    fn rows(&self) -> impl Iterator<Item = &Row> {
        self.curves.iter().flat_map(|c| c.rows.iter())
    }
}

/// A claim made measurable, whether it holds (`None`: the data do not
/// allow the check, e.g. the simulations there gave no D), and the numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub claim: String,
    pub holds: Option<bool>,
    pub evidence: String,
    /// A check that fails, made again on the parts of its quantity
    /// ([`Quantity::parts`]: D_max = D_qs × dynamic factor, DAF = load
    /// factor × dynamic factor), the quasi-static part first. Which part
    /// fails tells where this product differs ([`Locus`]).
    pub parts: Vec<Check>,
    /// For a part: how much it varies along the curve, max / min.
    pub spread: Option<f64>,
}

/// Where a failed check's difference from the paper lies, from its parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Locus {
    /// Only the quasi-static part (D_qs, or the load factor) fails the
    /// claim: the loads the encounter puts on the car and its static response.
    QuasiStatic,
    /// Only the dynamic factor fails the claim (or, for D_HBN > D_max, the
    /// RTRI equation covers D_qs and not D_max): the car's dynamics.
    Dynamic,
    /// Both parts fail, or both hold and only their product fails: the part
    /// that varies more along the curve shapes it.
    MostlyQuasiStatic,
    MostlyDynamic,
    /// A part could not be checked (no D_qs).
    Unknown,
}

impl Locus {
    pub const ALL: [Locus; 5] = [
        Locus::QuasiStatic,
        Locus::MostlyQuasiStatic,
        Locus::Dynamic,
        Locus::MostlyDynamic,
        Locus::Unknown,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Locus::QuasiStatic => "quasi-static",
            Locus::Dynamic => "dynamic",
            Locus::MostlyQuasiStatic => "mostly quasi-static",
            Locus::MostlyDynamic => "mostly dynamic",
            Locus::Unknown => "not located",
        }
    }

    /// What the locus points at.
    pub fn meaning(self) -> &'static str {
        match self {
            Locus::QuasiStatic => {
                "only the quasi-static part fails the claim: the car's static response to the \
                 encounter's loads already differs from the paper's — the loads of the wind \
                 field on the shipped coefficients, or the car's static suspension, both \
                 representative"
            }
            Locus::MostlyQuasiStatic => {
                "both parts fail the claim, or both hold and only their product fails; the \
                 quasi-static part varies more along the curve"
            }
            Locus::Dynamic => {
                "only the dynamic factor fails the claim: the car's static response follows the \
                 paper, and the dynamics of the representative car — inertia, damping, modes \
                 against the timing of the loads — change the result"
            }
            Locus::MostlyDynamic => {
                "both parts fail the claim, or both hold and only their product fails; the \
                 dynamic factor varies more along the curve"
            }
            Locus::Unknown => "a part could not be checked: no D_qs",
        }
    }
}

impl Check {
    /// Where the difference of a failed check lies (`None` unless it failed
    /// and has parts). Parts: the quasi-static one, then the dynamic factor.
    pub fn locus(&self) -> Option<Locus> {
        if self.holds != Some(false) || self.parts.is_empty() {
            return None;
        }
        let holds: Vec<Option<bool>> = self.parts.iter().map(|p| p.holds).collect();
        Some(match holds.as_slice() {
            [Some(false)] => Locus::QuasiStatic,
            [Some(true)] => Locus::Dynamic,
            [Some(false), Some(true)] => Locus::QuasiStatic,
            [Some(true), Some(false)] => Locus::Dynamic,
            [Some(a), Some(b)] if a == b => match (self.parts[0].spread, self.parts[1].spread) {
                (Some(qs), Some(dy)) if dy > qs => Locus::MostlyDynamic,
                (Some(_), Some(_)) => Locus::MostlyQuasiStatic,
                _ => Locus::Unknown,
            },
            _ => Locus::Unknown,
        })
    }
}

/// Agreement of this product with one finding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Agrees,
    Partly,
    Disagrees,
    /// No check could be evaluated (every simulation failed).
    NotEvaluated,
}

impl Verdict {
    /// All checks hold → agrees; none holds → disagrees; else partly (a
    /// check the data do not allow is not a check that holds); no check
    /// evaluable → not evaluated.
    pub fn of(checks: &[Check]) -> Verdict {
        let held = checks.iter().filter(|c| c.holds == Some(true)).count();
        let evaluable = checks.iter().filter(|c| c.holds.is_some()).count();
        match (held, evaluable, checks.len()) {
            (_, 0, _) => Verdict::NotEvaluated,
            (h, _, n) if h == n => Verdict::Agrees,
            (0, _, _) => Verdict::Disagrees,
            _ => Verdict::Partly,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Partly => "partly",
            Verdict::Disagrees => "disagrees",
            Verdict::NotEvaluated => "not evaluated",
        }
    }
}

/// One finding of the paper with this product's verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub number: u8,
    /// The figure (file stem) that shows it.
    pub figure: &'static str,
    /// The paper's statement (`validation.md` §5).
    pub statement: &'static str,
    pub checks: Vec<Check>,
    /// Facts of the data that bear on the verdict (saturation, failures).
    pub notes: Vec<String>,
    pub verdict: Verdict,
}

impl Finding {
    fn new(
        number: u8,
        figure: &'static str,
        statement: &'static str,
        checks: Vec<Check>,
        notes: Vec<String>,
    ) -> Finding {
        let verdict = Verdict::of(&checks);
        Finding {
            number,
            figure,
            statement,
            checks,
            notes,
            verdict,
        }
    }

    /// The reason of the verdict: how many checks hold, which do not and
    /// which the data do not allow.
    pub fn reason(&self) -> String {
        let n = self.checks.len();
        let claims = |state: Option<bool>| -> Vec<&str> {
            self.checks
                .iter()
                .filter(|c| c.holds == state)
                .map(|c| c.claim.as_str())
                .collect()
        };
        let (failed, open) = (claims(Some(false)), claims(None));
        let held = n - failed.len() - open.len();
        let mut s = match self.verdict {
            Verdict::Agrees => return format!("all {n} checks hold"),
            Verdict::NotEvaluated => return "no check is evaluable: no simulation gave a D".into(),
            Verdict::Disagrees => format!("none of the {n} checks holds"),
            Verdict::Partly => format!("{held} of {n} checks hold"),
        };
        if !failed.is_empty() {
            s.push_str(&format!("; not: {}", failed.join("; ")));
        }
        if !open.is_empty() {
            s.push_str(&format!("; not evaluable (no D): {}", open.join("; ")));
        }
        s
    }
}

impl Finding {
    /// The failed checks per locus, in [`Locus::ALL`] order, loci without
    /// one left out; and how many failed checks there are in all.
    fn loci(&self) -> (Vec<(Locus, usize)>, usize) {
        let failed = self
            .checks
            .iter()
            .filter(|c| c.holds == Some(false))
            .count();
        let loci: Vec<Locus> = self.checks.iter().filter_map(Check::locus).collect();
        let counts = Locus::ALL
            .iter()
            .map(|&l| (l, loci.iter().filter(|&&x| x == l).count()))
            .filter(|&(_, k)| k > 0)
            .collect();
        (counts, failed)
    }

    /// Where this product differs from the finding, from the failed checks'
    /// parts ([`Check::locus`]): how many failed checks differ in the
    /// quasi-static response, in the dynamics, or mostly in one of them,
    /// each with what that points at; and how many are not split. Empty
    /// when every check holds.
    pub fn likely_reason(&self) -> String {
        let (counts, failed) = self.loci();
        let mut parts: Vec<String> = counts
            .iter()
            .map(|&(l, k)| {
                format!(
                    "{} in {k} of {failed} failed checks ({})",
                    l.as_str(),
                    l.meaning()
                )
            })
            .collect();
        let unsplit = failed - counts.iter().map(|&(_, k)| k).sum::<usize>();
        if unsplit > 0 {
            parts.push(format!(
                "{unsplit} of {failed} failed checks not split into parts (they check D_max and \
                 DAF together, or the whole study)"
            ));
        }
        parts.join("; ")
    }

    /// [`Finding::likely_reason`] in short: failed checks per locus.
    pub fn loci_summary(&self) -> String {
        self.loci()
            .0
            .iter()
            .map(|&(l, k)| format!("{} {k}", l.as_str()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The x range where a series is within `tol` of its extreme, and the extreme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    pub x_lo: f64,
    pub x_hi: f64,
    pub value: f64,
}

impl Extremum {
    /// Centre of the plateau of tied values.
    pub fn centre(&self) -> f64 {
        0.5 * (self.x_lo + self.x_hi)
    }

    fn describe(&self) -> String {
        if self.x_lo == self.x_hi {
            format!("{:.3} at {}", self.value, self.x_lo)
        } else {
            format!("{:.3} from {} to {}", self.value, self.x_lo, self.x_hi)
        }
    }
}

fn extremum(s: &[(f64, f64)], tol: f64, sign: f64) -> Option<Extremum> {
    let best = s
        .iter()
        .map(|&(_, v)| sign * v)
        .fold(f64::NEG_INFINITY, f64::max);
    let tied: Vec<f64> = s
        .iter()
        .filter(|&&(_, v)| sign * v >= best - tol)
        .map(|&(x, _)| x)
        .collect();
    Some(Extremum {
        x_lo: tied.iter().copied().reduce(f64::min)?,
        x_hi: tied.iter().copied().reduce(f64::max)?,
        value: sign * best,
    })
}

/// The maximum and where (within `tol`).
pub fn maximum(s: &[(f64, f64)], tol: f64) -> Option<Extremum> {
    extremum(s, tol, 1.0)
}

/// The minimum and where (within `tol`).
pub fn minimum(s: &[(f64, f64)], tol: f64) -> Option<Extremum> {
    extremum(s, tol, -1.0)
}

/// Whether a series grows along its order: last − first > tol and no step
/// falls by more than tol; with the numbers.
pub fn grows(s: &[(f64, f64)], tol: f64) -> Option<(bool, String)> {
    let (first, last) = (s.first()?, s.last()?);
    let fall = s
        .windows(2)
        .map(|w| w[0].1 - w[1].1)
        .fold(0.0_f64, f64::max);
    let holds = last.1 - first.1 > tol && fall <= tol;
    Some((
        holds,
        format!(
            "{:.3} at {} to {:.3} at {}, largest fall between neighbours {:.3}",
            first.1, first.0, last.1, last.0, fall
        ),
    ))
}

/// (max − min)/mean of the values.
pub fn relative_spread(s: &[(f64, f64)]) -> Option<f64> {
    if s.is_empty() {
        return None;
    }
    let (lo, hi, sum) = s.iter().fold(
        (f64::INFINITY, f64::NEG_INFINITY, 0.0),
        |(lo, hi, sum), &(_, v)| (lo.min(v), hi.max(v), sum + v),
    );
    Some((hi - lo) / (sum / s.len() as f64))
}

/// The largest |f(x) − f(−x)| over the x > 0 whose mirror is in the series,
/// and that x.
pub fn asymmetry(s: &[(f64, f64)]) -> Option<(f64, f64)> {
    s.iter()
        .filter(|(x, _)| *x > 0.0)
        .filter_map(|&(x, v)| {
            s.iter()
                .find(|(m, _)| (m + x).abs() < 1e-9 * x.max(1.0))
                .map(|&(_, w)| (x, (v - w).abs()))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// The value at x (exactly on the grid).
fn at(s: &[(f64, f64)], x: f64) -> Option<f64> {
    s.iter().find(|(u, _)| *u == x).map(|&(_, v)| v)
}

/// A check of `claim`: `test` gives whether it holds and the numbers, or
/// `None` when the data do not allow it (too few points with a value).
fn check(claim: String, test: impl FnOnce() -> Option<(bool, String)>) -> Check {
    match test() {
        Some((holds, evidence)) => Check {
            claim,
            holds: Some(holds),
            evidence,
            parts: Vec::new(),
            spread: None,
        },
        None => Check {
            claim,
            holds: None,
            evidence: "not evaluable: too few points with a value".into(),
            parts: Vec::new(),
            spread: None,
        },
    }
}

/// The check `build(q)`; when it fails, also made on each of `parts`,
/// each with its spread along the curve.
fn split(
    curve: &CurveData,
    q: Quantity,
    parts: &[Quantity],
    build: impl Fn(Quantity) -> Check,
) -> Check {
    let mut c = build(q);
    if c.holds == Some(false) {
        c.parts = parts
            .iter()
            .map(|&p| Check {
                spread: spread(&curve.series(p)),
                ..build(p)
            })
            .collect();
    }
    c
}

/// max / min of a positive series.
fn spread(s: &[(f64, f64)]) -> Option<f64> {
    let lo = s.iter().map(|p| p.1).reduce(f64::min)?;
    let hi = s.iter().map(|p| p.1).reduce(f64::max)?;
    (lo > 0.0).then(|| hi / lo)
}

fn tol(q: Quantity) -> f64 {
    if q.is_ratio() { TOL_DAF } else { TOL_D }
}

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
fn located(
    curve: &CurveData,
    q: Quantity,
    largest: bool,
    (lo, hi): (f64, f64),
    paper: &str,
) -> Check {
    split(curve, q, q.parts(), |q| {
        let w = word(largest);
        check(
            format!(
                "{}: {} {w} {paper} (centre of the tied values within {lo}…{hi})",
                curve.label,
                q.label()
            ),
            || {
                let e = extreme(&curve.series(q), q, largest)?;
                Some((
                    (lo..=hi).contains(&e.centre()),
                    with_missing(curve, q, format!("{w} {}", e.describe())),
                ))
            },
        )
    })
}

/// "q grows along the curve" (or, `reverse`, as the parameter falls).
fn growing(curve: &CurveData, q: Quantity, reverse: bool, words: &str) -> Check {
    split(curve, q, q.parts(), |q| {
        check(format!("{}: {} {words}", curve.label, q.label()), || {
            let mut s = curve.series(q);
            if reverse {
                s.reverse();
            }
            let (holds, evidence) = grows(&s, tol(q))?;
            Some((holds, with_missing(curve, q, evidence)))
        })
    })
}

const MODEL_NAMES: [&str; 3] = ["Rankine", "Burgers–Rott", "Sullivan"];

/// Burgers–Rott (index 1) at least as large as the others, within tolerance.
fn model_largest(curve: &CurveData, q: Quantity, suffix: &str) -> Check {
    split(curve, q, q.parts(), |q| {
        check(
            format!(
                "{}: Burgers–Rott gives the largest {}{suffix}",
                curve.label,
                q.label()
            ),
            || {
                let s = curve.series(q);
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
                    with_missing(
                        curve,
                        q,
                        format!("{}{}", values.join(", "), if tied { " (tied)" } else { "" }),
                    ),
                ))
            },
        )
    })
}

/// The maximum falls off toward both ends of the curve.
fn interior_peak(curve: &CurveData, q: Quantity, why: &str) -> Check {
    split(curve, q, q.parts(), |q| {
        check(
            format!(
                "{}: {} falls off on both sides of its peak ({why})",
                curve.label,
                q.label()
            ),
            || {
                let s = curve.series(q);
                let e = maximum(&s, tol(q))?;
                let (first, last) = (s.first()?, s.last()?);
                Some((
                    first.1 < e.value - tol(q) && last.1 < e.value - tol(q),
                    with_missing(
                        curve,
                        q,
                        format!(
                            "{:.3} at {}, peak {}, {:.3} at {}",
                            first.1,
                            first.0,
                            e.describe(),
                            last.1,
                            last.0
                        ),
                    ),
                ))
            },
        )
    })
}

fn about_constant(curve: &CurveData, q: Quantity) -> Check {
    split(curve, q, q.parts(), |q| {
        check(
            format!(
                "{}: {} about constant ((max − min)/mean ≤ {CONSTANT_SPREAD})",
                curve.label,
                q.label()
            ),
            || {
                let s = curve.series(q);
                let spread = relative_spread(&s)?;
                let (lo, hi) = (minimum(&s, 0.0)?, maximum(&s, 0.0)?);
                Some((
                    spread <= CONSTANT_SPREAD,
                    with_missing(
                        curve,
                        q,
                        format!(
                            "from {} to {}, spread {spread:.3}",
                            lo.describe(),
                            hi.describe()
                        ),
                    ),
                ))
            },
        )
    })
}

/// The extreme is at the curve's end `x` (within tolerance).
fn at_end(curve: &CurveData, q: Quantity, largest: bool, x: f64) -> Check {
    split(curve, q, q.parts(), |q| {
        let w = word(largest);
        check(format!("{}: {} {w} at {x}", curve.label, q.label()), || {
            let s = curve.series(q);
            let e = extreme(&s, q, largest)?;
            let there = at(&s, x)?;
            Some((
                (e.x_lo..=e.x_hi).contains(&x),
                with_missing(curve, q, format!("{w} {}; {there:.3} at {x}", e.describe())),
            ))
        })
    })
}

/// The largest value over x < 0 is "small": its excess over the baseline
/// (0 for D, 1 for DAF: no amplification) at most SMALL_FRACTION of the
/// curve's largest excess.
fn small_for_negative(curve: &CurveData, q: Quantity) -> Check {
    split(curve, q, q.parts(), |q| {
        let base = if q.is_ratio() { 1.0 } else { 0.0 };
        check(
            format!(
                "{}: {} small for negative ψ (excess over {base} at most {SMALL_FRACTION} × the curve's largest)",
                curve.label,
                q.label()
            ),
            || {
                let s = curve.series(q);
                let all = maximum(&s, 0.0)?;
                let negative: Vec<(f64, f64)> =
                    s.iter().copied().filter(|(x, _)| *x < 0.0).collect();
                let neg = maximum(&negative, 0.0)?;
                let limit = base + SMALL_FRACTION * (all.value - base);
                Some((
                    neg.value <= limit,
                    with_missing(
                        curve,
                        q,
                        format!(
                            "largest for ψ < 0 {} (limit {limit:.3}); maximum {}",
                            neg.describe(),
                            all.describe()
                        ),
                    ),
                ))
            },
        )
    })
}

fn differs(curve: &CurveData, q: Quantity, what: &str) -> Check {
    split(curve, q, q.parts(), |q| {
        check(
            format!(
                "{}: {} differs between +{what} and −{what} (largest |difference| > {DIFFER})",
                curve.label,
                q.label()
            ),
            || {
                let (x, diff) = asymmetry(&curve.series(q))?;
                Some((
                    diff > DIFFER,
                    with_missing(
                        curve,
                        q,
                        format!("largest |f(x) − f(−x)| = {diff:.3} at x = ±{x}"),
                    ),
                ))
            },
        )
    })
}

/// D_max where DAF peaks is "small" (≤ SMALL_FRACTION of the largest D_max).
fn d_max_small_at_daf_peak(curve: &CurveData) -> Check {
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

/// Notes on the data of a figure: lift-off (D_max saturated at 1) and
/// failed simulations, grouped by reason.
pub fn data_notes(rows: &[&Row]) -> Vec<String> {
    let mut notes = Vec::new();
    let lifted = rows.iter().filter(|r| r.lifted()).count();
    if lifted > 0 {
        notes.push(format!(
            "{lifted} of {} simulations lifted a wheel: D_max = 1 there (saturated), so D_max \
             cannot rise further and DAF = 1/D_S understates the amplification",
            rows.len()
        ));
    }
    let mut failures: Vec<(String, usize)> = Vec::new();
    for r in rows.iter().filter(|r| !r.is_ok()) {
        let kind = failure_kind(&r.status);
        match failures.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => failures.push((kind, 1)),
        }
    }
    for (kind, n) in failures {
        notes.push(format!(
            "{n} of {} simulations gave no D: {kind}",
            rows.len()
        ));
    }
    notes.extend(runaway_timing(rows));
    notes
}

/// When the run-aways happen in their runs: the simulated time from the
/// start of the run, τ = settle + t + X₀/V_r (t from the pass's closest
/// approach; the pass starts at −X₀/V_r). A narrow range of τ over
/// encounters whose closest approach falls at different τ points at the
/// vehicle model diverging by itself, not at the vortex.
fn runaway_timing(rows: &[&Row]) -> Option<String> {
    let settle = SETTLE_RAMP_S + SETTLE_HOLD_S;
    let taus: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.status.contains("runaway"))
        .filter_map(|r| {
            let t: f64 = r
                .status
                .split("runaway at t = ")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()?;
            let start = r.window_x0_m? / r.relative_speed_ms?;
            Some((settle + start + t, settle + start))
        })
        .collect();
    let lo = taus.iter().map(|t| t.0).reduce(f64::min)?;
    let hi = taus.iter().map(|t| t.0).reduce(f64::max)?;
    let (a_lo, a_hi) = taus
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), t| {
            (l.min(t.1), h.max(t.1))
        });
    Some(format!(
        "the {} run-aways happen {lo:.1}–{hi:.1} s of simulated time after the start of their \
         runs (settle included), while their closest approaches fall {a_lo:.1}–{a_hi:.1} s after it",
        taus.len()
    ))
}

/// A failure message without its numbers (time, value), for grouping.
fn failure_kind(status: &str) -> String {
    if status.contains("runaway") {
        "the 42-DOF model ran away: a body rotation exceeded the model's range of 0.6 rad \
         (the car overturned or the integration diverged; the simulation gives no D for it)"
            .into()
    } else if status.contains("at most") {
        "the run exceeds the simulation's limit on simulated time or steps (long windows \
         of a slow encounter)"
            .into()
    } else {
        status.to_string()
    }
}

/// The notes of a figure: [`data_notes`], then per curve where it has no D.
fn figure_notes(f: &FigureData) -> Vec<String> {
    let mut notes = data_notes(&f.rows().collect::<Vec<_>>());
    for c in &f.curves {
        let missing: Vec<String> = c
            .rows
            .iter()
            .filter(|r| r.d_max.is_none())
            .map(|r| {
                if c.varied == Parameter::Model {
                    MODEL_NAMES[crate::study::grid::model_index(r.model)].to_string()
                } else {
                    format!("{}", r.point().get(c.varied))
                }
            })
            .collect();
        if !missing.is_empty() {
            notes.push(format!(
                "{}: no D at {} = {} (checks of this curve use the other {} points)",
                c.label,
                c.varied.label(),
                missing.join(", "),
                c.rows.len() - missing.len()
            ));
        }
    }
    notes
}

/// The study's data by figure id; a missing figure gives no checks.
pub struct StudyData<'a> {
    pub figures: &'a [FigureData],
}

impl StudyData<'_> {
    fn figure(&self, id: &str) -> Option<&FigureData> {
        self.figures.iter().find(|f| f.id == id)
    }

    fn curves(&self, id: &str) -> &[CurveData] {
        self.figure(id).map_or(&[], |f| f.curves.as_slice())
    }

    fn notes(&self, id: &str) -> Vec<String> {
        self.figure(id).map(figure_notes).unwrap_or_default()
    }
}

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

fn finding1(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig05") {
        checks.push(model_largest(c, Quantity::DMax, ""));
        checks.push(model_largest(c, Quantity::Daf, ""));
    }
    Finding::new(1, "fig05", STATEMENTS[0], checks, d.notes("fig05"))
}

fn finding2(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig06") {
        let band = (15.0, 35.0);
        checks.push(located(
            c,
            Quantity::DMax,
            true,
            band,
            "for R_c about 20–30 m",
        ));
        checks.push(located(
            c,
            Quantity::Daf,
            true,
            band,
            "for R_c about 20–30 m",
        ));
        checks.push(interior_peak(
            c,
            Quantity::DMax,
            "smaller vortices too brief, larger too slow",
        ));
    }
    Finding::new(2, "fig06", STATEMENTS[1], checks, d.notes("fig06"))
}

fn finding3(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig07") {
        checks.push(growing(c, Quantity::DMax, false, "grows with V_max"));
        checks.push(about_constant(c, Quantity::Daf));
    }
    Finding::new(3, "fig07", STATEMENTS[2], checks, d.notes("fig07"))
}

fn finding4(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig08") {
        checks.push(located(
            c,
            Quantity::DMax,
            false,
            (0.45, 0.75),
            "near c_t ≈ 0.6",
        ));
        checks.push(at_end(c, Quantity::DMax, true, 0.0));
        checks.push(at_end(c, Quantity::Daf, false, 1.0));
        checks.push(growing(c, Quantity::Daf, true, "grows as c_t falls"));
    }
    Finding::new(4, "fig08", STATEMENTS[3], checks, d.notes("fig08"))
}

fn finding5(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig09") {
        checks.push(growing(c, Quantity::DMax, false, "grows with V_v"));
        checks.push(growing(c, Quantity::Daf, false, "grows with V_v"));
    }
    Finding::new(5, "fig09", STATEMENTS[4], checks, d.notes("fig09"))
}

fn finding6(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig10") {
        checks.push(located(
            c,
            Quantity::DMax,
            true,
            (45.0, 75.0),
            "near ψ ≈ +60°",
        ));
        checks.push(located(
            c,
            Quantity::Daf,
            true,
            (-15.0, 15.0),
            "near ψ ≈ 0°",
        ));
        checks.push(d_max_small_at_daf_peak(c));
        checks.push(small_for_negative(c, Quantity::DMax));
        checks.push(small_for_negative(c, Quantity::Daf));
        checks.push(differs(c, Quantity::DMax, "ψ"));
    }
    Finding::new(6, "fig10", STATEMENTS[5], checks, d.notes("fig10"))
}

fn finding7(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig11") {
        checks.push(located(
            c,
            Quantity::DMax,
            true,
            (0.4, 0.8),
            "near y ≈ +0.6 R_c",
        ));
        checks.push(differs(c, Quantity::DMax, "y"));
    }
    Finding::new(7, "fig11", STATEMENTS[6], checks, d.notes("fig11"))
}

/// Table 2 against the study's own optima and its largest D_max.
fn finding8(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    for c in d.curves("fig05") {
        checks.push(model_largest(c, Quantity::DMax, " (Table 2: Burgers–Rott)"));
    }
    for c in d.curves("fig06") {
        checks.push(located(
            c,
            Quantity::DMax,
            true,
            (20.0, 40.0),
            "near Table 2's R_c = 30 m",
        ));
    }
    for c in d.curves("fig07") {
        checks.push(at_end(c, Quantity::DMax, true, TABLE2.v_max_ms));
    }
    for c in d.curves("fig09") {
        checks.push(at_end(c, Quantity::DMax, true, TABLE2.train_speed_kmh));
    }
    for c in d.curves("fig10") {
        checks.push(located(
            c,
            Quantity::DMax,
            true,
            (55.0, 85.0),
            "near Table 2's ψ = 70°",
        ));
    }
    for c in d.curves("fig11") {
        checks.push(located(
            c,
            Quantity::DMax,
            true,
            (0.3, 0.7),
            "near Table 2's y = 0.5 R_c",
        ));
    }
    checks.push(table2_most_severe(d));
    let mut notes = d.notes("table2");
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
    Finding::new(8, "table2", STATEMENTS[7], checks, notes)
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
            let p = at.point();
            Some((
                t >= worst - TOL_D,
                format!(
                    "Table 2 D_max {t:.3}{}; largest {worst:.3} ({:?}, R_c {} m, V_max {} m/s, \
                     c_t {}, V_v {} km/h, ψ {}°, y {} R_c)",
                    if table2.lifted() { " (wheel lift)" } else { "" },
                    p.model,
                    p.core_radius_m,
                    p.v_max_ms,
                    p.c_t,
                    p.train_speed_kmh,
                    p.psi_deg,
                    p.y_over_rc
                ),
            ))
        },
    )
}

fn finding9(d: &StudyData) -> Finding {
    let mut checks = Vec::new();
    let mut notes = d.notes("fig12");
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
    Finding::new(9, "fig12", STATEMENTS[8], checks, notes)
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

/// Why D_HBN does or does not cover D_max: the RTRI equation's margin over
/// the steady dynamic response, D_HBN/D_S, against the amplification DAF.
fn margin_notes(c: &CurveData) -> Vec<String> {
    c.rows
        .iter()
        .filter_map(|r| {
            let (m, s, h, daf) = (r.d_max?, r.d_s?, r.d_hbn?, r.daf?);
            (h <= m).then(|| {
                format!(
                    "at {} km/h the RTRI equation's margin over the steady dynamic response, \
                     D_HBN/D_S = {h:.3}/{s:.3} = {:.3}, is smaller than the vortex's \
                     amplification DAF = {daf:.3}{}",
                    r.train_speed_kmh,
                    h / s,
                    if r.lifted() {
                        " (D_max = 1: a wheel lifts, so the true amplification is larger still)"
                    } else {
                        ""
                    }
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::coefficients::Structure;
    use crate::study::grid::{BASIC, Point, Value};
    use crate::study::row::RunInputs;

    fn row(p: Point, d_max: f64, daf: f64) -> Row {
        let mut r = Row::inputs(
            &p,
            &RunInputs {
                vehicle: "v".into(),
                coefficients: "c".into(),
                structure: Structure::Flat,
                step_s: 1e-3,
            },
        );
        r.status = crate::study::row::OK.into();
        r.d_max = Some(d_max);
        r.daf = Some(daf);
        r.d_s = Some(d_max / daf);
        r.lift_off = Some(d_max >= 1.0);
        r
    }

    /// A curve of `parameter` through `xs` with D_max = f(x), DAF = g(x).
    fn curve(
        parameter: Parameter,
        xs: &[f64],
        f: impl Fn(f64) -> f64,
        g: impl Fn(f64) -> f64,
    ) -> CurveData {
        CurveData {
            label: "c".into(),
            varied: parameter,
            rows: xs
                .iter()
                .map(|&x| row(BASIC.with(parameter, Value::Number(x)).unwrap(), f(x), g(x)))
                .collect(),
        }
    }

    fn one(id: &str, c: CurveData) -> Vec<FigureData> {
        vec![FigureData {
            id: id.into(),
            curves: vec![c],
        }]
    }

    /// Verdict from the checks alone.
    #[test]
    fn verdict_follows_the_checks() {
        let c = |holds: Option<bool>| check(String::new(), || holds.map(|h| (h, String::new())));
        let (yes, no, open) = (c(Some(true)), c(Some(false)), c(None));
        assert_eq!(Verdict::of(&[yes.clone(), yes.clone()]), Verdict::Agrees);
        assert_eq!(Verdict::of(&[yes.clone(), no.clone()]), Verdict::Partly);
        // a check the data do not allow keeps "agrees" out of reach
        assert_eq!(Verdict::of(&[yes.clone(), open.clone()]), Verdict::Partly);
        assert_eq!(Verdict::of(&[no, open.clone()]), Verdict::Disagrees);
        assert_eq!(Verdict::of(&[open]), Verdict::NotEvaluated);
        assert_eq!(Verdict::of(&[]), Verdict::NotEvaluated);
    }

    /// Plateaus of tied values, growth with a fall, spread, mirror differences.
    #[test]
    fn primitives_measure_the_papers_words() {
        let s = [(0.0, 0.5), (1.0, 1.0), (2.0, 0.999), (3.0, 0.2)];
        let m = maximum(&s, 0.005).unwrap();
        assert_eq!((m.x_lo, m.x_hi, m.value, m.centre()), (1.0, 2.0, 1.0, 1.5));
        assert_eq!(minimum(&s, 0.0).unwrap().x_lo, 3.0);
        assert!(
            grows(&[(0.0, 0.1), (1.0, 0.3), (2.0, 0.5)], 0.005)
                .unwrap()
                .0
        );
        // rises overall but falls by 0.1 on the way
        assert!(
            !grows(&[(0.0, 0.1), (1.0, 0.4), (2.0, 0.3), (3.0, 0.6)], 0.005)
                .unwrap()
                .0
        );
        assert!(!grows(&[(0.0, 0.5), (1.0, 0.5)], 0.005).unwrap().0);
        assert!((relative_spread(&[(0.0, 0.9), (1.0, 1.1)]).unwrap() - 0.2).abs() < 1e-12);
        let a = asymmetry(&[(-60.0, 0.2), (0.0, 0.4), (60.0, 0.9), (90.0, 0.5)]).unwrap();
        assert_eq!(a.0, 60.0);
        assert!((a.1 - 0.7).abs() < 1e-12);
    }

    /// Figure 10 drawn as the paper describes it agrees on every check; its
    /// mirror image (peaks at negative ψ) disagrees with all but the asymmetry.
    #[test]
    fn finding6_agrees_with_the_papers_shape_and_not_its_mirror() {
        let psi: Vec<f64> = (-9..=9).map(|k| f64::from(k) * 10.0).collect();
        let d = |x: f64| 0.1 + 0.8 * (-((x - 60.0) / 25.0).powi(2)).exp();
        let daf = |x: f64| 1.0 + 0.6 * (-(x / 15.0).powi(2)).exp() * f64::from(u8::from(x >= 0.0));
        let figs = one("fig10", curve(Parameter::PsiDeg, &psi, d, daf));
        let f = finding6(&StudyData { figures: &figs });
        assert_eq!(f.verdict, Verdict::Agrees, "{:#?}", f.checks);
        assert_eq!(f.checks.len(), 6);

        let figs = one(
            "fig10",
            curve(Parameter::PsiDeg, &psi, |x| d(-x), |x| daf(-x)),
        );
        let f = finding6(&StudyData { figures: &figs });
        assert_eq!(f.verdict, Verdict::Partly);
        let held: Vec<bool> = f.checks.iter().map(|c| c.holds == Some(true)).collect();
        // DAF peak at 0 and D_max small there still hold; the rest do not
        assert_eq!(held, [false, true, true, false, false, true]);
        assert!(f.reason().starts_with("3 of 6 checks hold"));
    }

    /// Figure 12: D_HBN below D_max at high speed is a disagreement of that
    /// check, with the margin note giving D_HBN/D_S against DAF.
    #[test]
    fn finding9_compares_d_hbn_with_d_max_at_every_speed() {
        let speeds = [0.0, 60.0, 120.0];
        let mut c = curve(
            Parameter::TrainSpeedKmh,
            &speeds,
            |v| 0.4 + 0.6 * v / 120.0,
            |v| 1.0 + 0.3 * v / 120.0,
        );
        for r in &mut c.rows {
            r.d_hbn = Some(0.5 + 0.3 * r.train_speed_kmh / 120.0);
        }
        let figs = one("fig12", c);
        let f = finding9(&StudyData { figures: &figs });
        let held: Vec<bool> = f.checks.iter().map(|c| c.holds == Some(true)).collect();
        assert_eq!(held, [true, true, true, false]);
        assert_eq!(f.verdict, Verdict::Partly);
        assert!(f.checks[3].evidence.contains("not at 2 of 3 speeds"));
        assert!(
            f.notes
                .iter()
                .any(|n| n.contains("at 120 km/h") && n.contains("(D_max = 1"))
        );
    }

    /// Runaways and refused runs are counted in the notes, grouped by kind.
    #[test]
    fn failures_are_noted_by_kind() {
        let ok = row(BASIC, 1.0, 1.2);
        let run = |msg: &str| Row {
            status: msg.into(),
            d_max: None,
            lift_off: None,
            ..ok.clone()
        };
        let rows = [
            ok.clone(),
            run("numerical failure: runaway at t = 3 s: body rotation"),
            run("numerical failure: runaway at t = 9 s: body rotation"),
            run(
                "invalid input: /dt_s: the run would simulate 400 s in 3000000 steps; at most 300 s",
            ),
        ];
        let notes = data_notes(&rows.iter().collect::<Vec<_>>());
        assert_eq!(notes.len(), 3);
        let mut timed = rows.clone();
        for r in &mut timed[1..3] {
            r.window_x0_m = Some(400.0);
            r.relative_speed_ms = Some(40.0);
        }
        let notes = data_notes(&timed.iter().collect::<Vec<_>>());
        // τ = 15 s settle + 10 s to closest approach + t = 3 and 9 s
        assert_eq!(
            notes[3],
            "the 2 run-aways happen 28.0–34.0 s of simulated time after the start of their runs \
             (settle included), while their closest approaches fall 25.0–25.0 s after it"
        );
        assert!(notes[0].starts_with("1 of 4 simulations lifted a wheel"));
        assert!(notes[1].starts_with("2 of 4 simulations gave no D: the 42-DOF model ran away"));
        assert!(notes[2].contains("limit on simulated time"));
    }

    /// Finding 2's peak band and the fall-off on both sides.
    #[test]
    fn finding2_locates_the_core_radius_peak() {
        let rc = [10.0, 20.0, 25.0, 30.0, 60.0, 100.0];
        let figs = one(
            "fig06",
            curve(
                Parameter::CoreRadiusM,
                &rc,
                |r| 1.0 - ((r - 25.0) / 60.0).powi(2),
                |r| 1.5 - ((r - 80.0) / 60.0).powi(2),
            ),
        );
        let f = finding2(&StudyData { figures: &figs });
        let held: Vec<bool> = f.checks.iter().map(|c| c.holds == Some(true)).collect();
        assert_eq!(held, [true, false, true]);
    }

    /// The row with its quasi-static part: D_qs, and the two factors.
    fn with_qs(mut r: Row, d_qs: f64) -> Row {
        r.d_qs = Some(d_qs);
        r.load_factor = Some(d_qs / r.d_s.unwrap());
        r.dynamic_factor = Some(r.d_max.unwrap() / d_qs);
        r
    }

    fn part(holds: bool, spread: f64) -> Check {
        Check {
            spread: Some(spread),
            ..check(String::new(), || Some((holds, String::new())))
        }
    }

    /// The locus is the part that fails alone; when both fail (or both
    /// hold), the part that varies more; none for a check that holds.
    #[test]
    fn locus_follows_the_failing_part() {
        let failed = |parts: Vec<Check>| Check {
            parts,
            ..check(String::new(), || Some((false, String::new())))
        };
        let cases = [
            (vec![part(false, 1.1), part(true, 1.5)], Locus::QuasiStatic),
            (vec![part(true, 1.5), part(false, 1.1)], Locus::Dynamic),
            (
                vec![part(false, 1.1), part(false, 1.5)],
                Locus::MostlyDynamic,
            ),
            (
                vec![part(true, 1.5), part(true, 1.1)],
                Locus::MostlyQuasiStatic,
            ),
            (vec![part(false, 1.0)], Locus::QuasiStatic),
            (vec![part(true, 1.0)], Locus::Dynamic),
        ];
        for (parts, locus) in cases {
            assert_eq!(failed(parts.clone()).locus(), Some(locus), "{parts:?}");
        }
        let open = Check {
            holds: None,
            ..part(true, 1.0)
        };
        assert_eq!(
            failed(vec![open, part(true, 1.0)]).locus(),
            Some(Locus::Unknown)
        );
        let held = Check {
            parts: vec![part(false, 1.0)],
            ..part(true, 1.0)
        };
        assert_eq!(held.locus(), None);
    }

    /// Finding 1 when the encounter's loads follow the paper (Burgers–Rott
    /// gives the largest D_qs) and the dynamics do not (Sullivan's larger
    /// dynamic factor gives it the largest D_max): the failed D_max check is
    /// made on both parts and located in the dynamics.
    #[test]
    fn a_difference_of_the_dynamics_is_located_there() {
        use crate::physics::vortex::VortexModel::{BurgersRott, Rankine, Sullivan};
        let rows = [
            (Rankine, 0.70, 0.61),
            (BurgersRott, 0.65, 0.645),
            (Sullivan, 0.80, 0.635),
        ]
        .into_iter()
        .map(|(m, d_max, qs)| {
            let p = BASIC.with(Parameter::Model, Value::Model(m)).unwrap();
            with_qs(row(p, d_max, 0.9), qs)
        })
        .collect();
        let c = CurveData {
            label: "c".into(),
            varied: Parameter::Model,
            rows,
        };
        let f = finding1(&StudyData {
            figures: &one("fig05", c),
        });
        let d_max = &f.checks[0];
        assert_eq!(d_max.holds, Some(false));
        let held: Vec<Option<bool>> = d_max.parts.iter().map(|p| p.holds).collect();
        assert_eq!(held, [Some(true), Some(false)], "{:?}", d_max.parts);
        assert_eq!(d_max.locus(), Some(Locus::Dynamic));
        assert!(
            f.likely_reason().starts_with("dynamic in"),
            "{}",
            f.likely_reason()
        );
        assert!(f.loci_summary().contains("dynamic"));
    }

    /// The reason counts every failed check: located ones by locus, the
    /// others as not split; a finding whose checks hold has none.
    #[test]
    fn likely_reason_counts_every_failed_check() {
        let fail = |parts: Vec<Check>| Check {
            parts,
            ..check(String::new(), || Some((false, String::new())))
        };
        let f = Finding::new(
            1,
            "fig05",
            STATEMENTS[0],
            vec![
                fail(vec![part(true, 1.0), part(false, 1.2)]),
                fail(vec![]),
                part(true, 1.0),
            ],
            vec![],
        );
        let why = f.likely_reason();
        assert!(why.starts_with("dynamic in 1 of 2 failed checks"), "{why}");
        assert!(why.contains("1 of 2 failed checks not split"), "{why}");
        assert_eq!(f.loci_summary(), "dynamic 1");
        let agrees = Finding::new(1, "fig05", STATEMENTS[0], vec![part(true, 1.0)], vec![]);
        assert_eq!(agrees.likely_reason(), "");
    }
}
