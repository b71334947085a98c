//! Chains cut into the sections of a line document (`ops::line`).
//!
//! - A section ends where the structure, the line speed or the gauge
//!   changes (the way tags that the document keeps per section), and after
//!   at most `max_section_m` (a point is put on the segment where that
//!   length is reached, at OpenStreetMap's 7 decimals).
//! - km run along each chain from 0 (the first chain) and, for each further
//!   chain, from the next whole km after the previous one ends: the chains
//!   are not one route, and their km are only an order.
//! - Section ids are `LINE-CHAIN-NNN` (`fk-1-007`), names say the way's
//!   `name` (else `ref`), the structure and the km.
//! - Each section's curve is one piece over its whole length with its
//!   tightest fitted radius (`curvature`); the cant follows
//!   [`estimated_cant_m`]. Bridges and embankments get an assumed height.
//! - Every value that the tags do not give is listed in the section's
//!   `provenance.derived` (`ops::line_provenance`).

use crate::import::osm::chain::{Chain, distance_m};
use crate::import::osm::curvature::{
    STRAIGHT_ABOVE_M, WINDOW_M, cant_limits_m, estimated_cant_m, radii,
};
use crate::import::osm::tags::{self, Gauge, Speed};
use crate::import::osm::{ATTRIBUTION, OsmNode, OsmWay};
use crate::ops::line::FeatureTag;
use crate::ops::line::{CurvePiece, Section, SectionProperties, StructureSpec};
use crate::ops::line_geometry::{LineString, LineStringTag};
use crate::ops::line_provenance::{Basis, DerivedValue, Provenance};
use crate::physics::coefficients::Structure;
use crate::physics::plausible::CURVE_RADIUS_M;

/// Assumed height of a bridge, m (OpenStreetMap gives none; recorded, not
/// used by the shipped coefficient sets).
pub const BRIDGE_HEIGHT_M: f64 = 10.0;
/// Assumed height of an embankment, m: the "about 5 m" of the embankment
/// coefficient set (`reference-data.md` §3).
pub const EMBANKMENT_HEIGHT_M: f64 = 5.0;

/// What the import needs besides the ways.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionOptions {
    pub line_id: String,
    pub max_section_m: f64,
    /// The line speed where `maxspeed` gives none (recorded as assumed).
    pub default_speed_kmh: Option<f64>,
    /// The gauge where `gauge` gives none (recorded as assumed).
    pub default_gauge_mm: Option<u32>,
    pub rolling_stock: Vec<String>,
    /// The source as `provenance.source` names it (file, date, licence).
    pub source: String,
}

/// Why the ways cannot become sections.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SectionError {
    #[error("way {way}: {what}; give --default-speed-kmh")]
    NoSpeed { way: i64, what: String },
    #[error("way {way}: {what}; give --default-gauge-mm")]
    NoGauge { way: i64, what: String },
}

/// What the document keeps per section, from one way's tags.
#[derive(Debug, Clone, PartialEq)]
struct Attributes {
    structure: Structure,
    speed_kmh: f64,
    gauge_mm: u32,
    /// The assumed values, with their rules.
    assumed: Vec<DerivedValue>,
}

fn assumed(pointer: &str, rule: String) -> DerivedValue {
    DerivedValue {
        pointer: pointer.into(),
        basis: Basis::Assumed,
        rule,
    }
}

