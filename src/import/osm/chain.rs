//! Ways joined into continuous chains by their shared nodes.
//!
//! The rule, in three steps:
//! 1. Every way is split at each node it shares with another way (or with
//!    itself), so that ways meet only at the ends of the pieces ("edges").
//! 2. At each node, the edge ends that meet there are paired into through
//!    routes, straightest first: the pair whose track turns least between
//!    them is joined, then the straightest of the rest, and so on, for turns
//!    up to [`MAX_TURN_DEG`]. At a switch (three ends) the two of the
//!    through track pair (they turn by almost nothing) and the diverging
//!    track ends its chain there; at a crossing (four ends) each track goes
//!    straight on; at a node of two ends the track continues unless it turns
//!    sharply. A turn is measured over the first [`BEARING_M`] of each edge.
//! 3. Chains are followed from the ends that have no partner; what is left
//!    is closed loops, each opened at its first way's first node. A chain
//!    runs from its northern end to its southern one, or from west to east
//!    when its ends lie further apart east–west than north–south; chains are
//!    ordered longest first.

use crate::import::osm::{OsmNode, OsmWay};
use crate::ops::geo::{Enu, LatLon, LocalFrame};
use std::collections::{HashMap, HashSet};

/// Two edge ends join when the track turns by at most this much between
/// them: a switch's diverging track turns a few degrees, a junction's
/// curve more over its length, a crossing about 90°.
pub const MAX_TURN_DEG: f64 = 30.0;

/// How far along an edge its direction at an end is measured, m.
pub const BEARING_M: f64 = 20.0;

/// A continuous chain: its nodes in order, and for each segment between
/// consecutive nodes the index (in the ways given to [`chains`]) of the
/// way it belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub nodes: Vec<OsmNode>,
    pub segment_way: Vec<usize>,
}

impl Chain {
    /// Length along the nodes, m ([`distance_m`]).
    pub fn length_m(&self) -> f64 {
        self.nodes
            .windows(2)
            .map(|w| distance_m(&w[0], &w[1]))
            .sum()
    }
}

/// Distance between two nodes, m, measured as the line document measures
/// a segment (`ops::line_geometry::LineString::length_m`: in the east-north
/// plane at its first end), so that a section cut at `max_section_m` is that
/// long in the document.
pub fn distance_m(a: &OsmNode, b: &OsmNode) -> f64 {
    let frame = LocalFrame::new(LatLon {
        lat_deg: a.lat,
        lon_deg: a.lon,
    });
    frame
        .project(LatLon {
            lat_deg: b.lat,
            lon_deg: b.lon,
        })
        .dist(Enu::default())
}

/// A piece of a way between nodes shared with other ways.
struct Edge {
    way: usize,
    nodes: Vec<OsmNode>,
}

/// One end of an edge: (edge index, 0 = first node, 1 = last node).
type End = (usize, usize);

/// The chains of `ways` (see the module doc for the rule).
pub fn chains(ways: &[OsmWay]) -> Vec<Chain> {
    let edges = split_at_shared_nodes(ways);
    let partner = pair_ends(&edges);
    let mut visited = vec![false; edges.len()];
    let mut out = Vec::new();
    for e in 0..edges.len() {
        for end in [0, 1] {
            if !visited[e] && !partner.contains_key(&(e, end)) {
                out.push(walk(&edges, &partner, (e, end), &mut visited));
            }
        }
    }
    for e in 0..edges.len() {
        if !visited[e] {
            out.push(walk(&edges, &partner, (e, 0), &mut visited));
        }
    }
    let mut out: Vec<Chain> = out.into_iter().map(oriented).collect();
    out.sort_by(|a, b| b.length_m().total_cmp(&a.length_m()));
    out
}

/// Step 1: each way cut at every node used more than once over all ways.
fn split_at_shared_nodes(ways: &[OsmWay]) -> Vec<Edge> {
    let mut uses: HashMap<i64, usize> = HashMap::new();
    for w in ways {
        for n in &w.nodes {
            *uses.entry(n.id).or_default() += 1;
        }
    }
    let mut edges = Vec::new();
    for (way, w) in ways.iter().enumerate() {
        let mut start = 0;
        for i in 1..w.nodes.len() {
            if i == w.nodes.len() - 1 || uses[&w.nodes[i].id] > 1 {
                edges.push(Edge {
                    way,
                    nodes: w.nodes[start..=i].to_vec(),
                });
                start = i;
            }
        }
    }
    edges
}

/// The node at an end and the direction (radians, east = 0, north = π/2)
/// from it into the edge, measured to the first node [`BEARING_M`] away (or
/// the far end).
fn outward(edge: &Edge, end: usize) -> (i64, f64) {
    let nodes: Vec<&OsmNode> = if end == 0 {
        edge.nodes.iter().collect()
    } else {
        edge.nodes.iter().rev().collect()
    };
    let from = nodes[0];
    let to = nodes
        .iter()
        .find(|n| distance_m(from, n) >= BEARING_M)
        .unwrap_or(nodes.last().expect("an edge has two nodes"));
    let east = (to.lon - from.lon).to_radians() * from.lat.to_radians().cos();
    let north = (to.lat - from.lat).to_radians();
    (from.id, north.atan2(east))
}

