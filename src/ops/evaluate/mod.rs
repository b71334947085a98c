//! The recommendation for one section (`operations.md` §3, §5): the RTRI
//! detailed equation for each rolling stock type that runs there, at the
//! design wind speed and the worst wind direction, over every curvature case
//! of the section; the most restrictive result governs.
//!
//! - [`recommendation`]: what a section evaluation returns (STOP / RESTRICT /
//!   CONTINUE and the numbers it rests on).
//! - [`solver`]: the RTRI speed checks of one rolling stock type on one
//!   structure and curvature case at V_d.
//! - [`policy`]: the decision rules, pure: one case, one type, one section,
//!   the standing check. [`evaluate_section`] and [`standing_safe`] apply
//!   them directly.
//! - [`cache`]: the [`Evaluator`], which memoises the policy's case results
//!   across sections and computes them ahead in parallel; it calls the
//!   policy's functions and has no decision rule of its own.

pub mod cache;
pub mod policy;
pub mod recommendation;
pub mod solver;

pub use cache::{EvaluationMemo, Evaluator};
pub use policy::{evaluate_section, standing_safe};
pub use recommendation::{
    Curvature, Recommendation, RecommendationName, SectionEvaluation, StockRef, StockResult,
};