fn attributes(way: &OsmWay, o: &SectionOptions) -> Result<Attributes, SectionError> {
    let mut out = Vec::new();
    let speed_kmh = match tags::speed(way) {
        Speed::Kmh(v) => v,
        Speed::Unknown(tag) => {
            let what = match &tag {
                Some(t) => format!("maxspeed={t} is no speed"),
                None => "no maxspeed tag".to_string(),
            };
            let Some(v) = o.default_speed_kmh else {
                return Err(SectionError::NoSpeed { way: way.id, what });
            };
            out.push(assumed(
                "/line_speed_kmh",
                format!("{what}: the default {v} km/h"),
            ));
            v
        }
    };
    let gauge_mm = match tags::gauge(way) {
        Gauge::Mm(g) => g,
        Gauge::First { mm, tag } => {
            out.push(assumed(
                "/gauge_mm",
                format!("gauge={tag}: the first, {mm} mm (a type of another gauge is refused)"),
            ));
            mm
        }
        Gauge::Unknown(tag) => {
            let what = match &tag {
                Some(t) => format!("gauge={t} is no gauge in mm"),
                None => "no gauge tag".to_string(),
            };
            let Some(g) = o.default_gauge_mm else {
                return Err(SectionError::NoGauge { way: way.id, what });
            };
            out.push(assumed("/gauge_mm", format!("{what}: the default {g} mm")));
            g
        }
    };
    let structure = tags::structure(way);
    match structure {
        Structure::Bridge => out.push(assumed(
            "/structure/height_m",
            format!("OpenStreetMap gives no height: {BRIDGE_HEIGHT_M} m assumed for a bridge"),
        )),
        Structure::Embankment => out.push(assumed(
            "/structure/height_m",
            format!(
                "OpenStreetMap gives no height: {EMBANKMENT_HEIGHT_M} m assumed for an embankment"
            ),
        )),
        _ => {}
    }
    Ok(Attributes {
        structure,
        speed_kmh,
        gauge_mm,
        assumed: out,
    })
}

/// A section being built along a chain.
struct Piece {
    attributes: Attributes,
    points: Vec<[f64; 2]>,
    /// Chain node indices whose radius counts for the piece (first, last).
    nodes: (usize, usize),
    length_m: f64,
    /// Indices of the ways its segments belong to.
    ways: Vec<usize>,
}

/// A point of OpenStreetMap precision (7 decimals, about 1 cm).
fn osm_precision(v: f64) -> f64 {
    (v * 1e7).round() / 1e7
}

/// The pieces of one chain: cut where the attributes change and after
/// `max_m`.
fn pieces(chain: &Chain, attrs: &[Attributes], max_m: f64) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::new();
    let lon_lat = |n: &OsmNode| [n.lon, n.lat];
    for (i, w) in chain.nodes.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let way = chain.segment_way[i];
        let attr = &attrs[way];
        let new = out.last().is_none_or(|p| p.attributes != *attr);
        if new {
            out.push(Piece {
                attributes: attr.clone(),
                points: vec![lon_lat(&a)],
                nodes: (i, i),
                length_m: 0.0,
                ways: Vec::new(),
            });
        }
        let mut from = lon_lat(&a);
        let mut left = distance_m(&a, &b);
        loop {
            let p = out.last_mut().expect("a piece was pushed");
            if !p.ways.contains(&way) {
                p.ways.push(way);
            }
            p.nodes.1 = i + 1;
            if p.length_m + left <= max_m {
                p.points.push(lon_lat(&b));
                p.length_m += left;
                break;
            }
            let t = (max_m - p.length_m) / left;
            let cut = [
                osm_precision(from[0] + t * (b.lon - from[0])),
                osm_precision(from[1] + t * (b.lat - from[1])),
            ];
            p.points.push(cut);
            left -= max_m - p.length_m;
            p.length_m = max_m;
            from = cut;
            out.push(Piece {
                attributes: attr.clone(),
                points: vec![cut],
                nodes: (i, i + 1),
                length_m: 0.0,
                ways: vec![way],
            });
        }
    }
    out
}

/// The sections of every chain, in km order (chains in the order given).
pub fn sections(
    chains: &[Chain],
    ways: &[OsmWay],
    o: &SectionOptions,
) -> Result<Vec<Section>, SectionError> {
    let attrs: Vec<Attributes> = ways
        .iter()
        .map(|w| attributes(w, o))
        .collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    let mut km = 0.0_f64;
    for (c, chain) in chains.iter().enumerate() {
        if c > 0 {
            km = km.floor() + 1.0;
        }
        let lon_lat: Vec<[f64; 2]> = chain.nodes.iter().map(|n| [n.lon, n.lat]).collect();
        let radius = radii(&lon_lat);
        for (s, piece) in pieces(chain, &attrs, o.max_section_m)
            .into_iter()
            .enumerate()
        {
            let id = format!("{}-{}-{:03}", o.line_id, c + 1, s + 1);
            let section = section(id, piece, &radius, km, ways, o);
            km = section.properties.km_end;
            out.push(section);
        }
    }
    Ok(out)
}

