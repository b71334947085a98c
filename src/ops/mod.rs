//! The decision layer (`operations.md`): from a vortex track to STOP /
//! RESTRICT / CONTINUE per line section.
//!
//! - [`assess`]: a track → affected sections, windows, recommendations.
//! - [`config`]: every default of `operations.md`, validated and recorded.
//! - [`dynamic`]: the optional dynamic check (42-DOF simulation) that may escalate.
//! - [`evaluate`]: the recommendation for one section (RTRI per rolling stock).
//! - [`geo`]: WGS84 positions and the local metric plane about the vortex.
//! - [`corridor`]: predicted path, danger corridor, section windows.
//! - [`data_issue`]: named problems with the data a decision rests on, and
//!   the safety rule for them (never CONTINUE).
//! - [`line`]: lines and sections (GeoJSON), validated as a whole.
//! - [`line_provenance`]: a section's gauge and where derived values come from.
//! - [`lost`]: stale and lost vortices, the corridor grown to now, the least restriction.
//! - [`section_index`]: R*-tree of the sections, to find candidates fast.
//! - [`status`]: the most restrictive active decision of a section at a time.
//! - [`track`]: the vortex track as the dispatch system sends it.
//! - [`track_parts`]: whether a track's motion and path agree, and the
//!   parts its corridor is the union of.

pub mod assess;
pub mod config;
pub mod corridor;
pub mod data_issue;
pub mod dynamic;
pub mod evaluate;
pub mod geo;
pub mod line;
pub mod line_geometry;
pub mod line_provenance;
pub mod lost;
pub mod section_index;
pub mod status;
pub mod track;
pub mod track_parts;
