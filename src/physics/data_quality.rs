//! Where the numbers of an input come from (`reference-data.md`), and so how
//! far a result computed from them may be trusted.

use serde::{Deserialize, Serialize};

/// The quality of an input's data, worst first (the order of `Ord`).
///
/// JSON: `"estimated"`, `"representative"`, `"measured"`.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum DataQuality {
    /// Derived from indirect data, e.g. a line imported from OpenStreetMap
    /// whose values are inferred rather than surveyed.
    Estimated,
    /// Typical values of the kind of vehicle or structure (the shipped sets).
    Representative,
    /// Measured on the vehicle or structure itself.
    Measured,
}

impl DataQuality {
    /// The JSON name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Estimated => "estimated",
            Self::Representative => "representative",
            Self::Measured => "measured",
        }
    }

    /// The quality of a result computed from two inputs of these qualities:
    /// the worse of the two (`measured` only when both are measured).
    pub fn combined(self, other: Self) -> Self {
        self.min(other)
    }
}

impl std::fmt::Display for DataQuality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The JSON names are the snake-case variant names, and `as_str` agrees.
    #[test]
    fn json_names() {
        for q in [
            DataQuality::Estimated,
            DataQuality::Representative,
            DataQuality::Measured,
        ] {
            assert_eq!(
                serde_json::to_string(&q).unwrap(),
                format!("\"{}\"", q.as_str())
            );
            assert_eq!(
                serde_json::from_str::<DataQuality>(&format!("\"{q}\"")).unwrap(),
                q
            );
        }
        assert!(serde_json::from_str::<DataQuality>("\"guessed\"").is_err());
    }

    /// Measured only when both are; otherwise the worse input.
    #[test]
    fn combination_is_the_worse() {
        use DataQuality::{Estimated, Measured, Representative};
        assert_eq!(Measured.combined(Measured), Measured);
        assert_eq!(Measured.combined(Representative), Representative);
        assert_eq!(Representative.combined(Measured), Representative);
        assert_eq!(Representative.combined(Estimated), Estimated);
        assert_eq!(Estimated.combined(Measured), Estimated);
    }
}
