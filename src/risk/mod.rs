//! Tornado risk of a line (issue 19): the annual probability that a train
//! on each section is overturned, with and without the radar rule, by Monte
//! Carlo over a tornado climatology. Pure: the CLI reads the files.
//!
//! - [`record`]: the SPC tornado record (its dBase table) parsed;
//! - [`climatology`]: a region's rate per km² per year and joint sample;
//! - [`params`]: record → the product's vortex (V_max, R_c, V_m), every rule configurable;
//! - [`line_model`]: the sections in one plane with U_cr per speed, cached;
//! - [`sample`]: tornado i drawn from its own stream (seed, i);
//! - [`crossing`]: one tornado against one section: danger length and time;
//! - [`exposure`]: the probability a train is in the danger;
//! - [`rule`]: the radar and the service's decision rule;
//! - [`estimate`], [`tally`]: the run, its ordered sums, the estimates and intervals;
//! - [`dynamic`]: the 42-DOF model on the worst crossings;
//! - [`plot`]: the report's figures (SVG text); [`report`]: the per-section CSV.
//! - [`sweep`]: risk against detection probability and lead time.
//!
//! `docs/risk.md` states every assumption with its source.

pub mod climatology;
pub mod crossing;
pub mod dynamic;
pub mod estimate;
pub mod exposure;
pub mod line_model;
pub mod params;
pub mod plot;
pub mod record;
pub mod report;
pub mod rule;
pub mod sample;
pub mod sweep;
pub mod tally;
