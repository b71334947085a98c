//! A section's geometry: a GeoJSON LineString (RFC 7946 §3.1.4) in WGS84,
//! its checks and its length.
//!
//! - A position is `[lon, lat]` or `[lon, lat, altitude]` degrees and metres
//!   (RFC 7946 §3.1.1); the altitude is kept as sent (the stored canonical
//!   body has it) and used by no rule. More than three numbers is refused at
//!   the position.
//! - The line must be *simple*: no two segments meet except consecutive ones
//!   at their shared position, and consecutive ones do not fold back over
//!   each other. Crossing, touching and overlapping are refused, and so is a
//!   closed line (a section is a stretch of track, not a loop). Consecutive
//!   duplicate positions are allowed (a survey or GPS trace repeats points)
//!   and ignored by the geometric checks; at least two distinct positions
//!   are needed. The predicates are `robust::orient2d` (Shewchuk's adaptive
//!   exact orientation) on the positions in degrees: RFC 7946 §3.1.1 draws
//!   a segment as a straight line in that coordinate space, and simplicity
//!   is kept by any affine map of it (a local metric plane would bend
//!   parallels and lose the exact collinearity of a fold-back sent along
//!   one). No section crosses the antimeridian.
//! - The length is the sum of the segments' lengths, each measured in the
//!   east-north plane at its own first end: the planar error of a segment of
//!   length d is of order d³/R² (`ops::geo`), a few metres at 100 km.

use crate::ops::geo::{LatLon, LocalFrame};
use crate::physics::coefficients::FieldError;
use robust::{Coord, orient2d};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use utoipa::ToSchema;

/// `"LineString"`: the GeoJSON type tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum LineStringTag {
    LineString,
}

/// A GeoJSON LineString in WGS84, positions as `[lon, lat]` degrees or
/// `[lon, lat, altitude_m]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(from = "WireLineString", into = "WireLineString")]
#[serde(deny_unknown_fields)]
pub struct LineString {
    #[serde(rename = "type")]
    pub kind: LineStringTag,
    /// Positions `[lon, lat]` (degrees), optionally with a third number, the
    /// altitude in metres (RFC 7946 §3.1.1), kept as sent.
    #[schema(schema_with = positions_schema)]
    pub coordinates: Vec<[f64; 2]>,
    /// The altitude of each position that has one (by index; missing or
    /// `None`: the position was sent as `[lon, lat]`).
    #[serde(skip)]
    pub altitudes_m: Vec<Option<f64>>,
}

/// The schema of `coordinates`: at least two positions, each `[lon, lat]`
/// or `[lon, lat, altitude_m]` with lon in [-180, 180] and lat in [-90, 90]
/// degrees (what [`LineString::validate`] and the wire format admit; that two
/// of them differ and that the line does not cross itself, no schema says).
fn positions_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::schema_literal(serde_json::json!({
        "type": "array",
        "minItems": 2,
        "description": "Positions `[lon, lat]` (degrees), optionally with a third number, the altitude in metres (RFC 7946 §3.1.1), kept as sent; at least two distinct, the line not crossing itself.",
        "items": {
            "type": "array",
            "minItems": 2,
            "maxItems": 3,
            "prefixItems": [
                {"type": "number", "minimum": -180.0, "maximum": 180.0},
                {"type": "number", "minimum": -90.0, "maximum": 90.0},
                {"type": "number"},
            ],
            "items": false,
        },
    }))
}

/// The LineString as it is on the wire.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct WireLineString {
    #[serde(rename = "type")]
    kind: LineStringTag,
    coordinates: Vec<Position>,
}

/// One GeoJSON position: two or three numbers.
#[derive(Clone, Copy)]
struct Position {
    lon_lat: [f64; 2],
    altitude_m: Option<f64>,
}

impl From<WireLineString> for LineString {
    fn from(w: WireLineString) -> Self {
        let altitudes_m = if w.coordinates.iter().any(|p| p.altitude_m.is_some()) {
            w.coordinates.iter().map(|p| p.altitude_m).collect()
        } else {
            Vec::new()
        };
        LineString {
            kind: w.kind,
            coordinates: w.coordinates.iter().map(|p| p.lon_lat).collect(),
            altitudes_m,
        }
    }
}

impl From<LineString> for WireLineString {
    fn from(l: LineString) -> Self {
        let coordinates = l
            .coordinates
            .iter()
            .enumerate()
            .map(|(i, &lon_lat)| Position {
                lon_lat,
                altitude_m: l.altitudes_m.get(i).copied().flatten(),
            })
            .collect();
        WireLineString {
            kind: l.kind,
            coordinates,
        }
    }
}

