//! The measurable forms of the paper's words on a series of (x, value)
//! points (`validation.md` §5): the extremes and their plateau of tied
//! values, growth, spread and mirror asymmetry, with their tolerances.

use crate::study::row::Quantity;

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

    /// The value and where, in words.
    pub fn describe(&self) -> String {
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
pub(super) fn at(s: &[(f64, f64)], x: f64) -> Option<f64> {
    s.iter().find(|(u, _)| *u == x).map(|&(_, v)| v)
}

/// max / min of a positive series.
pub(super) fn spread(s: &[(f64, f64)]) -> Option<f64> {
    let lo = s.iter().map(|p| p.1).reduce(f64::min)?;
    let hi = s.iter().map(|p| p.1).reduce(f64::max)?;
    (lo > 0.0).then(|| hi / lo)
}

pub(super) fn tol(q: Quantity) -> f64 {
    if q.is_ratio() { TOL_DAF } else { TOL_D }
}
