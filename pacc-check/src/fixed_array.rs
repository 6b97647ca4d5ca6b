//! Fixed-length arrays in input files: exactly `N` numbers, never fewer, never more.
//!
//! Serde's `[f64; N]` takes the first `N` elements of a longer TOML array and drops the rest
//! without a word, so `k_nm_per_rad = [10, 10, 10, -5]` would run as `[10, 10, 10]`. Every
//! fixed-length array setting of a scenario is parsed here instead (`#[serde(default, with =
//! "pacc_check::fixed_array")]` on an `Option<[f64; N]>` field), and any other length is refused
//! with the length expected and the length found.
//!
//! ```
//! #[derive(serde::Deserialize)]
//! struct T {
//!     #[serde(default, with = "pacc_check::fixed_array")]
//!     k: Option<[f64; 3]>,
//! }
//! let ok: T = toml::from_str("k = [1, 2, 3]").unwrap();
//! assert_eq!(ok.k, Some([1.0, 2.0, 3.0]));
//! let long = toml::from_str::<T>("k = [1, 2, 3, 4]").err().unwrap();
//! assert!(long.to_string().contains("exactly 3 numbers, found 4"), "{long}");
//! let short = toml::from_str::<T>("k = [1, 2]").err().unwrap();
//! assert!(short.to_string().contains("exactly 3 numbers, found 2"), "{short}");
//! assert_eq!(toml::from_str::<T>("").unwrap().k, None);
//! assert_eq!(serde_json::from_str::<T>(r#"{"k": null}"#).unwrap().k, None);
//! ```

use serde::de::{Deserializer, Error, IgnoredAny, SeqAccess, Visitor};
use serde::ser::Serializer;
use std::fmt;

struct Exact<const N: usize>;

impl<'de, const N: usize> Visitor<'de> for Exact<N> {
    type Value = [f64; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of exactly {N} numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; N], A::Error> {
        let mut out = [0.0; N];
        let mut found = 0usize;
        while found < N {
            match seq.next_element::<f64>()? {
                Some(v) => out[found] = v,
                None => break,
            }
            found += 1;
        }
        if found == N {
            // Count what is left, whatever its type: the length is the first thing wrong.
            while seq.next_element::<IgnoredAny>()?.is_some() {
                found += 1;
            }
        }
        if found != N {
            return Err(A::Error::custom(format!(
                "expected an array of exactly {N} numbers, found {found}"
            )));
        }
        Ok(out)
    }
}

struct Maybe<const N: usize>;

impl<'de, const N: usize> Visitor<'de> for Maybe<N> {
    type Value = Option<[f64; N]>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of exactly {N} numbers")
    }

    fn visit_none<E: Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }

    fn visit_unit<E: Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(Exact::<N>).map(Some)
    }
}

/// Parses an optional array of exactly `N` numbers (use with `#[serde(default)]`; a JSON
/// `null` is `None`).
pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    d.deserialize_option(Maybe::<N>)
}

/// Writes the array as a plain array (`null` for `None`).
pub fn serialize<S: Serializer, const N: usize>(
    v: &Option<[f64; N]>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match v {
        None => s.serialize_none(),
        Some(a) => s.serialize_some(&a[..]),
    }
}
