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
//!
//! - [`data`]: the study's rows by figure and curve, as the checks read them.
//! - [`measure`]: the measurable forms of the paper's words on a series,
//!   with their tolerances.
//! - [`check`]: a [`Check`], its parts and locus; a [`Finding`] and its
//!   [`Verdict`]; how a check is made and split into parts.
//! - [`shapes`]: the shape checks of a curve (largest near, grows, about
//!   constant, differs between ±x, …) from which the findings are built.
//! - [`notes`]: the facts of the data that bear on a verdict (wheel lift,
//!   failed simulations, the RTRI margin).
//! - [`findings`]: the paper's nine statements and their checks.

pub mod check;
pub mod data;
pub mod findings;
pub mod measure;
pub mod notes;
pub mod shapes;
#[cfg(test)]
mod tests;

pub use check::{Check, Finding, Locus, Verdict};
pub use data::{CurveData, FigureData, StudyData};
pub use findings::{STATEMENTS, evaluate};
pub use measure::{
    CONSTANT_SPREAD, DIFFER, Extremum, SAME, SMALL_FRACTION, TOL_D, TOL_DAF, asymmetry, grows,
    maximum, minimum, relative_spread,
};
pub use notes::data_notes;
