//! Lines and their sections (`operations.md` §1), as the API accepts them:
//! a line is a GeoJSON FeatureCollection whose features are its sections.
//!
//! ```json
//! {"type": "FeatureCollection", "name": "Coastal line",
//!  "features": [{"type": "Feature", "id": "CL-01",
//!                "geometry": {"type": "LineString", "coordinates": [[139.80, 38.90], [139.81, 38.91]]},
//!                "properties": {"name": "A – B", "km_start": 0.0, "km_end": 1.4, "line_speed_kmh": 120,
//!                               "structure": {"kind": "bridge", "height_m": 12},
//!                               "windbreak": false,
//!                               "curves": [{"km_start": 0.2, "km_end": 0.9, "radius_m": 400, "cant_m": 0.105}],
//!                               "rolling_stock": ["commuter-lead-car"]}}]}
//! ```
//!
//! Validation looks at the document as a whole and reports every problem
//! with its JSON pointer.

pub use crate::ops::line_geometry::{LineString, LineStringTag};
use crate::ops::line_provenance::{Provenance, gauge_error};
use crate::physics::coefficients::{FieldError, Structure};
use crate::physics::plausible::{CANT_M, CURVE_RADIUS_M, KM, LINE_SPEED_KMH, STRUCTURE_HEIGHT_M};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use utoipa::ToSchema;

/// `"FeatureCollection"` / `"Feature"`: GeoJSON type tags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum FeatureCollectionTag {
    FeatureCollection,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum FeatureTag {
    Feature,
}

/// A line: its name and its sections in km order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Line {
    #[serde(rename = "type")]
    pub kind: FeatureCollectionTag,
    /// Not blank.
    #[schema(
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub name: String,
    /// True for demonstration data that describes no real line.
    #[serde(default)]
    pub fictional: bool,
    /// At least one section.
    #[schema(min_items = 1)]
    pub features: Vec<Section>,
}

/// A section: the unit of train operation control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Section {
    #[serde(rename = "type")]
    pub kind: FeatureTag,
    /// Stable id given by the operator, unique over the network.
    #[schema(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub id: String,
    pub geometry: LineString,
    pub properties: SectionProperties,
}

/// The attributes of a section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SectionProperties {
    /// Not blank.
    #[schema(
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub name: String,
    #[schema(minimum = 0.0, maximum = 10000.0)]
    pub km_start: f64,
    /// Greater than `km_start`.
    #[schema(minimum = 0.0, maximum = 10000.0)]
    pub km_end: f64,
    /// Highest permitted speed on the section.
    #[schema(minimum = 1.0, maximum = 400.0)]
    pub line_speed_kmh: f64,
    pub structure: StructureSpec,
    /// A windbreak fence shelters the section (recorded; the shipped
    /// coefficient sets do not model it, so it does not relax a decision).
    #[serde(default)]
    pub windbreak: bool,
    /// Curved pieces; the rest of the section is straight. A piece without
    /// a km range covers the whole section.
    #[serde(default)]
    pub curves: Vec<CurvePiece>,
    /// Ids of the rolling stock types that run on the section, each once.
    #[schema(schema_with = rolling_stock_ids_schema)]
    pub rolling_stock: Vec<String>,
    /// Track gauge, mm. When stated, a rolling stock type of another gauge
    /// (or of no stated gauge) is STOP on the section, never evaluated as if
    /// it fitted.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::physics::input::integral_option"
    )]
    #[schema(minimum = 300, maximum = 1800)]
    pub gauge_mm: Option<u32>,
    /// Where the values come from when they were derived, not surveyed;
    /// absent for surveyed data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// The structure the track is on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StructureSpec {
    #[schema(example = "bridge")]
    pub kind: Structure,
    /// Height of an embankment or bridge above the surroundings (required for them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 400.0)]
    pub height_m: Option<f64>,
}

/// A curve with cant over a km range of a section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CurvePiece {
    /// Within the section's km range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 10000.0)]
    pub km_start: Option<f64>,
    /// Within the section's km range, greater than `km_start`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 10000.0)]
    pub km_end: Option<f64>,
    /// Signed radius: positive = curve to the left in the km direction;
    /// 50 m ≤ |R| ≤ 100 km.
    #[schema(schema_with = curve_radius_schema)]
    pub radius_m: f64,
    /// Cant (superelevation of the outer rail).
    #[schema(minimum = 0.0, maximum = 0.25)]
    pub cant_m: f64,
}

