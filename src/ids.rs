//! The ids that cross module boundaries, as types: a section id cannot be
//! passed where a vortex id is meant.
//!
//! Each is a string on the wire (serde `transparent`; the OpenAPI document
//! says `value_type = String` where one appears),
//! compared and ordered as its text. What an id may contain is checked where
//! it enters (a track's labels by `VortexTrack::validate`, line and section
//! ids by `Line::validate`), not here. They are stored as text columns
//! (sqlx `transparent`).

use serde::{Deserialize, Serialize};
use std::fmt;

macro_rules! string_id {
    ($($(#[$doc:meta])* $name:ident;)*) => {$(
        $(#[$doc])*
        #[derive(
            Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
            sqlx::Type,
        )]
        #[serde(transparent)]
        #[sqlx(transparent)]
        pub struct $name(pub String);

        impl $name {
            pub fn as_str(&self) -> &str {
                &self.0
            }
        }

        impl std::ops::Deref for $name {
            type Target = str;

            fn deref(&self) -> &str {
                &self.0
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.0)
            }
        }

        impl From<&str> for $name {
            fn from(s: &str) -> Self {
                $name(s.to_string())
            }
        }

        impl From<String> for $name {
            fn from(s: String) -> Self {
                $name(s)
            }
        }

        impl PartialEq<str> for $name {
            fn eq(&self, other: &str) -> bool {
                self.0 == other
            }
        }
    )*};
}

string_id! {
    /// A line section (`Line.features[].id`).
    SectionId;
    /// A line (the id it is stored under).
    LineId;
    /// The radar that observed a vortex.
    RadarId;
    /// A vortex, stable across the scans of one radar.
    VortexId;
    /// A rolling stock type (`RollingStock.id`).
    RollingStockId;
}