impl Serialize for Position {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let [lon, lat] = self.lon_lat;
        match self.altitude_m {
            Some(alt) => [lon, lat, alt].serialize(s),
            None => [lon, lat].serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Position {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(PositionVisitor)
    }
}

struct PositionVisitor;

impl<'de> serde::de::Visitor<'de> for PositionVisitor {
    type Value = Position;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a position [lon, lat] or [lon, lat, altitude_m] (RFC 7946 §3.1.1)")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Position, A::Error> {
        use serde::de::Error;
        let lon = seq
            .next_element()?
            .ok_or_else(|| A::Error::invalid_length(0, &self))?;
        let lat = seq
            .next_element()?
            .ok_or_else(|| A::Error::invalid_length(1, &self))?;
        let altitude_m = seq.next_element()?;
        if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
            return Err(A::Error::invalid_length(4, &self));
        }
        Ok(Position {
            lon_lat: [lon, lat],
            altitude_m,
        })
    }
}

impl LineString {
    /// Every problem with the geometry, each with its pointer.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errors = Vec::new();
        for (i, [lon, lat]) in self.coordinates.iter().enumerate() {
            if !(lon.is_finite() && (-180.0..=180.0).contains(lon)) {
                errors.push(FieldError::new(
                    format!("/coordinates/{i}/0"),
                    "longitude must be in [-180, 180]",
                ));
            }
            if !(lat.is_finite() && (-90.0..=90.0).contains(lat)) {
                errors.push(FieldError::new(
                    format!("/coordinates/{i}/1"),
                    "latitude must be in [-90, 90]",
                ));
            }
        }
        for (i, alt) in self.altitudes_m.iter().enumerate() {
            if alt.is_some_and(|a| !a.is_finite()) {
                errors.push(FieldError::new(
                    format!("/coordinates/{i}/2"),
                    "altitude must be a finite number of metres",
                ));
            }
        }
        let distinct: BTreeSet<_> = self
            .coordinates
            .iter()
            .map(|[a, b]| (a.to_bits(), b.to_bits()))
            .collect();
        if distinct.len() < 2 {
            errors.push(FieldError::new(
                "/coordinates",
                "a LineString needs at least two distinct positions",
            ));
        }
        if errors.is_empty() {
            errors.extend(self.simplicity_error());
        }
        errors
    }

    /// The positions without consecutive duplicates, each with its index
    /// in `coordinates`.
    fn distinct_vertices(&self) -> Vec<(usize, Coord<f64>)> {
        let mut out: Vec<(usize, Coord<f64>)> = Vec::new();
        for (i, &[x, y]) in self.coordinates.iter().enumerate() {
            if i == 0 || self.coordinates[i - 1] != [x, y] {
                out.push((i, Coord { x, y }));
            }
        }
        out
    }

    /// The first place where the line is not simple, if any.
    fn simplicity_error(&self) -> Option<FieldError> {
        let v = self.distinct_vertices();
        let segments = v.len().saturating_sub(1);
        for j in 1..segments {
            for i in 0..j {
                let (a, b) = (v[i].1, v[i + 1].1);
                let (c, d) = (v[j].1, v[j + 1].1);
                let meet = if i + 1 == j {
                    folds_back(a, b, d)
                } else {
                    segments_meet(a, b, c, d)
                };
                if meet {
                    return Some(FieldError::new(
                        format!("/coordinates/{}", v[j].0),
                        format!(
                            "the LineString is not simple: the segment from position {} meets the one from position {} (crossing, touching, overlapping or closing on itself)",
                            v[j].0, v[i].0
                        ),
                    ));
                }
            }
        }
        None
    }

    /// The length along the positions, m (see the module doc).
    pub fn length_m(&self) -> f64 {
        self.coordinates
            .windows(2)
            .map(|w| {
                let frame = LocalFrame::new(LatLon {
                    lat_deg: w[0][1],
                    lon_deg: w[0][0],
                });
                let p = frame.project_lon_lat(w);
                p[0].dist(p[1])
            })
            .sum()
    }
}

type P = Coord<f64>;

/// Orientation of `c` relative to the directed line `a`→`b`: its sign, exact.
fn orient(a: P, b: P, c: P) -> f64 {
    orient2d(a, b, c)
}

/// Whether `p`, collinear with `a`–`b`, lies within their bounding box.
fn on_segment(a: P, b: P, p: P) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether the closed segments `a`–`b` and `c`–`d` have a point in common
/// (crossing, touching at an end, or overlapping).
fn segments_meet(a: P, b: P, c: P, d: P) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on_segment(a, b, c))
        || (o2 == 0.0 && on_segment(a, b, d))
        || (o3 == 0.0 && on_segment(c, d, a))
        || (o4 == 0.0 && on_segment(c, d, b))
}