/// The schema of a section's `rolling_stock`: ids (the grammar of
/// [`valid_id`]), none listed twice.
fn rolling_stock_ids_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::schema_literal(serde_json::json!({
        "type": "array",
        "uniqueItems": true,
        "items": {"type": "string", "pattern": crate::ids::ID_PATTERN},
    }))
}

/// The schema of a curve's signed `radius_m`: |R| within [`CURVE_RADIUS_M`].
fn curve_radius_schema() -> utoipa::openapi::Schema {
    let (min, max) = (CURVE_RADIUS_M.min, CURVE_RADIUS_M.max);
    crate::physics::plausible::schema_literal(serde_json::json!({
        "description": "Signed radius: positive = curve to the left in the km direction; 50 m ≤ |R| ≤ 100 km.",
        "oneOf": [
            {"type": "number", "format": "double", "minimum": min, "maximum": max},
            {"type": "number", "format": "double", "minimum": -max, "maximum": -min},
        ],
    }))
}

impl Line {
    /// Validate the whole line; every problem is reported with its pointer.
    /// Whether the rolling stock ids exist is checked by the store.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut errors = Vec::new();
        if self.name.trim().is_empty() {
            errors.push(FieldError::new("/name", "must not be empty"));
        }
        if self.features.is_empty() {
            errors.push(FieldError::new(
                "/features",
                "a line needs at least one section",
            ));
        }
        let mut ids = BTreeSet::new();
        for (i, section) in self.features.iter().enumerate() {
            let at = format!("/features/{i}");
            if !ids.insert(section.id.as_str()) {
                errors.push(FieldError::new(
                    format!("{at}/id"),
                    "duplicate section id in this line",
                ));
            }
            errors.extend(section.validate().into_iter().map(|e| e.under(&at)));
        }
        self.validate_km_order(&mut errors);
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// Sections follow each other in km order without overlapping.
    fn validate_km_order(&self, errors: &mut Vec<FieldError>) {
        for (i, w) in self.features.windows(2).enumerate() {
            let (a, b) = (&w[0].properties, &w[1].properties);
            if b.km_start < a.km_end - 1e-9 {
                errors.push(FieldError::new(
                    format!("/features/{}/properties/km_start", i + 1),
                    format!(
                        "sections must be in km order without overlap: starts at {} km, before the previous section ends ({} km)",
                        b.km_start, a.km_end
                    ),
                ));
            }
        }
    }
}

impl Section {
    fn validate(&self) -> Vec<FieldError> {
        let mut errors = Vec::new();
        if !valid_id(&self.id) {
            errors.push(FieldError::new("/id", ID_RULE));
        }
        errors.extend(
            self.geometry
                .validate()
                .into_iter()
                .map(|e| e.under("/geometry")),
        );
        errors.extend(
            self.properties
                .validate()
                .into_iter()
                .map(|e| e.under("/properties")),
        );
        if errors.is_empty() {
            errors.extend(self.km_length_error());
        }
        errors
    }

    /// The km range must agree with the geometry's length within
    /// [`KM_LENGTH_TOLERANCE`] (checked once both are otherwise valid).
    fn km_length_error(&self) -> Option<FieldError> {
        let p = &self.properties;
        let km_span = (p.km_end - p.km_start).abs();
        let length_km = self.geometry.length_m() / 1000.0;
        let allowed = KM_LENGTH_TOLERANCE.allowed_km(km_span);
        ((km_span - length_km).abs() > allowed).then(|| {
            FieldError::new(
                "/properties/km_end",
                format!(
                    "the km range ({km_span:.3} km) contradicts the geometry, which is {length_km:.3} km long (allowed difference {allowed:.3} km: {} % of the range + {} km)",
                    KM_LENGTH_TOLERANCE.relative * 100.0,
                    KM_LENGTH_TOLERANCE.absolute_km
                ),
            )
        })
    }
}

