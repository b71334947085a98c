//! The parameter study of the paper (§3–4) and beyond: grids of encounters
//! simulated in parallel, written to resumable CSVs, judged against the
//! paper's findings.
//!
//! - [`grid`]: the seven parameters as a point; user grids (`study sweep`).
//! - [`paper`]: Figures 5–12 and Table 2 as grids (`study paper`).
//! - [`search`]: the worst encounter over the whole space (`study worst-case`).
//! - [`run`]: one simulation per point, all cores, results in input order.
//! - [`row`], [`resume`]: the CSV row and the file that resumes an interrupted run.
//! - [`verdicts`], [`report`]: the nine findings checked from the data; `report.md`.
//!
//! The physics stays in [`crate::physics`] (pure); only [`resume`] does I/O.

pub mod grid;
pub mod paper;
pub mod report;
pub mod resume;
pub mod row;
pub mod run;
pub mod search;
pub mod verdicts;