/// Step 2: at each node, the ends paired straightest first.
fn pair_ends(edges: &[Edge]) -> HashMap<End, End> {
    let mut at: HashMap<i64, Vec<(End, f64)>> = HashMap::new();
    for (e, edge) in edges.iter().enumerate() {
        for end in [0, 1] {
            let (node, dir) = outward(edge, end);
            at.entry(node).or_default().push(((e, end), dir));
        }
    }
    let mut partner = HashMap::new();
    let mut nodes: Vec<_> = at.into_iter().collect();
    nodes.sort_by_key(|(id, _)| *id);
    for (_, ends) in nodes {
        let mut pairs = Vec::new();
        for i in 0..ends.len() {
            for j in i + 1..ends.len() {
                let turn = turn_deg(ends[i].1, ends[j].1);
                if turn <= MAX_TURN_DEG && ends[i].0.0 != ends[j].0.0 {
                    pairs.push((turn, ends[i].0, ends[j].0));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, a, b) in pairs {
            if !partner.contains_key(&a) && !partner.contains_key(&b) {
                partner.insert(a, b);
                partner.insert(b, a);
            }
        }
    }
    partner
}

/// The turn of a train coming in along one end (against its outward
/// direction `a`) and leaving along the other (`b`), degrees in [0, 180].
fn turn_deg(a: f64, b: f64) -> f64 {
    let between = (a - b).rem_euclid(std::f64::consts::TAU);
    let between = between.min(std::f64::consts::TAU - between);
    180.0 - between.to_degrees()
}

/// Step 3: the chain that starts at `start` and follows the pairs.
fn walk(edges: &[Edge], partner: &HashMap<End, End>, start: End, visited: &mut [bool]) -> Chain {
    let mut chain = Chain {
        nodes: Vec::new(),
        segment_way: Vec::new(),
    };
    let mut at = start;
    loop {
        let (e, end) = at;
        visited[e] = true;
        let mut nodes = edges[e].nodes.clone();
        if end == 1 {
            nodes.reverse();
        }
        let skip = usize::from(!chain.nodes.is_empty());
        chain.nodes.extend(nodes.into_iter().skip(skip));
        chain
            .segment_way
            .resize(chain.nodes.len() - 1, edges[e].way);
        match partner.get(&(e, 1 - end)) {
            Some(&next) if !visited[next.0] => at = next,
            _ => return chain,
        }
    }
}

/// North to south, or west to east when the ends lie further apart east–west.
fn oriented(mut c: Chain) -> Chain {
    let (a, b) = (c.nodes[0], *c.nodes.last().expect("a chain has nodes"));
    let north = b.lat - a.lat;
    let east = (b.lon - a.lon) * a.lat.to_radians().cos();
    let reverse = if north.abs() >= east.abs() {
        north > 0.0
    } else {
        east < 0.0
    };
    if reverse {
        c.nodes.reverse();
        c.segment_way.reverse();
    }
    c
}

/// The ids of the ways a chain runs over, in order, each once.
pub fn way_ids(chain: &Chain, ways: &[OsmWay]) -> Vec<i64> {
    let mut seen = HashSet::new();
    chain
        .segment_way
        .iter()
        .map(|&w| ways[w].id)
        .filter(|id| seen.insert(*id))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A way through `points` (lon, lat) with node ids from `ids`.
    fn way(id: i64, ids: &[i64], points: &[(f64, f64)]) -> OsmWay {
        OsmWay {
            id,
            tags: Default::default(),
            nodes: ids
                .iter()
                .zip(points)
                .map(|(&id, &(lon, lat))| OsmNode { id, lat, lon })
                .collect(),
        }
    }

    /// Two ways in line make one chain; a siding leaving the middle of the
    /// first at 5° (a switch) is its own chain; it does not break the main one.
    #[test]
    fn through_switches_the_straight_track_continues() {
        let main1 = way(1, &[1, 2, 3], &[(9.0, 47.0), (9.01, 47.0), (9.02, 47.0)]);
        let main2 = way(2, &[3, 4], &[(9.02, 47.0), (9.03, 47.0)]);
        let t = 5f64.to_radians().tan() * 0.01 * 47f64.to_radians().cos();
        let siding = way(3, &[2, 5], &[(9.01, 47.0), (9.02, 47.0 + t)]);
        let got = chains(&[main1, main2, siding]);
        assert_eq!(got.len(), 2);
        let ids: Vec<i64> = got[0].nodes.iter().map(|n| n.id).collect();
        assert_eq!(ids, [1, 2, 3, 4], "west to east, through the switch");
        assert_eq!(got[0].segment_way, [0, 0, 1]);
        assert_eq!(got[1].nodes.len(), 2);
    }

    /// Ways at right angles meeting at a node are not one chain.
    #[test]
    fn a_sharp_turn_ends_the_chain() {
        let a = way(1, &[1, 2], &[(9.0, 47.0), (9.01, 47.0)]);
        let b = way(2, &[2, 3], &[(9.01, 47.0), (9.01, 47.01)]);
        assert_eq!(chains(&[a, b]).len(), 2);
        assert!((turn_deg(0.0, std::f64::consts::PI) - 0.0).abs() < 1e-12);
        assert!((turn_deg(0.0, std::f64::consts::FRAC_PI_2) - 90.0).abs() < 1e-12);
    }

    /// A closed loop (24 nodes on a circle, two ways) is one chain, opened
    /// at its first way's first node and closed again there.
    #[test]
    fn a_loop_is_one_chain() {
        let p = |i: i64| {
            let a = (i as f64) * std::f64::consts::TAU / 24.0;
            (9.0 + 0.01 * a.cos(), 47.0 + 0.01 * a.sin())
        };
        let ids_a: Vec<i64> = (0..=12).collect();
        let ids_b: Vec<i64> = (12..=24).map(|i| i % 24).collect();
        let pa: Vec<_> = (0..=12).map(p).collect();
        let pb: Vec<_> = (12..=24).map(p).collect();
        let got = chains(&[way(1, &ids_a, &pa), way(2, &ids_b, &pb)]);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].nodes.len(), 25);
        assert_eq!(got[0].nodes[0].id, got[0].nodes[24].id);
    }
}
