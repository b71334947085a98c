//! Where a section's values come from when they were derived rather than
//! surveyed (a line imported from OpenStreetMap, issue 15), and its track
//! gauge.
//!
//! ```json
//! "gauge_mm": 1435,
//! "provenance": {"source": "OpenStreetMap (© OpenStreetMap contributors, ODbL 1.0), liechtenstein-2013-08-03.osm.pbf",
//!                "source_ids": ["way/23976212"],
//!                "derived": [{"pointer": "/curves", "basis": "estimated", "rule": "circle fit …"},
//!                            {"pointer": "/structure/height_m", "basis": "assumed", "rule": "…"}]}
//! ```
//!
//! Both fields are optional and left out when absent, so a document written
//! before them reads and writes back the same bytes (its content hash, and
//! the records that name it, are unchanged). A section with at least one
//! derived value is of [`DataQuality::Estimated`]: every decision on it
//! says so (`ops::evaluate::policy`).

use crate::physics::coefficients::FieldError;
use crate::physics::data_quality::DataQuality;
use crate::physics::plausible::GAUGE_MM;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The data a section was derived from and the values that were not read
/// from it but estimated or assumed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The data set, with its licence (e.g. OpenStreetMap, ODbL 1.0); not blank.
    #[schema(
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub source: String,
    /// The elements of the source the section was built from (`way/ID` for
    /// OpenStreetMap).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub source_ids: Vec<String>,
    /// Every value of the section that the source does not give directly.
    #[serde(default)]
    pub derived: Vec<DerivedValue>,
}

/// How a derived value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// Computed from the source's data by a stated rule (e.g. a curve
    /// radius from the mapped geometry).
    Estimated,
    /// Not in the source at all: a default that was put in its place.
    Assumed,
}

/// One value of a section's properties that was estimated or assumed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DerivedValue {
    /// JSON pointer of the value within the section's `properties`.
    #[schema(schema_with = derivable_schema)]
    pub pointer: String,
    pub basis: Basis,
    /// The rule that gave the value, in words; not blank.
    #[schema(
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub rule: String,
}

/// The schema of [`DerivedValue::pointer`]: one of [`DERIVABLE`].
fn derivable_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::schema_literal(serde_json::json!({
        "type": "string",
        "description": "JSON pointer of the value within the section's `properties`.",
        "enum": DERIVABLE,
        "example": "/curves",
    }))
}

/// The properties a [`DerivedValue`] may name.
pub const DERIVABLE: [&str; 6] = [
    "/line_speed_kmh",
    "/structure/kind",
    "/structure/height_m",
    "/curves",
    "/gauge_mm",
    "/windbreak",
];

impl Provenance {
    /// Every problem, with its pointer relative to the provenance.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errors = Vec::new();
        if self.source.trim().is_empty() {
            errors.push(FieldError::new("/source", "must not be empty"));
        }
        for (i, d) in self.derived.iter().enumerate() {
            if !DERIVABLE.contains(&d.pointer.as_str()) {
                errors.push(FieldError::new(
                    format!("/derived/{i}/pointer"),
                    format!("must be one of {}", DERIVABLE.join(", ")),
                ));
            }
            if d.rule.trim().is_empty() {
                errors.push(FieldError::new(
                    format!("/derived/{i}/rule"),
                    "must say how the value was obtained",
                ));
            }
        }
        errors
    }

    /// `Estimated` when any value was estimated or assumed; None when every
    /// value is the source's own.
    pub fn data_quality(&self) -> Option<DataQuality> {
        (!self.derived.is_empty()).then_some(DataQuality::Estimated)
    }

    /// The derived values in words: `/curves (estimated), …`.
    pub fn summary(&self) -> String {
        self.derived
            .iter()
            .map(|d| {
                let basis = match d.basis {
                    Basis::Estimated => "estimated",
                    Basis::Assumed => "assumed",
                };
                format!("{} ({basis})", d.pointer)
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The problem with a stated gauge, if any (pointer relative to the
/// section's properties; range [`GAUGE_MM`]).
pub fn gauge_error(gauge_mm: Option<u32>) -> Option<FieldError> {
    gauge_mm
        .filter(|g| !GAUGE_MM.contains(f64::from(*g)))
        .map(|_| FieldError::new("/gauge_mm", GAUGE_MM.message()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn provenance(pointer: &str, rule: &str) -> Provenance {
        Provenance {
            source: "OpenStreetMap".into(),
            source_ids: vec!["way/1".into()],
            derived: vec![DerivedValue {
                pointer: pointer.into(),
                basis: Basis::Assumed,
                rule: rule.into(),
            }],
        }
    }

    /// A derived value names a known property and says its rule.
    #[test]
    fn derived_values_name_a_property_and_a_rule() {
        assert!(provenance("/curves", "circle fit").validate().is_empty());
        let pointers: Vec<String> = provenance("/speed", " ")
            .validate()
            .into_iter()
            .map(|e| e.pointer)
            .collect();
        assert_eq!(pointers, ["/derived/0/pointer", "/derived/0/rule"]);
    }

    /// Derived values make the section estimated; none, not.
    #[test]
    fn quality_is_estimated_only_with_derived_values() {
        let mut p = provenance("/line_speed_kmh", "default");
        assert_eq!(p.data_quality(), Some(DataQuality::Estimated));
        assert_eq!(p.summary(), "/line_speed_kmh (assumed)");
        p.derived.clear();
        assert_eq!(p.data_quality(), None);
    }

    #[test]
    fn gauges_outside_the_range_are_refused() {
        assert!(gauge_error(None).is_none());
        assert!(gauge_error(Some(1435)).is_none());
        assert!(gauge_error(Some(1067)).is_none());
        assert_eq!(gauge_error(Some(14350)).unwrap().pointer, "/gauge_mm");
    }
}
