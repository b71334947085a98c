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

/// What [`valid_id`] admits, as an error message says it.
pub const ID_RULE: &str =
    "must be 1–64 characters of letters, digits, '-', '_' or '.', beginning with a letter or digit";

/// [`valid_id`] as the JSON Schema `pattern` of the OpenAPI document
/// (ECMA-262 syntax; the attributes that declare it repeat this literal, and
/// `tests/api_contract.rs` checks every pattern of the document is one of
/// these constants).
pub const ID_PATTERN: &str = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$";

/// Ids of lines, sections and rolling stock are path segments: keep them
/// plain. The first character is a letter or digit, so that no id is `.`,
/// `..` or hidden.
pub fn valid_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && id.starts_with(|c: char| c.is_ascii_alphanumeric())
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// A text that is not blank ([`str::trim`] leaves something) as a JSON
/// Schema `pattern`: it contains a character outside Unicode `White_Space`
/// (the set `char::is_whitespace` tests, spelled out because ECMA-262 `\s`
/// also counts U+FEFF).
pub const NON_BLANK_PATTERN: &str = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]";

/// What a radar or vortex label may be, as an error message says it.
pub const LABEL_RULE: &str =
    "must be 1 to 128 characters of text, not blank, without control characters";

/// [`valid_label`] as a JSON Schema `pattern` (with `maxLength` 128):
/// no control character (Unicode `Cc`: U+0000–U+001F, U+007F–U+009F) and at
/// least one character that is neither a control nor white space.
pub const LABEL_PATTERN: &str = "^[^\\u0000-\\u001F\\u007F-\\u009F]*[^\\u0000-\\u0020\\u007F-\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000][^\\u0000-\\u001F\\u007F-\\u009F]*$";

/// A radar or vortex label: 1 to 128 characters, not only white space,
/// with no control character (a NUL, for one, is stored by SQLite and
/// refused by PostgreSQL, so the same track must be refused on both).
/// Characters, not bytes, so that JSON Schema's `maxLength` states it.
pub fn valid_label(v: &str) -> bool {
    !v.trim().is_empty() && v.chars().count() <= 128 && !v.chars().any(char::is_control)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A label is text of 1 to 128 characters, not blank, with no control
    /// character (NUL, newline, escape, DEL, C1).
    #[test]
    fn labels_have_one_grammar() {
        for ok in [
            "R",
            "KTLX",
            "radar 7",
            "Ümlaut-Radar",
            &"x".repeat(128),
            &"é".repeat(128),
            "\u{feff}",
        ] {
            assert!(valid_label(ok), "{ok:?}");
        }
        for bad in [
            "",
            "  ",
            "\u{3000}\u{a0}",
            "R\u{0}",
            "R\n1",
            "\u{1b}[31m",
            "R\u{7f}",
            "R\u{85}",
            &"x".repeat(129),
        ] {
            assert!(!valid_label(bad), "{bad:?}");
        }
    }

    #[test]
    fn ids_are_plain_path_segments() {
        for ok in ["coastal", "CL-05", "a", "a.b_c-d", &"x".repeat(64)] {
            assert!(valid_id(ok), "{ok}");
        }
        for bad in [
            "",
            ".",
            "..",
            ".hidden",
            "-x",
            "a b",
            "a/b",
            "é",
            &"x".repeat(65),
        ] {
            assert!(!valid_id(bad), "{bad}");
        }
    }
}