/// Whether consecutive segments `a`–`b` and `b`–`d` overlap: `d` turns back
/// along the line through `a` and `b`.
fn folds_back(a: P, b: P, d: P) -> bool {
    let back = (a.x - b.x) * (d.x - b.x) + (a.y - b.y) * (d.y - b.y);
    orient(a, b, d) == 0.0 && back > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(coordinates: serde_json::Value) -> LineString {
        serde_json::from_value(
            serde_json::json!({"type": "LineString", "coordinates": coordinates}),
        )
        .unwrap()
    }

    fn pointers(l: &LineString) -> Vec<String> {
        l.validate().into_iter().map(|e| e.pointer).collect()
    }

    /// RFC 7946 §3.1.1: an altitude is a third element; it is kept as sent.
    #[test]
    fn altitude_is_accepted_and_kept() {
        let sent = serde_json::json!({"type": "LineString",
            "coordinates": [[140.5, 38.0, 12.0], [140.51, 38.0], [140.52, 38.01, -3.5]]});
        let l: LineString = serde_json::from_value(sent.clone()).unwrap();
        assert!(l.validate().is_empty());
        assert_eq!(l.coordinates[0], [140.5, 38.0]);
        assert_eq!(serde_json::to_value(&l).unwrap(), sent);
        let plain = line(serde_json::json!([[140.5, 38.0], [140.51, 38.0]]));
        assert!(plain.altitudes_m.is_empty());
        let mut bad = l.clone();
        bad.altitudes_m[2] = Some(f64::INFINITY);
        assert_eq!(pointers(&bad), ["/coordinates/2/2"]);
    }

    #[test]
    fn more_than_three_or_fewer_than_two_numbers_are_refused() {
        for c in [
            serde_json::json!([[140.5, 38.0, 12.0, 1.0], [140.51, 38.0]]),
            serde_json::json!([[140.5], [140.51, 38.0]]),
        ] {
            let r: Result<LineString, _> =
                serde_json::from_value(serde_json::json!({"type": "LineString", "coordinates": c}));
            assert!(r.is_err());
        }
    }

    /// Simple lines, and each way of not being one (the positions are
    /// ~100 m apart near 38° N, so the shapes are the planar ones drawn).
    #[test]
    fn simplicity() {
        let ok = [
            serde_json::json!([[140.0, 38.0], [140.001, 38.0]]),
            serde_json::json!([
                [140.0, 38.0],
                [140.001, 38.0],
                [140.001, 38.001],
                [140.0, 38.001]
            ]),
            // a consecutive duplicate is ignored
            serde_json::json!([
                [140.0, 38.0],
                [140.001, 38.0],
                [140.001, 38.0],
                [140.002, 38.0]
            ]),
        ];
        for c in ok {
            assert!(pointers(&line(c.clone())).is_empty(), "{c}");
        }
        for (c, pointer) in [
            // a bow tie: the third segment crosses the first
            (
                serde_json::json!([
                    [140.0, 38.0],
                    [140.002, 38.002],
                    [140.002, 38.0],
                    [140.0, 38.002]
                ]),
                "/coordinates/2",
            ),
            // closed on itself
            (
                serde_json::json!([
                    [140.0, 38.0],
                    [140.001, 38.0],
                    [140.001, 38.001],
                    [140.0, 38.0]
                ]),
                "/coordinates/2",
            ),
            // the last position touches the first segment's interior
            (
                serde_json::json!([
                    [140.0, 38.0],
                    [140.002, 38.0],
                    [140.002, 38.001],
                    [140.001, 38.0]
                ]),
                "/coordinates/2",
            ),
            // folding back over the previous segment
            (
                serde_json::json!([[140.0, 38.0], [140.002, 38.0], [140.001, 38.0]]),
                "/coordinates/1",
            ),
            // overlapping a non-adjacent segment
            (
                serde_json::json!([
                    [140.0, 38.0],
                    [140.002, 38.0],
                    [140.002, 38.001],
                    [140.003, 38.001],
                    [140.003, 38.0],
                    [140.001, 38.0]
                ]),
                "/coordinates/4",
            ),
            // only one distinct position
            (
                serde_json::json!([[140.0, 38.0], [140.0, 38.0]]),
                "/coordinates",
            ),
        ] {
            assert_eq!(pointers(&line(c.clone())), [pointer], "{c}");
        }
    }

    /// One degree of latitude at 38° N is 111.0 km on WGS84 (meridian arc,
    /// M(φ) = a(1−e²)/(1−e² sin²φ)^{3/2} = 6 360 888 m at 38°: 111.02 km/°).
    #[test]
    fn length_of_a_meridian_degree() {
        let l = line(serde_json::json!([
            [140.0, 37.5],
            [140.0, 38.0],
            [140.0, 38.5]
        ]));
        assert!((l.length_m() - 111_020.0).abs() < 50.0, "{}", l.length_m());
    }
}
