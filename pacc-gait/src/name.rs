//! The study's named gaits as a type: parsing, printing and (with the `serde` feature) the
//! lower-case names of scenario and study files.

use core::fmt;
use core::str::FromStr;

use crate::{GaitError, GaitParams};

/// One of the table's gaits: `bdc`, `cdc`, `cc`, `trot` (the study's text's orders) and
/// `bdc_lab`, `cdc_lab`, `cc_lab` (the orders the lab's gait generator executes).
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
    /// Back-diagonal crawl in the order the lab's generator executes (LF-LH-RF-RH).
    BdcLab,
    /// Cross-diagonal crawl in the order the lab's generator executes (LF-RH-LH-RF).
    CdcLab,
    /// Circular crawl in the order the lab's generator executes (LF-LH-RH-RF).
    CcLab,
}

impl GaitName {
    /// Every named gait, in the table's order.
    pub const ALL: [GaitName; 7] = [
        GaitName::Bdc,
        GaitName::Cdc,
        GaitName::Cc,
        GaitName::Trot,
        GaitName::BdcLab,
        GaitName::CdcLab,
        GaitName::CcLab,
    ];

    /// The name users type (`bdc`, `cdc`, `cc`, `trot`, `bdc_lab`, `cdc_lab`, `cc_lab`).
    pub const fn as_str(self) -> &'static str {
        match self {
            GaitName::Bdc => "bdc",
            GaitName::Cdc => "cdc",
            GaitName::Cc => "cc",
            GaitName::Trot => "trot",
            GaitName::BdcLab => "bdc_lab",
            GaitName::CdcLab => "cdc_lab",
            GaitName::CcLab => "cc_lab",
        }
    }

    /// The gait's parameters with its default frequency and duty factor.
    pub fn params(self) -> GaitParams {
        match GaitParams::from_name(self.as_str()) {
            Ok(params) => params,
            // Every name is a row of the table (tested).
            Err(err) => unreachable!("named gait {self} is invalid: {err}"),
        }
    }

    /// The same crawl in the other footfall-order variant: the text's order for a `_lab`
    /// gait and the lab's for a text gait (`bdc` <-> `bdc_lab`, ...); the trot has one order.
    pub fn order_variant(self) -> GaitName {
        match self {
            GaitName::Bdc => GaitName::BdcLab,
            GaitName::Cdc => GaitName::CdcLab,
            GaitName::Cc => GaitName::CcLab,
            GaitName::Trot => GaitName::Trot,
            GaitName::BdcLab => GaitName::Bdc,
            GaitName::CdcLab => GaitName::Cdc,
            GaitName::CcLab => GaitName::Cc,
        }
    }

    /// Whether the gait's footfall order is the one the lab's generator executes (`_lab`).
    pub fn is_lab_order(self) -> bool {
        matches!(self, GaitName::BdcLab | GaitName::CdcLab | GaitName::CcLab)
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
