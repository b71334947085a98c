//! Canonical JSON (RFC 8785, JSON Canonicalization Scheme) and SHA-256
//! content hashes: the identity of master-data versions and of audit records.

use serde::Serialize;
use serde_json::Value;
use sha2::{Digest, Sha256};

/// The RFC 8785 canonical form of a value: sorted keys, no insignificant
/// white space, ECMAScript number formatting.
pub fn canonical_json<T: Serialize>(value: &T) -> Result<String, serde_json::Error> {
    serde_json_canonicalizer::to_string(value)
}

/// [`canonical_json`] of a JSON value, written directly: the same bytes
/// (a property test holds the two to it), an order of magnitude faster,
/// for the audit records that are canonicalised by the hundred per track.
pub fn canonical_value(value: &Value) -> String {
    let mut out = Vec::with_capacity(4096);
    write_value(&mut out, value);
    String::from_utf8(out).expect("JSON text is UTF-8")
}

fn write_value(out: &mut Vec<u8>, value: &Value) {
    match value {
        Value::Null => out.extend_from_slice(b"null"),
        Value::Bool(b) => out.extend_from_slice(if *b { b"true" } else { b"false" }),
        Value::Number(n) => {
            // RFC 8785 §3.2.2.3: every number is a double, written as
            // ECMAScript's Number.prototype.toString writes it.
            let f = n.as_f64().expect("a JSON number has a double value");
            out.extend_from_slice(ryu_js::Buffer::new().format_finite(f).as_bytes());
        }
        // §3.2.2.2: JSON's short escapes, \u00xx for other controls,
        // everything else as is: serde_json's string escaping.
        Value::String(s) => serde_json::to_writer(&mut *out, s).expect("writing to memory"),
        Value::Array(items) => {
            out.push(b'[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                write_value(out, item);
            }
            out.push(b']');
        }
        Value::Object(map) => {
            // §3.2.3: properties sorted by the UTF-16 code units of their keys.
            let mut entries: Vec<(&String, &Value)> = map.iter().collect();
            entries.sort_by(|a, b| a.0.encode_utf16().cmp(b.0.encode_utf16()));
            out.push(b'{');
            for (i, (key, item)) in entries.into_iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                serde_json::to_writer(&mut *out, key).expect("writing to memory");
                out.push(b':');
                write_value(out, item);
            }
            out.push(b'}');
        }
    }
}

/// Lower-case hex SHA-256 of some bytes.
pub fn sha256_hex(bytes: impl AsRef<[u8]>) -> String {
    hex::encode(Sha256::digest(bytes.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// RFC 8785 §3.2.2 and §3.2.3: keys sorted by UTF-16 code units, numbers
    /// in their shortest ECMAScript form; the library and the direct writer.
    #[test]
    fn canonical_form_of_rfc_8785_examples() {
        // The input of RFC 8785 §3.2.2, as text (its numbers are not all
        // exactly representable, which is the point of the example).
        let v: serde_json::Value = serde_json::from_str(
            r#"{"numbers": [333333333.33333329, 1E30, 4.50, 2e-3, 0.000000000000000000000000001],
                "string": "\u20ac$\u000F\u000aA'\u0042\u0022\u005c\\\"\/",
                "literals": [null, true, false]}"#,
        )
        .unwrap();
        let expected = "{\"literals\":[null,true,false],\"numbers\":[333333333.3333333,1e+30,4.5,0.002,1e-27],\"string\":\"€$\\u000f\\nA'B\\\"\\\\\\\\\\\"/\"}";
        assert_eq!(canonical_json(&v).unwrap(), expected);
        assert_eq!(canonical_value(&v), expected);
        let a = json!({"b": 1, "a": {"d": 2, "c": 3}});
        let b = json!({"a": {"c": 3, "d": 2}, "b": 1});
        assert_eq!(canonical_json(&a).unwrap(), canonical_json(&b).unwrap());
        // keys by UTF-16 code units: U+10000 (D800 DC00) sorts before U+E000
        let keys = json!({"\u{e000}": 1, "\u{10000}": 2});
        let expected = "{\"\u{10000}\":2,\"\u{e000}\":1}";
        assert_eq!(canonical_json(&keys).unwrap(), expected);
        assert_eq!(canonical_value(&keys), expected);
    }

    #[test]
    fn sha256_of_empty_input() {
        // FIPS 180-4 test vector
        assert_eq!(
            sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    /// Any JSON value: nested arrays and objects of numbers (integers and
    /// doubles of every magnitude), strings and keys of any Unicode text.
    fn json_value() -> impl proptest::strategy::Strategy<Value = serde_json::Value> {
        use proptest::prelude::*;
        let leaf = prop_oneof![
            Just(serde_json::Value::Null),
            any::<bool>().prop_map(serde_json::Value::from),
            any::<i64>().prop_map(serde_json::Value::from),
            any::<u64>().prop_map(serde_json::Value::from),
            any::<f64>()
                .prop_filter("finite", |f| f.is_finite())
                .prop_map(serde_json::Value::from),
            (-1e6..1e6f64).prop_map(|f| serde_json::Value::from((f * 1e3).round() / 1e3)),
            any::<String>().prop_map(serde_json::Value::from),
            "[\\x00-\\x1f\"\\\\/a-z\u{e000}\u{10000}]{0,6}".prop_map(serde_json::Value::from),
        ];
        leaf.prop_recursive(4, 64, 8, |inner| {
            prop_oneof![
                proptest::collection::vec(inner.clone(), 0..8).prop_map(serde_json::Value::from),
                proptest::collection::btree_map(
                    "[a-z_\\x00-\\x1f\u{e000}-\u{e002}\u{10000}-\u{10002}]{0,5}|.{0,4}",
                    inner,
                    0..8
                )
                .prop_map(|m| serde_json::Value::Object(m.into_iter().collect())),
            ]
        })
    }

    proptest::proptest! {
        /// The direct writer gives the bytes of the RFC 8785 library, which
        /// the examples above check against the RFC.
        #[test]
        fn canonical_value_equals_the_library(v in json_value()) {
            proptest::prop_assert_eq!(canonical_value(&v), canonical_json(&v).unwrap());
        }
    }
}
