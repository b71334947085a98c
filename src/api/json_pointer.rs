//! A serde `Deserializer` adapter for request bodies: it records the JSON
//! pointer (RFC 6901) of the first failure, and it reads every struct only
//! from a JSON object.
//!
//! Why by hand: serde's derived `Deserialize` of a struct also accepts a
//! JSON array and reads it into the fields in declaration order, so a
//! `centre` sent as `[38.95, 139.70]` became a position without anyone
//! naming a field. The adapter turns every `deserialize_struct` into
//! `deserialize_map`, which serde_json answers with "invalid type" for
//! anything but an object, for every type without a per-type attribute.
//! `serde_path_to_error` tracks paths well but cannot capture a map key that
//! is an enum (the rolling stock's `aerodynamics` is keyed by `Structure`),
//! which it writes as `?`, and it is a layer this adapter would sit under
//! anyway; so the one adapter does both, and a key is captured wherever a
//! string, number or enum variant is read for it.
//!
//! A failure's pointer is the innermost value being read when it happened:
//! an element, a map value, the key itself for an unknown field, the
//! variant's value of an externally tagged enum. Errors raised by a struct
//! once its object is read (missing or duplicate field) point at the struct;
//! [`crate::api::extract::parse_json`] adds the field that they name.

use serde::de::{self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, Visitor};
use std::cell::RefCell;
use std::fmt;

/// The path being read and, once something failed, where it failed.
#[derive(Debug, Default)]
pub struct Track {
    stack: RefCell<Vec<String>>,
    failed: RefCell<Option<Vec<String>>>,
    key: RefCell<Option<String>>,
}

impl Track {
    /// Run `f` one segment deeper; a failure inside is recorded here unless
    /// a deeper one already was.
    fn within<T, E>(
        &self,
        segment: Option<String>,
        f: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E> {
        let pushed = segment.map(|s| self.stack.borrow_mut().push(s)).is_some();
        let result = f();
        if result.is_err() {
            self.record();
        }
        if pushed {
            self.stack.borrow_mut().pop();
        }
        result
    }

    fn record(&self) {
        let mut failed = self.failed.borrow_mut();
        if failed.is_none() {
            *failed = Some(self.stack.borrow().clone());
        }
    }

    fn capture(&self, key: String) {
        *self.key.borrow_mut() = Some(key);
    }

    fn take_key(&self) -> Option<String> {
        self.key.borrow_mut().take()
    }

    /// The JSON pointer of the recorded failure (the root if none was
    /// recorded below it).
    pub fn pointer(&self) -> String {
        let failed = self.failed.borrow();
        let segments = failed.as_deref().unwrap_or_default();
        segments
            .iter()
            .map(|s| format!("/{}", s.replace('~', "~0").replace('/', "~1")))
            .collect()
    }
}

/// How a wrapped value is read: `capture` while it is a map key or an enum
/// variant's name, whose text becomes a path segment.
#[derive(Clone, Copy)]
struct Cx<'t> {
    track: &'t Track,
    capture: bool,
}

impl<'t> Cx<'t> {
    fn value(self) -> Self {
        Cx {
            capture: false,
            ..self
        }
    }

    fn key(self) -> Self {
        Cx {
            capture: true,
            ..self
        }
    }
}

/// The adapter around a deserializer.
pub struct Strict<'t, D> {
    de: D,
    cx: Cx<'t>,
}

impl<'t, D> Strict<'t, D> {
    /// Wrap the deserializer of a whole document.
    pub fn new(de: D, track: &'t Track) -> Self {
        Strict {
            de,
            cx: Cx {
                track,
                capture: false,
            },
        }
    }
}

/// Read a whole document as `T`, recording where it failed in `track`.
pub fn deserialize<'de, D, T>(de: D, track: &Track) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: de::Deserialize<'de>,
{
    track.within(None, || T::deserialize(Strict::new(de, track)))
}

struct Wrap<'t, X> {
    inner: X,
    cx: Cx<'t>,
}

macro_rules! forward_deserialize {
    ($($method:ident),* $(,)?) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.de.$method(Wrap { inner: visitor, cx: self.cx })
        }
    )*};
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for Strict<'_, D> {
    type Error = D::Error;

    forward_deserialize!(
        deserialize_any,
        deserialize_bool,
        deserialize_i8,
        deserialize_i16,
        deserialize_i32,
        deserialize_i64,
        deserialize_i128,
        deserialize_u8,
        deserialize_u16,
        deserialize_u32,
        deserialize_u64,
        deserialize_u128,
        deserialize_f32,
        deserialize_f64,
        deserialize_char,
        deserialize_str,
        deserialize_string,
        deserialize_bytes,
        deserialize_byte_buf,
        deserialize_option,
        deserialize_unit,
        deserialize_seq,
        deserialize_map,
        deserialize_identifier,
        deserialize_ignored_any,
    );

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.de
            .deserialize_unit_struct(name, Wrap { inner: visitor, cx })
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.de
            .deserialize_newtype_struct(name, Wrap { inner: visitor, cx })
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.de.deserialize_tuple(len, Wrap { inner: visitor, cx })
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.de
            .deserialize_tuple_struct(name, len, Wrap { inner: visitor, cx })
    }

    /// A struct is read from a JSON object only: never from an array.
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.de.deserialize_map(Wrap { inner: visitor, cx })
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.de
            .deserialize_enum(name, variants, Wrap { inner: visitor, cx })
    }

    fn is_human_readable(&self) -> bool {
        self.de.is_human_readable()
    }
}