/// km rounded to the millimetre, so that a section's end and the next one's
/// start are the same number.
fn km_round(km: f64) -> f64 {
    (km * 1e6).round() / 1e6
}

/// One section from its piece.
fn section(
    id: String,
    piece: Piece,
    radius: &[Option<f64>],
    km_start: f64,
    ways: &[OsmWay],
    o: &SectionOptions,
) -> Section {
    let a = &piece.attributes;
    let geometry = LineString {
        kind: LineStringTag::LineString,
        coordinates: piece.points,
        altitudes_m: Vec::new(),
    };
    let km_end = km_round(km_start + geometry.length_m() / 1000.0);
    let first = &ways[piece.ways[0]];
    let label = first
        .tag("name")
        .or(first.tag("ref"))
        .map_or_else(|| format!("way {}", first.id), str::to_string);
    let (curves, curve_rule) = curve(radius, piece.nodes, a);
    let mut derived = vec![DerivedValue {
        pointer: "/curves".into(),
        basis: Basis::Estimated,
        rule: curve_rule,
    }];
    derived.extend(a.assumed.iter().cloned());
    Section {
        kind: FeatureTag::Feature,
        id,
        geometry,
        properties: SectionProperties {
            name: format!("{label}: {}, km {km_start:.3}–{km_end:.3}", a.structure),
            km_start,
            km_end,
            line_speed_kmh: a.speed_kmh,
            structure: StructureSpec {
                kind: a.structure,
                height_m: match a.structure {
                    Structure::Bridge => Some(BRIDGE_HEIGHT_M),
                    Structure::Embankment => Some(EMBANKMENT_HEIGHT_M),
                    _ => None,
                },
            },
            windbreak: false,
            curves,
            rolling_stock: o.rolling_stock.clone(),
            gauge_mm: Some(a.gauge_mm),
            provenance: Some(Provenance {
                source: o.source.clone(),
                source_ids: piece
                    .ways
                    .iter()
                    .map(|&w| format!("way/{}", ways[w].id))
                    .collect(),
                derived,
            }),
        },
    }
}

/// The section's curve piece (its tightest fitted radius over the chain
/// nodes `nodes`, over its whole length) and the rule that gave it.
fn curve(
    radius: &[Option<f64>],
    nodes: (usize, usize),
    a: &Attributes,
) -> (Vec<CurvePiece>, String) {
    let (max_cant, deficiency) = cant_limits_m(a.gauge_mm);
    let fit = format!(
        "circle fit over {WINDOW_M} m of the mapped geometry at each node (straight above {STRAIGHT_ABOVE_M} m)"
    );
    let tightest = radius[nodes.0..=nodes.1]
        .iter()
        .flatten()
        .copied()
        .min_by(|x, y| x.abs().total_cmp(&y.abs()));
    let Some(r) = tightest else {
        return (Vec::new(), format!("{fit}: straight"));
    };
    let min = CURVE_RADIUS_M.min;
    let (r, floor) = if r.abs() < min {
        (
            min.copysign(r),
            format!(
                " (fitted {:.0} m, tighter than the {min} m the document admits)",
                r.abs()
            ),
        )
    } else {
        (r, String::new())
    };
    let r = r.round();
    let cant = (estimated_cant_m(r, a.speed_kmh, a.gauge_mm) * 1000.0).round() / 1000.0;
    let rule = format!(
        "{fit}: the tightest, {r} m{floor}, over the whole section; cant = equilibrium cant at {} km/h less {deficiency:.3} m cant deficiency, within [0, {max_cant:.3}] m",
        a.speed_kmh
    );
    (
        vec![CurvePiece {
            km_start: None,
            km_end: None,
            radius_m: r,
            cant_m: cant,
        }],
        rule,
    )
}

/// The `provenance.source` of a section from file `name`.
pub fn source(name: &str) -> String {
    format!("OpenStreetMap ({ATTRIBUTION}): {name}")
}
