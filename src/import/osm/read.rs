//! Readers for the three forms OpenStreetMap data comes in: the PBF format
//! (`osmpbf`), the XML format (`quick-xml`, streamed) and an Overpass API
//! answer in JSON (`out geom`, with each way's positions, or `out body` with
//! the nodes as their own elements).
//!
//! Each gives the ways that carry a `railway` tag, with their nodes'
//! positions. A way whose node is not in the file (an extract clipped at its
//! border) is kept as the runs of consecutive nodes that are, each of at
//! least two nodes; the count of nodes dropped is returned, so the caller can
//! say so.

use crate::import::osm::{OsmNode, OsmWay};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a readable OSM PBF file: {message}")]
    Pbf { path: String, message: String },
    #[error("{path}: not readable OSM XML: {message}")]
    Xml { path: String, message: String },
    #[error("{path}: not an Overpass API JSON answer: {source}")]
    Json {
        path: String,
        source: serde_json::Error,
    },
}

/// The rail ways of a file and how many of their node references the file
/// had no position for.
#[derive(Debug, Clone, PartialEq)]
pub struct RailWays {
    pub ways: Vec<OsmWay>,
    pub missing_nodes: usize,
}

/// A way as read, before its node references are resolved.
struct RawWay {
    id: i64,
    tags: BTreeMap<String, String>,
    refs: Vec<i64>,
}

/// Read `path`: `.pbf` as PBF, `.json` as Overpass JSON, anything else as
/// XML when it begins with `<` and as PBF otherwise.
pub fn read_file(path: &Path) -> Result<RailWays, ReadError> {
    let name = path.display().to_string();
    let io = |source| ReadError::Io {
        path: name.clone(),
        source,
    };
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext.eq_ignore_ascii_case("pbf") {
        return read_pbf(path);
    }
    let bytes = std::fs::read(path).map_err(io)?;
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace()).copied();
    match (ext.to_ascii_lowercase().as_str(), first) {
        ("json", _) | (_, Some(b'{')) => {
            read_overpass_json(&bytes).map_err(|source| ReadError::Json {
                path: name.clone(),
                source,
            })
        }
        (_, Some(b'<')) => read_xml(&bytes).map_err(|message| ReadError::Xml {
            path: name.clone(),
            message,
        }),
        _ => read_pbf(path),
    }
}