/// How far a section's chainage (km_end − km_start) may differ from the
/// length of its geometry.
pub struct KmLengthTolerance {
    /// Share of the km range.
    pub relative: f64,
    /// Plus this much, km.
    pub absolute_km: f64,
}

impl KmLengthTolerance {
    /// The difference allowed for a km range of `km_span`.
    pub fn allowed_km(&self, km_span: f64) -> f64 {
        self.relative * km_span + self.absolute_km
    }
}

/// 10 % + 0.2 km. Chainage is not the true length: re-alignments leave
/// "long" or "short" km posts (a few hundred metres are common), the km is
/// measured along the track while the geometry is a polyline that cuts
/// curves, and km posts are set to whole metres from an old survey. A tenth
/// of the range plus 0.2 km admits all that, and still refuses the unit
/// errors it is here for (0.87 km given for an 87 km section, metres as km).
pub const KM_LENGTH_TOLERANCE: KmLengthTolerance = KmLengthTolerance {
    relative: 0.10,
    absolute_km: 0.2,
};

pub use crate::ids::{ID_RULE, valid_id};

impl SectionProperties {
    fn validate(&self) -> Vec<FieldError> {
        let mut errors = Vec::new();
        if self.name.trim().is_empty() {
            errors.push(FieldError::new("/name", "must not be empty"));
        }
        if !KM.contains(self.km_start) {
            errors.push(FieldError::new("/km_start", KM.message()));
        }
        if !KM.contains(self.km_end) {
            errors.push(FieldError::new("/km_end", KM.message()));
        } else if self.km_end <= self.km_start {
            errors.push(FieldError::new("/km_end", "must be greater than km_start"));
        }
        if !LINE_SPEED_KMH.contains(self.line_speed_kmh) {
            errors.push(FieldError::new("/line_speed_kmh", LINE_SPEED_KMH.message()));
        }
        errors.extend(
            self.structure
                .validate()
                .into_iter()
                .map(|e| e.under("/structure")),
        );
        for (i, c) in self.curves.iter().enumerate() {
            errors.extend(
                c.validate(self.km_start, self.km_end)
                    .into_iter()
                    .map(|e| e.under(&format!("/curves/{i}"))),
            );
        }
        self.validate_curve_overlap(&mut errors);
        errors.extend(gauge_error(self.gauge_mm));
        if let Some(p) = &self.provenance {
            errors.extend(p.validate().into_iter().map(|e| e.under("/provenance")));
        }
        let mut seen = BTreeSet::new();
        for (i, id) in self.rolling_stock.iter().enumerate() {
            if !seen.insert(id) {
                errors.push(FieldError::new(
                    format!("/rolling_stock/{i}"),
                    "listed twice",
                ));
            }
        }
        errors
    }

    fn validate_curve_overlap(&self, errors: &mut Vec<FieldError>) {
        let mut spans: Vec<(f64, f64, usize)> = self
            .curves
            .iter()
            .enumerate()
            .map(|(i, c)| {
                (
                    c.km_start.unwrap_or(self.km_start),
                    c.km_end.unwrap_or(self.km_end),
                    i,
                )
            })
            .collect();
        spans.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in spans.windows(2) {
            if w[1].0 < w[0].1 - 1e-9 {
                errors.push(FieldError::new(
                    format!("/curves/{}", w[1].2),
                    "overlaps another curve piece",
                ));
            }
        }
    }

    /// The curve pieces in force, each as (radius m, cant m); a straight
    /// part of the section, if any, as (∞, 0).
    pub fn curvature_cases(&self) -> Vec<(f64, f64)> {
        let mut cases: Vec<(f64, f64)> =
            self.curves.iter().map(|c| (c.radius_m, c.cant_m)).collect();
        let covered: f64 = self
            .curves
            .iter()
            .map(|c| c.km_end.unwrap_or(self.km_end) - c.km_start.unwrap_or(self.km_start))
            .sum();
        if covered < self.km_end - self.km_start - 1e-9 {
            cases.push((f64::INFINITY, 0.0));
        }
        cases
    }
}

