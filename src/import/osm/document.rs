//! The import in order: the rail ways read from a file → selected → chains
//! → sections → a line document, validated as `PUT /v1/lines/{id}`
//! validates it (`ops::line::Line::validate`; whether the rolling stock
//! exists is the service's check).

use crate::import::osm::chain::{self, chains};
use crate::import::osm::filter::{BBox, TagFilter, select};
use crate::import::osm::read::RailWays;
use crate::import::osm::sections::{SectionError, SectionOptions, sections};
use crate::import::osm::tags;
use crate::ops::line::{FeatureCollectionTag, Line};
use crate::physics::coefficients::{FieldError, Structure, join_errors};
use std::collections::{BTreeMap, BTreeSet};

/// What to import and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    pub filters: Vec<TagFilter>,
    pub bbox: Option<BBox>,
    /// The line's name; default: the ways' most common `name` tag.
    pub name: Option<String>,
    pub sections: SectionOptions,
}

/// Why no line document came out.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("no railway=rail way matches the filters and the box")]
    NoWays,
    #[error(transparent)]
    Section(#[from] SectionError),
    #[error("the imported line is not a valid line document: {}", join_errors(.0))]
    Invalid(Vec<FieldError>),
}

/// A chain as the report lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSummary {
    pub length_m: f64,
    pub way_ids: Vec<i64>,
}

/// The line document and what a person checks it against.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    pub line: Line,
    pub chains: Vec<ChainSummary>,
    /// Distinct rail ways selected.
    pub ways: usize,
    /// Of those, tagged as bridges (`tags::structure`).
    pub bridge_ways: usize,
    /// Node references of the rail ways the file had no position for.
    pub missing_nodes: usize,
}

/// Import the rail ways `read` as a line.
pub fn import(read: &RailWays, o: &ImportOptions) -> Result<Imported, ImportError> {
    let ways = select(&read.ways, &o.filters, o.bbox);
    if ways.is_empty() {
        return Err(ImportError::NoWays);
    }
    let joined = chains(&ways);
    let features = sections(&joined, &ways, &o.sections)?;
    let distinct: BTreeMap<i64, Structure> =
        ways.iter().map(|w| (w.id, tags::structure(w))).collect();
    let line = Line {
        kind: FeatureCollectionTag::FeatureCollection,
        name: o
            .name
            .clone()
            .unwrap_or_else(|| common_name(&ways, &o.sections.line_id)),
        fictional: false,
        features,
    };
    line.validate().map_err(ImportError::Invalid)?;
    tracing::info!(
        ways = distinct.len(),
        chains = joined.len(),
        sections = line.features.len(),
        "imported an OpenStreetMap line"
    );
    Ok(Imported {
        chains: joined
            .iter()
            .map(|c| ChainSummary {
                length_m: c.length_m(),
                way_ids: chain::way_ids(c, &ways),
            })
            .collect(),
        ways: distinct.len(),
        bridge_ways: distinct
            .values()
            .filter(|s| **s == Structure::Bridge)
            .count(),
        missing_nodes: read.missing_nodes,
        line,
    })
}

/// The `name` most of the ways carry (the first in order of equals), else the id.
fn common_name(ways: &[crate::import::osm::OsmWay], line_id: &str) -> String {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut seen = BTreeSet::new();
    for w in ways.iter().filter(|w| seen.insert(w.id)) {
        if let Some(n) = w.tag("name") {
            *counts.entry(n).or_default() += 1;
        }
    }
    counts
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(a.0)))
        .map_or_else(|| line_id.to_string(), |(n, _)| n.to_string())
}
