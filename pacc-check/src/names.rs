//! Named choices as text: [`serde_by_name!`](crate::serde_by_name) writes and reads a type
//! with a fixed list of values (a profile, a backend, a foothold centre) as the names users
//! type (`"pacc"`, `"riccati"`); an unknown name is an error that quotes it (shortened) and
//! lists the names. The impls exist in the calling crate when its `serde` feature is on.

/// Longest part of an unknown name quoted back in an error.
pub const QUOTED_CHARS: usize = 40;

/// The error for an unknown `name` of a `what` (`profile`, `backend`) among `names`.
pub fn unknown_name(what: &str, name: &str, names: &[&str]) -> String {
    let mut quoted: String = name.chars().take(QUOTED_CHARS).collect();
    if name.chars().count() > QUOTED_CHARS {
        quoted.push_str("...");
    }
    format!(
        "unknown {what} {quoted:?}, expected one of {}",
        names.join(", ")
    )
}

/// Serialize / Deserialize for a type with `ALL` and `name()` as its names (under the calling
/// crate's `serde` feature).
#[macro_export]
macro_rules! serde_by_name {
    ($ty:ty, $what:literal) => {
        #[cfg(feature = "serde")]
        impl serde::Serialize for $ty {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_str(self.name())
            }
        }

        #[cfg(feature = "serde")]
        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                let text =
                    <std::borrow::Cow<'de, str> as serde::Deserialize>::deserialize(deserializer)?;
                <$ty>::ALL
                    .into_iter()
                    .find(|v| v.name() == text)
                    .ok_or_else(|| {
                        let names: Vec<&str> = <$ty>::ALL.iter().map(|v| v.name()).collect();
                        serde::de::Error::custom($crate::names::unknown_name($what, &text, &names))
                    })
            }
        }
    };
}

#[cfg(all(test, feature = "serde"))]
mod tests {
    use serde::de::value::{Error, StrDeserializer};
    use serde::de::IntoDeserializer;
    use serde::Deserialize;

    /// A choice named as the crate's are.
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Speed {
        Slow,
        VeryFast,
    }

    impl Speed {
        const ALL: [Speed; 2] = [Speed::Slow, Speed::VeryFast];
        fn name(self) -> &'static str {
            match self {
                Speed::Slow => "slow",
                Speed::VeryFast => "very_fast",
            }
        }
    }

    serde_by_name!(Speed, "speed");

    fn text(name: &str) -> StrDeserializer<'_, Error> {
        name.into_deserializer()
    }

    #[test]
    fn every_name_reads_back_and_an_unknown_one_lists_the_names() {
        for v in Speed::ALL {
            assert_eq!(Speed::deserialize(text(v.name())).unwrap(), v);
        }
        let e = Speed::deserialize(text("Slow")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown speed \"Slow\", expected one of slow, very_fast"
        );
        let long = "x".repeat(100);
        let e = Speed::deserialize(text(&long)).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("unknown speed \"{}...\"", "x".repeat(40))),
            "{e}"
        );
    }
}