/// A PBF file, in two passes: the rail ways, then only their nodes.
pub fn read_pbf(path: &Path) -> Result<RailWays, ReadError> {
    use osmpbf::{Element, ElementReader};
    let err = |e: osmpbf::Error| ReadError::Pbf {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut raw = Vec::new();
    ElementReader::from_path(path)
        .map_err(err)?
        .for_each(|element| {
            if let Element::Way(w) = element
                && w.tags().any(|(k, _)| k == "railway")
            {
                raw.push(RawWay {
                    id: w.id(),
                    tags: w.tags().map(|(k, v)| (k.into(), v.into())).collect(),
                    refs: w.refs().collect(),
                });
            }
        })
        .map_err(err)?;
    let wanted: HashSet<i64> = raw.iter().flat_map(|w| w.refs.iter().copied()).collect();
    let mut positions = HashMap::new();
    let mut keep = |id: i64, lat: f64, lon: f64| {
        if wanted.contains(&id) {
            positions.insert(id, (lat, lon));
        }
    };
    ElementReader::from_path(path)
        .map_err(err)?
        .for_each(|element| match element {
            Element::Node(n) => keep(
                n.id(),
                decimicro(n.decimicro_lat()),
                decimicro(n.decimicro_lon()),
            ),
            Element::DenseNode(n) => keep(
                n.id(),
                decimicro(n.decimicro_lat()),
                decimicro(n.decimicro_lon()),
            ),
            _ => {}
        })
        .map_err(err)?;
    Ok(resolve(raw, &positions))
}

/// Degrees from OSM's 10⁻⁷ degree units, as the nearest double to the
/// decimal OSM writes (47.1866181, not 47.186618100000004 from lat()).
fn decimicro(v: i32) -> f64 {
    f64::from(v) / 1e7
}

/// OSM XML (`<node id lat lon>`, `<way id>` with `<nd ref>` and `<tag k v>`).
pub fn read_xml(bytes: &[u8]) -> Result<RailWays, String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_reader(bytes);
    let mut buf = Vec::new();
    let mut state = XmlState::default();
    loop {
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| format!("at byte {}: {e}", reader.buffer_position()))?;
        match event {
            Event::Start(e) => state.element(&e)?,
            Event::Empty(e) => {
                state.element(&e)?;
                if e.name().as_ref() == "way" {
                    state.end_way();
                }
            }
            Event::End(e) if e.name().as_ref() == "way" => state.end_way(),
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    Ok(resolve(state.ways, &state.positions))
}

/// What the XML reader has read so far.
#[derive(Default)]
struct XmlState {
    positions: HashMap<i64, (f64, f64)>,
    ways: Vec<RawWay>,
    current: Option<RawWay>,
}

impl XmlState {
    /// A `node`, `way`, `nd` or `tag` element's start; others are skipped.
    fn element(&mut self, e: &quick_xml::events::BytesStart<'_>) -> Result<(), String> {
        let attrs = attributes(e)?;
        let get = |k: &str| attrs.get(k).map(String::as_str);
        match e.name().as_ref() {
            "node" => {
                let id = int(get("id"))?;
                self.positions
                    .insert(id, (number(get("lat"))?, number(get("lon"))?));
            }
            "way" => {
                self.current = Some(RawWay {
                    id: int(get("id"))?,
                    tags: BTreeMap::new(),
                    refs: Vec::new(),
                });
            }
            "nd" => {
                if let Some(w) = self.current.as_mut() {
                    w.refs.push(int(get("ref"))?);
                }
            }
            "tag" => {
                if let (Some(w), Some(k), Some(v)) = (self.current.as_mut(), get("k"), get("v")) {
                    w.tags.insert(k.into(), v.into());
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The way being read is complete: kept when it has a `railway` tag.
    fn end_way(&mut self) {
        let way = self.current.take();
        self.ways
            .extend(way.filter(|w| w.tags.contains_key("railway")));
    }
}

/// An element's attributes, unescaped.
fn attributes(e: &quick_xml::events::BytesStart<'_>) -> Result<HashMap<String, String>, String> {
    e.attributes()
        .map(|a| {
            let a = a.map_err(|e| e.to_string())?;
            let key = a.key.as_ref().to_string();
            let value = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|e| e.to_string())?
                .into_owned();
            Ok((key, value))
        })
        .collect()
}

fn int(v: Option<&str>) -> Result<i64, String> {
    let v = v.ok_or("an element lacks its id or ref")?;
    v.parse().map_err(|_| format!("`{v}` is not an integer id"))
}

fn number(v: Option<&str>) -> Result<f64, String> {
    let v = v.ok_or("a node lacks its lat or lon")?;
    v.parse().map_err(|_| format!("`{v}` is not a number"))
}

/// An Overpass API answer.
#[derive(Deserialize)]
struct Overpass {
    elements: Vec<Element>,
}

#[derive(Deserialize)]
struct Element {
    #[serde(rename = "type")]
    kind: String,
    id: i64,
    lat: Option<f64>,
    lon: Option<f64>,
    #[serde(default)]
    nodes: Vec<i64>,
    /// `out geom`: the position of each of `nodes`, in order (null for a
    /// node outside the query's area).
    #[serde(default)]
    geometry: Vec<Option<LatLonJson>>,
    #[serde(default)]
    tags: BTreeMap<String, String>,
}

#[derive(Deserialize, Clone, Copy)]
struct LatLonJson {
    lat: f64,
    lon: f64,
}

/// An Overpass JSON answer: positions from each way's `geometry` where it
/// has one, else from the answer's node elements.
pub fn read_overpass_json(bytes: &[u8]) -> Result<RailWays, serde_json::Error> {
    let answer: Overpass = serde_json::from_slice(bytes)?;
    let mut positions = HashMap::new();
    for e in &answer.elements {
        if let (Some(lat), Some(lon)) = (e.lat, e.lon) {
            positions.insert(e.id, (lat, lon));
        }
    }
    let mut raw = Vec::new();
    for e in answer.elements {
        if e.kind != "way" || !e.tags.contains_key("railway") {
            continue;
        }
        if e.geometry.len() == e.nodes.len() {
            for (id, p) in e.nodes.iter().zip(&e.geometry) {
                if let Some(p) = p {
                    positions.insert(*id, (p.lat, p.lon));
                }
            }
        }
        raw.push(RawWay {
            id: e.id,
            tags: e.tags,
            refs: e.nodes,
        });
    }
    Ok(resolve(raw, &positions))
}

/// The ways with their positions: each way as the runs of consecutive nodes
/// that have one (at least two nodes a run).
fn resolve(raw: Vec<RawWay>, positions: &HashMap<i64, (f64, f64)>) -> RailWays {
    let mut ways = Vec::new();
    let mut missing_nodes = 0;
    for w in raw {
        let mut run: Vec<OsmNode> = Vec::new();
        let mut flush = |run: &mut Vec<OsmNode>| {
            if run.len() >= 2 {
                ways.push(OsmWay {
                    id: w.id,
                    tags: w.tags.clone(),
                    nodes: std::mem::take(run),
                });
            }
            run.clear();
        };
        for id in &w.refs {
            match positions.get(id) {
                Some(&(lat, lon)) => run.push(OsmNode { id: *id, lat, lon }),
                None => {
                    missing_nodes += 1;
                    flush(&mut run);
                }
            }
        }
        flush(&mut run);
    }
    RailWays {
        ways,
        missing_nodes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-written XML file: two nodes, a rail way over them and a road.
    #[test]
    fn xml_gives_the_rail_ways_with_positions_and_tags() {
        let xml = br#"<?xml version="1.0"?>
<osm version="0.6">
  <node id="1" lat="47.1" lon="9.5"/>
  <node id="2" lat="47.2" lon="9.6"><tag k="railway" v="switch"/></node>
  <way id="10"><nd ref="1"/><nd ref="2"/><tag k="railway" v="rail"/><tag k="name" v="A &amp; B"/></way>
  <way id="11"><nd ref="1"/><nd ref="2"/><tag k="highway" v="primary"/></way>
  <way id="12"/>
</osm>"#;
        let r = read_xml(xml).unwrap();
        assert_eq!(r.missing_nodes, 0);
        assert_eq!(r.ways.len(), 1);
        assert_eq!(r.ways[0].id, 10);
        assert_eq!(r.ways[0].tag("name"), Some("A & B"));
        assert_eq!(
            r.ways[0].nodes,
            vec![
                OsmNode {
                    id: 1,
                    lat: 47.1,
                    lon: 9.5
                },
                OsmNode {
                    id: 2,
                    lat: 47.2,
                    lon: 9.6
                }
            ]
        );
    }

    /// A node missing from the file splits its way; a run of one node is dropped.
    #[test]
    fn missing_nodes_split_the_way() {
        let json = br#"{"elements": [
            {"type": "node", "id": 1, "lat": 50.0, "lon": 8.0},
            {"type": "node", "id": 2, "lat": 50.1, "lon": 8.0},
            {"type": "node", "id": 4, "lat": 50.3, "lon": 8.0},
            {"type": "way", "id": 7, "nodes": [1, 2, 3, 4], "tags": {"railway": "rail"}}]}"#;
        let r = read_overpass_json(json).unwrap();
        assert_eq!(r.missing_nodes, 1);
        assert_eq!(r.ways.len(), 1);
        assert_eq!(r.ways[0].nodes.len(), 2);
    }
}