/// Visitor methods passed on unchanged, capturing the value as a key's text
/// when reading a key.
macro_rules! forward_visit {
    ($($method:ident($ty:ty)),* $(,)?) => {$(
        fn $method<E: de::Error>(self, v: $ty) -> Result<V::Value, E> {
            if self.cx.capture {
                self.cx.track.capture(v.to_string());
            }
            self.inner.$method(v)
        }
    )*};
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Wrap<'_, V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.inner.expecting(f)
    }

    forward_visit!(
        visit_bool(bool),
        visit_i8(i8),
        visit_i16(i16),
        visit_i32(i32),
        visit_i64(i64),
        visit_i128(i128),
        visit_u8(u8),
        visit_u16(u16),
        visit_u32(u32),
        visit_u64(u64),
        visit_u128(u128),
        visit_f32(f32),
        visit_f64(f64),
        visit_char(char),
        visit_str(&str),
        visit_borrowed_str(&'de str),
        visit_string(String),
    );

    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<V::Value, E> {
        self.inner.visit_bytes(v)
    }

    fn visit_borrowed_bytes<E: de::Error>(self, v: &'de [u8]) -> Result<V::Value, E> {
        self.inner.visit_borrowed_bytes(v)
    }

    fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<V::Value, E> {
        self.inner.visit_byte_buf(v)
    }

    fn visit_none<E: de::Error>(self) -> Result<V::Value, E> {
        self.inner.visit_none()
    }

    fn visit_unit<E: de::Error>(self) -> Result<V::Value, E> {
        self.inner.visit_unit()
    }

    fn visit_some<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.inner.visit_some(Strict { de, cx })
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        let cx = self.cx;
        self.inner.visit_newtype_struct(Strict { de, cx })
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        self.inner.visit_seq(Elements {
            seq,
            cx: self.cx.value(),
            index: 0,
        })
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.inner.visit_map(Entries {
            map,
            cx: self.cx.value(),
            key: None,
        })
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        let cx = self.cx;
        self.inner.visit_enum(Wrap { inner: data, cx })
    }
}

impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for Wrap<'_, S> {
    type Value = S::Value;

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<S::Value, D::Error> {
        self.inner.deserialize(Strict { de, cx: self.cx })
    }
}

/// The elements of an array, each one segment (its index) deeper.
struct Elements<'t, A> {
    seq: A,
    cx: Cx<'t>,
    index: usize,
}

impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for Elements<'_, A> {
    type Error = A::Error;

    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, A::Error> {
        let (cx, index) = (self.cx, self.index);
        self.index += 1;
        let seq = &mut self.seq;
        cx.track.within(Some(index.to_string()), || {
            seq.next_element_seed(Wrap { inner: seed, cx })
        })
    }

    fn size_hint(&self) -> Option<usize> {
        self.seq.size_hint()
    }
}

/// The entries of an object: a key's failure (an unknown field) points at
/// the key, a value's at the value.
struct Entries<'t, A> {
    map: A,
    cx: Cx<'t>,
    key: Option<String>,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for Entries<'_, A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        let track = self.cx.track;
        track.take_key();
        let cx = self.cx.key();
        let result = self.map.next_key_seed(Wrap { inner: seed, cx });
        self.key = track.take_key();
        if result.is_err() {
            let key = self.key.take();
            return track.within(key, || result);
        }
        result
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, A::Error> {
        let cx = self.cx;
        let map = &mut self.map;
        cx.track.within(self.key.take(), || {
            map.next_value_seed(Wrap { inner: seed, cx })
        })
    }

    fn size_hint(&self) -> Option<usize> {
        self.map.size_hint()
    }
}

impl<'t, 'de, A: EnumAccess<'de>> EnumAccess<'de> for Wrap<'t, A> {
    type Error = A::Error;
    type Variant = Variant<'t, A::Variant>;

    fn variant_seed<S: DeserializeSeed<'de>>(
        self,
        seed: S,
    ) -> Result<(S::Value, Self::Variant), A::Error> {
        let track = self.cx.track;
        let (value, variant) = self.inner.variant_seed(Wrap {
            inner: seed,
            cx: self.cx.key(),
        })?;
        // An enum that is a map key leaves its variant's name as the key.
        let name = if self.cx.capture {
            track.key.borrow().clone()
        } else {
            track.take_key()
        };
        Ok((
            value,
            Variant {
                inner: variant,
                cx: self.cx.value(),
                name,
            },
        ))
    }
}

/// The content of an externally tagged variant, one segment (the variant's
/// name, its key in the JSON object) deeper.
struct Variant<'t, A> {
    inner: A,
    cx: Cx<'t>,
    name: Option<String>,
}

impl<'de, A: de::VariantAccess<'de>> de::VariantAccess<'de> for Variant<'_, A> {
    type Error = A::Error;

    fn unit_variant(self) -> Result<(), A::Error> {
        self.inner.unit_variant()
    }

    fn newtype_variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<S::Value, A::Error> {
        let (inner, cx) = (self.inner, self.cx);
        cx.track.within(self.name, || {
            inner.newtype_variant_seed(Wrap { inner: seed, cx })
        })
    }

    fn tuple_variant<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, A::Error> {
        let (inner, cx) = (self.inner, self.cx);
        cx.track.within(self.name, || {
            inner.tuple_variant(len, Wrap { inner: visitor, cx })
        })
    }

    /// A struct variant is read from an object only, as a struct is.
    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        let (inner, cx) = (self.inner, self.cx);
        cx.track.within(self.name, || {
            inner.newtype_variant_seed(Wrap {
                inner: ObjectSeed(visitor),
                cx,
            })
        })
    }
}

/// Reads a struct variant's content as an object, through its visitor.
struct ObjectSeed<V>(V);

impl<'de, V: Visitor<'de>> DeserializeSeed<'de> for ObjectSeed<V> {
    type Value = V::Value;

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        de.deserialize_map(self.0)
    }
}
