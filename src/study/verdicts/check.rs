//! The check machinery: a [`Check`] (a claim made measurable, whether it
//! holds, the numbers, and its quasi-static and dynamic parts), where a
//! failed one differs ([`Locus`]), a [`Finding`] and its [`Verdict`].

use crate::study::paper::Kind;
use crate::study::row::Quantity;
use crate::study::verdicts::data::CurveData;
use crate::study::verdicts::measure::spread;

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
    /// What that figure is: a curve plot, Table 2 (no plot), Figure 12.
    pub kind: Kind,
    /// The paper's statement (`validation.md` §5).
    pub statement: &'static str,
    pub checks: Vec<Check>,
    /// Facts of the data that bear on the verdict (saturation, failures).
    pub notes: Vec<String>,
    pub verdict: Verdict,
}

impl Finding {
    /// The finding `number` with its verdict from `checks`.
    pub(super) fn new(
        number: u8,
        (figure, kind): (&'static str, Kind),
        statement: &'static str,
        checks: Vec<Check>,
        notes: Vec<String>,
    ) -> Finding {
        let verdict = Verdict::of(&checks);
        Finding {
            number,
            figure,
            kind,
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

/// A check of `claim`: `test` gives whether it holds and the numbers, or
/// `None` when the data do not allow it (too few points with a value).
pub(super) fn check(claim: String, test: impl FnOnce() -> Option<(bool, String)>) -> Check {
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
pub(super) fn split(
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
