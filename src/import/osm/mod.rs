//! A railway line from OpenStreetMap data (issue 15, `docs/lines.md`).
//!
//! Reading ([`read`]: `.osm.pbf` through the `osmpbf` crate, `.osm` XML
//! through `quick-xml`, Overpass API JSON through serde) gives the ways that
//! carry a `railway` tag, each with its nodes' positions and its tags. The
//! rest is pure and in order: [`filter`] (`railway=rail`, the caller's
//! `TAG=VALUE` filters and bounding box), [`chain`] (ways joined into
//! continuous chains through shared nodes and switches), [`tags`] (structure,
//! speed and gauge of a way), [`curvature`] (radius along a chain from a
//! circle fit), [`sections`] (chains cut into the sections of a line
//! document, every estimated or assumed value marked), [`document`] (the
//! steps in order, and the checked line document), [`report`] and [`plot`]
//! (a table and an SVG map).
//!
//! Map data © OpenStreetMap contributors, under the Open Database Licence
//! 1.0: a line document made from it names that in each section's
//! `provenance.source`.

pub mod chain;
pub mod curvature;
pub mod document;
pub mod filter;
pub mod plot;
pub mod read;
pub mod report;
pub mod sections;
pub mod tags;

use std::collections::BTreeMap;

/// The attribution OpenStreetMap's licence asks for.
pub const ATTRIBUTION: &str = "© OpenStreetMap contributors, ODbL 1.0";

/// A node of a way: its OSM id and WGS84 position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OsmNode {
    pub id: i64,
    pub lat: f64,
    pub lon: f64,
}

/// A way with its nodes in order and its tags.
#[derive(Debug, Clone, PartialEq)]
pub struct OsmWay {
    pub id: i64,
    pub tags: BTreeMap<String, String>,
    pub nodes: Vec<OsmNode>,
}

impl OsmWay {
    /// The value of tag `key`, if the way has it.
    pub fn tag(&self, key: &str) -> Option<&str> {
        self.tags.get(key).map(String::as_str)
    }
}
