//! The study's named gaits as a type: parsing, printing and (with the `serde` feature) the
//! lower-case names of scenario and study files.

use core::fmt;
use core::str::FromStr;

use crate::{GaitError, GaitParams};

/// One of the table's gaits: `bdc`, `cdc`, `cc` or `trot`.
///
/// ```
/// use pacc_gait::GaitName;
/// let gait: GaitName = "CDC".parse()?;
/// assert_eq!(gait, GaitName::Cdc);
/// assert_eq!(gait.to_string(), "cdc");
/// assert_eq!(gait.params().frequency_hz(), 0.5);
/// assert!("gallop".parse::<GaitName>().is_err());
/// # Ok::<(), pacc_gait::GaitError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GaitName {
    /// Back-diagonal crawl.
    Bdc,
    /// Cross-diagonal crawl.
    Cdc,
    /// Circular crawl.
    Cc,
    /// Trot.
    Trot,
}

impl GaitName {
    /// Every named gait, in the table's order.
    pub const ALL: [GaitName; 4] = [GaitName::Bdc, GaitName::Cdc, GaitName::Cc, GaitName::Trot];

    /// The name users type (`bdc`, `cdc`, `cc`, `trot`).
    pub const fn as_str(self) -> &'static str {
        match self {
            GaitName::Bdc => "bdc",
            GaitName::Cdc => "cdc",
            GaitName::Cc => "cc",
            GaitName::Trot => "trot",
        }
    }

    /// The gait's parameters with its default frequency and duty factor.
    pub fn params(self) -> GaitParams {
        match self {
            GaitName::Bdc => GaitParams::bdc(),
            GaitName::Cdc => GaitParams::cdc(),
            GaitName::Cc => GaitParams::cc(),
            GaitName::Trot => GaitParams::trot(),
        }
    }

    /// Whether the gait is a crawl (three feet on the ground at all times).
    pub fn is_crawl(self) -> bool {
        self != GaitName::Trot
    }
}

impl fmt::Display for GaitName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for GaitName {
    type Err = GaitError;

    /// Case-insensitive, surrounding blanks ignored.
    fn from_str(s: &str) -> Result<Self, GaitError> {
        GaitName::ALL
            .into_iter()
            .find(|g| g.as_str().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| GaitError::UnknownGait { name: s.to_owned() })
    }
}

impl PartialEq<str> for GaitName {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for GaitName {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// Longest part of an unknown name quoted back in a deserialisation error.
#[cfg(feature = "serde")]
const QUOTED_CHARS: usize = 40;

#[cfg(feature = "serde")]
impl serde::Serialize for GaitName {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for GaitName {
    /// The lower-case name (any case accepted); an unknown name is quoted back shortened to
    /// 40 characters (control characters escaped), with the names allowed.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = <std::borrow::Cow<'de, str> as serde::Deserialize>::deserialize(deserializer)?;
        text.parse().map_err(|_| {
            let mut name: String = text.chars().take(QUOTED_CHARS).collect();
            if text.chars().count() > QUOTED_CHARS {
                name.push_str("...");
            }
            serde::de::Error::custom(GaitError::UnknownGait { name })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_round_trips_and_matches_the_table() {
        for g in GaitName::ALL {
            assert_eq!(g.as_str().parse::<GaitName>().unwrap(), g);
            assert_eq!(GaitParams::from_name(g.as_str()).unwrap(), g.params());
        }
        let table: Vec<&str> = GaitParams::named_gaits().map(|(n, _)| n).collect();
        assert_eq!(table, GaitName::ALL.map(GaitName::as_str));
        assert!(matches!(
            " walk ".parse::<GaitName>(),
            Err(GaitError::UnknownGait { .. })
        ));
    }
}
