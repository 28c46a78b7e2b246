//! Duplicate keys in JSON inputs: serde_json keeps the last of `{"speed": 0.05, "speed": 30.0}`
//! silently wherever the target is a `Value` (merge patches, grid axes, ranges), so every input
//! file is scanned once for them first and refused naming the JSON path of the second key.

use serde::de::{DeserializeSeed, Deserializer, Error as _, MapAccess, SeqAccess, Visitor};
use std::collections::HashSet;
use std::fmt;

/// Walks a document, failing at the first object that repeats a key.
struct Keys {
    path: String,
}

impl<'de> DeserializeSeed<'de> for Keys {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Keys {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0;
        while seq.next_element_seed(Keys { path: format!("{}[{i}]", self.path) })?.is_some() {
            i += 1;
        }
        Ok(())
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(k) = map.next_key::<String>()? {
            let path = if self.path.is_empty() { k.clone() } else { format!("{}.{k}", self.path) };
            if !seen.insert(k) {
                return Err(A::Error::custom(format!("`{path}`: duplicate key (each key may appear once)")));
            }
            map.next_value_seed(Keys { path })?;
        }
        Ok(())
    }
}

/// `Err(message)` naming the JSON path of the first repeated key in `text`; syntax errors are
/// left to the typed parse that follows (its messages are better).
pub fn refuse_duplicate_keys(text: &str) -> Result<(), String> {
    let mut de = serde_json::Deserializer::from_str(text);
    match (Keys { path: String::new() }).deserialize(&mut de) {
        Err(e) if e.to_string().contains("duplicate key") => Err(e.to_string()),
        _ => Ok(()),
    }
}