impl StructureSpec {
    fn validate(&self) -> Vec<FieldError> {
        match (self.kind, self.height_m) {
            (_, Some(h)) if !STRUCTURE_HEIGHT_M.contains(h) => {
                vec![FieldError::new("/height_m", STRUCTURE_HEIGHT_M.message())]
            }
            (Structure::Embankment | Structure::Bridge, None) => {
                vec![FieldError::new(
                    "/height_m",
                    "required for an embankment or a bridge",
                )]
            }
            _ => Vec::new(),
        }
    }
}

impl CurvePiece {
    fn validate(&self, km_start: f64, km_end: f64) -> Vec<FieldError> {
        let mut errors = Vec::new();
        if !CURVE_RADIUS_M.contains(self.radius_m.abs()) {
            errors.push(FieldError::new(
                "/radius_m",
                format!(
                    "|R| {} (the sign gives the direction; omit the piece for straight track)",
                    CURVE_RADIUS_M.message()
                ),
            ));
        }
        if !CANT_M.contains(self.cant_m) {
            errors.push(FieldError::new("/cant_m", CANT_M.message()));
        }
        let (a, b) = (
            self.km_start.unwrap_or(km_start),
            self.km_end.unwrap_or(km_end),
        );
        if self
            .km_start
            .is_some_and(|k| !(k.is_finite() && k >= km_start - 1e-9))
        {
            errors.push(FieldError::new(
                "/km_start",
                "must lie within the section's km range",
            ));
        }
        if self
            .km_end
            .is_some_and(|k| !(k.is_finite() && k <= km_end + 1e-9))
        {
            errors.push(FieldError::new(
                "/km_end",
                "must lie within the section's km range",
            ));
        }
        if b <= a {
            errors.push(FieldError::new("/km_end", "must be greater than km_start"));
        }
        errors
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Path-segment ids: plain, and never `.`, `..` or hidden.
    #[test]
    fn ids_are_plain_path_segments() {
        for ok in [
            "coastal",
            "CL-05",
            "commuter-lead-car",
            "a.b",
            "9_x",
            &"x".repeat(64),
        ] {
            assert!(valid_id(ok), "{ok}");
        }
        for bad in [
            "",
            ".",
            "..",
            ".hidden",
            "-x",
            "_x",
            "a/b",
            "a b",
            "ä",
            &"x".repeat(65),
        ] {
            assert!(!valid_id(bad), "{bad:?}");
        }
    }

    fn section(id: &str, km: (f64, f64)) -> Section {
        Section {
            kind: FeatureTag::Feature,
            id: id.into(),
            geometry: LineString {
                kind: LineStringTag::LineString,
                // Northwards, as long as the km range (111.02 km per
                // degree of latitude at 38.9° N).
                coordinates: vec![
                    [139.80, 38.90 + km.0 / 111.02],
                    [139.80, 38.90 + km.1 / 111.02],
                ],
                altitudes_m: vec![],
            },
            properties: SectionProperties {
                name: format!("section {id}"),
                km_start: km.0,
                km_end: km.1,
                line_speed_kmh: 120.0,
                structure: StructureSpec {
                    kind: Structure::Flat,
                    height_m: None,
                },
                windbreak: false,
                curves: vec![],
                rolling_stock: vec!["commuter-lead-car".into()],
                gauge_mm: None,
                provenance: None,
            },
        }
    }

    fn line(sections: Vec<Section>) -> Line {
        Line {
            kind: FeatureCollectionTag::FeatureCollection,
            name: "test".into(),
            fictional: true,
            features: sections,
        }
    }

    fn pointers(l: &Line) -> Vec<String> {
        l.validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.pointer)
            .collect()
    }

    #[test]
    fn a_consistent_line_validates() {
        line(vec![section("A", (0.0, 1.0)), section("B", (1.0, 2.5))])
            .validate()
            .unwrap();
    }

    #[test]
    fn overlapping_km_and_duplicate_ids_are_named() {
        let l = line(vec![section("A", (0.0, 1.0)), section("A", (0.9, 2.0))]);
        let p = pointers(&l);
        assert!(p.contains(&"/features/1/id".to_string()), "{p:?}");
        assert!(
            p.contains(&"/features/1/properties/km_start".to_string()),
            "{p:?}"
        );
    }

    #[test]
    fn bad_geometry_and_values_are_named() {
        let mut s = section("A", (0.0, 1.0));
        s.geometry.coordinates = vec![[200.0, 38.9]];
        s.properties.line_speed_kmh = f64::NAN;
        s.properties.structure = StructureSpec {
            kind: Structure::Bridge,
            height_m: None,
        };
        s.properties.curves = vec![CurvePiece {
            km_start: Some(0.5),
            km_end: Some(2.0),
            radius_m: 10.0,
            cant_m: 0.5,
        }];
        let p = pointers(&line(vec![s]));
        for expected in [
            "/features/0/geometry/coordinates",
            "/features/0/geometry/coordinates/0/0",
            "/features/0/properties/line_speed_kmh",
            "/features/0/properties/structure/height_m",
            "/features/0/properties/curves/0/radius_m",
            "/features/0/properties/curves/0/cant_m",
            "/features/0/properties/curves/0/km_end",
        ] {
            assert!(
                p.contains(&expected.to_string()),
                "{expected} missing from {p:?}"
            );
        }
    }

    /// A km range that contradicts the geometry's length beyond
    /// [`KM_LENGTH_TOLERANCE`] is refused at km_end; within it, accepted.
    #[test]
    fn km_range_must_agree_with_the_geometry() {
        let mut s = section("A", (0.0, 87.0));
        line(vec![s.clone()]).validate().unwrap();
        s.properties.km_end = 0.87;
        assert_eq!(
            pointers(&line(vec![s.clone()])),
            ["/features/0/properties/km_end"]
        );
        // 87 km of geometry: 10 % + 0.2 km allows 78.9 km … 96.9 km of range.
        for (km_end, ok) in [(79.0, true), (95.5, true), (77.0, false), (97.0, false)] {
            s.properties.km_end = km_end;
            assert_eq!(line(vec![s.clone()]).validate().is_ok(), ok, "{km_end}");
        }
    }

    #[test]
    fn curvature_cases_include_the_straight_rest() {
        let mut s = section("A", (0.0, 1.0));
        s.properties.curves = vec![CurvePiece {
            km_start: Some(0.2),
            km_end: Some(0.6),
            radius_m: -400.0,
            cant_m: 0.105,
        }];
        assert_eq!(
            s.properties.curvature_cases(),
            vec![(-400.0, 0.105), (f64::INFINITY, 0.0)]
        );
        s.properties.curves[0].km_start = None;
        s.properties.curves[0].km_end = None;
        assert_eq!(s.properties.curvature_cases(), vec![(-400.0, 0.105)]);
    }

    /// The shipped sample line (`reference-data.md` §4) is valid and has the
    /// structures the spec lists.
    #[test]
    fn shipped_sample_line_is_valid() {
        let l: Line =
            serde_json::from_str(include_str!("../../data/lines/coastal-line.json")).unwrap();
        l.validate().unwrap();
        assert!(l.fictional);
        assert!((15..=25).contains(&l.features.len()));
        let kinds: Vec<Structure> = l
            .features
            .iter()
            .map(|s| s.properties.structure.kind)
            .collect();
        assert_eq!(
            kinds
                .iter()
                .filter(|k| **k == Structure::Embankment)
                .count(),
            2
        );
        for k in [
            Structure::Bridge,
            Structure::Tunnel,
            Structure::Cutting,
            Structure::Flat,
        ] {
            assert!(kinds.contains(&k), "{k} missing");
        }
        assert!(l.features.iter().any(|s| {
            s.properties
                .curves
                .iter()
                .any(|c| c.radius_m == 400.0 && c.cant_m == 0.105)
        }));
        assert!(
            l.features
                .iter()
                .any(|s| s.properties.rolling_stock.len() == 2)
        );
    }

    /// The shipped sample tracks parse and validate as the API would.
    #[test]
    fn shipped_sample_tracks_are_valid() {
        for text in [
            include_str!("../../data/tracks/crossing-bridge.json"),
            include_str!("../../data/tracks/parallel.json"),
            include_str!("../../data/tracks/missing.json"),
            include_str!("../../data/tracks/dissipating.json"),
        ] {
            let t: crate::ops::track::VortexTrack = serde_json::from_str(text).unwrap();
            t.validate().unwrap();
        }
    }
}
