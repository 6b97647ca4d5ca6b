//! The machinery of the one declaration of the `[controller.*]` subtables (in `mod.rs`): each
//! key's type, allowed values, meaning (its doc comment) and the controller setting it sets. From it
//! come the serde structs, the range check of every key, the assignment of the plain keys, the
//! resolved table and the README's table of settings ([`settings_markdown`]). A new setting is
//! one line there.

use nalgebra::Vector3;
use pacc_gait::GaitName;
use pacc_mpc::mpc::{QpBackend, SupportPhases};
use pacc_mpc::{ControllerProfile, FootholdCentre};

use super::SupportMode;
use crate::keys::{show_number, Allowed, KeyError};

/// A key's value type: how it is checked against its [`Allowed`] values and how its range
/// reads in the README.
pub trait SettingValue: Clone {
    /// `self` if allowed, else an error naming `key` (with the index for arrays).
    fn check(self, key: &str, allowed: Allowed) -> Result<Self, KeyError>;
    /// The allowed values in words.
    fn allowed_text(allowed: Allowed) -> String {
        allowed.text()
    }
}

impl SettingValue for f64 {
    fn check(self, key: &str, allowed: Allowed) -> Result<Self, KeyError> {
        allowed.check(key, self)
    }
}

impl SettingValue for u32 {
    fn check(self, key: &str, allowed: Allowed) -> Result<Self, KeyError> {
        allowed.check(key, self as f64).map(|_| self)
    }
}

impl<const N: usize> SettingValue for [f64; N] {
    fn check(self, key: &str, allowed: Allowed) -> Result<Self, KeyError> {
        for (i, x) in self.iter().enumerate() {
            allowed.check(&format!("{key}[{i}]"), *x)?;
        }
        Ok(self)
    }
    fn allowed_text(allowed: Allowed) -> String {
        format!("{N} x {}", allowed.text())
    }
}

macro_rules! any_value {
    ($($t:ty),*) => {$(
        impl SettingValue for $t {
            fn check(self, _key: &str, _allowed: Allowed) -> Result<Self, KeyError> {
                Ok(self)
            }
        }
    )*};
}
any_value!(bool, QpBackend, SupportMode, SupportPhases, FootholdCentre);

/// How a key's value becomes the controller setting it sets, and back.
pub trait IntoField<F> {
    /// The setting's value.
    fn into_field(self) -> F;
    /// The key's value of a setting.
    fn from_field(field: &F) -> Self;
}

macro_rules! same_field {
    ($($t:ty),*) => {$(
        impl IntoField<$t> for $t {
            fn into_field(self) -> $t {
                self
            }
            fn from_field(field: &$t) -> Self {
                field.clone()
            }
        }
    )*};
}
same_field!(f64, u32, bool, QpBackend, SupportPhases, FootholdCentre);

impl IntoField<usize> for u32 {
    fn into_field(self) -> usize {
        self as usize
    }
    fn from_field(field: &usize) -> Self {
        *field as u32
    }
}

impl IntoField<Vector3<f64>> for [f64; 3] {
    fn into_field(self) -> Vector3<f64> {
        self.into()
    }
    fn from_field(field: &Vector3<f64>) -> Self {
        (*field).into()
    }
}

/// One key of a subtable, as declared.
#[derive(Debug, Clone, Copy)]
pub struct SettingInfo {
    /// The subtable (`mpc`, `weights`, ...).
    pub table: &'static str,
    /// The key within it.
    pub key: &'static str,
    /// Its allowed values in words.
    pub allowed: fn() -> String,
    /// Its doc comment (the README's meaning).
    pub meaning: &'static str,
}

/// Declares the subtables (see the module documentation). A key with `=> |c| field` sets that
/// field of the `ControllerConfig` `c`; a key without is checked here and applied by hand in
/// `ControllerSpec::build` (it interacts with other keys).
macro_rules! settings_tables {
    (@get $config:ident) => { None };
    (@get $config:ident, $c:ident, $field:expr) => {{
        let $c = $config;
        Some(IntoField::from_field(&$field))
    }};
    ($(
        $(#[doc = $tdoc:literal])*
        $table:ident: $Spec:ident {
            $(
                $(#[doc = $kdoc:literal])*
                $key:ident $([skip_serializing_if = $skip:literal])?: $ty:ty $(, with $with:literal)?
                    = $allowed:expr $(=> |$c:ident| $field:expr)?;
            )*
        }
    )*) => {
        $(
            $(#[doc = $tdoc])*
            #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, Default)]
            #[serde(deny_unknown_fields)]
            pub struct $Spec {
                $(
                    $(#[doc = $kdoc])*
                    $(#[serde(default, with = $with)])?
                    $(#[serde(skip_serializing_if = $skip)])?
                    pub $key: Option<$ty>,
                )*
            }
        )*

        /// Every key of the subtables, in declaration order.
        pub const TABLE_SETTINGS: &[$crate::controller_spec::settings::SettingInfo] = &[
            $( $( $crate::controller_spec::settings::SettingInfo {
                table: stringify!($table),
                key: stringify!($key),
                allowed: || <$ty as $crate::controller_spec::settings::SettingValue>::allowed_text($allowed),
                meaning: concat!($($kdoc, " "),*),
            }, )* )*
        ];

        impl $crate::controller_spec::ControllerSpec {
            /// Checks every given key of the subtables against its allowed values and sets
            /// the keys that map to one setting.
            fn apply_tables(
                &self,
                config: &mut pacc_mpc::ControllerConfig,
            ) -> Result<(), $crate::keys::KeyError> {
                use $crate::controller_spec::settings::{IntoField, SettingValue};
                $( $(
                    if let Some(v) = self.$table.$key.clone() {
                        let v = v.check(concat!(stringify!($table), ".", stringify!($key)), $allowed)?;
                        $( {
                            let $c = &mut *config;
                            $field = IntoField::into_field(v.clone());
                        } )?
                        let _ = v;
                    }
                )* )*
                Ok(())
            }

            /// Every subtable key that maps to one setting, read from `config`; the others
            /// `None` (the caller fills them).
            fn resolve_tables(&mut self, config: &pacc_mpc::ControllerConfig) {
                #[allow(unused_imports)]
                use $crate::controller_spec::settings::IntoField;
                $( self.$table = $Spec {
                    $( $key: settings_tables!(@get config $(, $c, $field)?), )*
                }; )*
            }
        }
    };
}

pub(crate) use settings_tables;

/// Markdown of a resolved value for the README's table.
fn show(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(f) => show_number(*f),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::String(s) => format!("`{s}`"),
        toml::Value::Array(items) => {
            let items: Vec<String> = items
                .iter()
                .map(|v| match v {
                    toml::Value::Float(f) => show_number(*f),
                    other => show(other),
                })
                .collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// A doc comment's first word lower-cased for a table cell, unless it is an acronym (`CoM`,
/// `QP`).
fn sentence_case(text: &str) -> String {
    let word_end = text
        .find(|c: char| !c.is_alphanumeric())
        .unwrap_or(text.len());
    let mut chars = text[..word_end].chars();
    match chars.next() {
        Some(first) if chars.all(|c| !c.is_uppercase()) => first
            .to_lowercase()
            .chain(text[first.len_utf8()..].chars())
            .collect(),
        _ => text.to_string(),
    }
}

/// The README's table of `[controller]` settings: every key, its value in the `pacc` and
/// `robust` profiles (per gait where the gaits differ), its allowed values and meaning.
/// `root` lists the keys of the table itself (before the subtables) as (key, allowed, meaning).
pub fn settings_markdown(root: &[(&str, &str, &str)]) -> String {
    use super::ControllerSpec;
    // Each profile resolved once per gait; every row reads its value from these tables.
    const GAITS: [GaitName; 4] = [GaitName::Bdc, GaitName::Cdc, GaitName::Cc, GaitName::Trot];
    let resolved: Vec<(&str, &str, toml::Value)> =
        [ControllerProfile::Pacc, ControllerProfile::Robust]
            .iter()
            .flat_map(|&profile| GAITS.iter().map(move |&gait| (profile, gait)))
            .map(|(profile, gait)| {
                let spec = ControllerSpec {
                    profile,
                    ..ControllerSpec::default()
                };
                let r = spec.resolved(gait, 0.002).expect("a profile resolves");
                let table = toml::Value::try_from(r).expect("a resolved table serialises");
                (profile.name(), gait.as_str(), table)
            })
            .collect();
    let value = |profile: &str, path: &[&str]| -> String {
        let at = |gait: &str| {
            let (_, _, table) = resolved
                .iter()
                .find(|(p, g, _)| *p == profile && *g == gait)
                .expect("every profile and gait is resolved");
            path.iter()
                .try_fold(table, |v, key| v.get(key))
                .map_or("off".to_string(), show)
        };
        let crawls = [at("bdc"), at("cdc"), at("cc")];
        let trot = at("trot");
        if crawls.iter().all(|c| *c == trot) {
            trot
        } else if crawls.iter().all(|c| *c == crawls[0]) {
            format!("crawls {}, trot {trot}", crawls[0])
        } else {
            "the gait's".to_string()
        }
    };
    let mut out =
        String::from("| key | `pacc` | `robust` | allowed | meaning |\n|---|---|---|---|---|\n");
    let row = |out: &mut String, key: &str, path: &[&str], allowed: &str, meaning: &str| {
        let (pacc, robust) = if key == "profile" {
            (String::new(), String::new())
        } else {
            (value("pacc", path), value("robust", path))
        };
        let meaning = meaning.split_whitespace().collect::<Vec<_>>().join(" ");
        let meaning = sentence_case(meaning.trim_end_matches('.')).replace('|', "\\|");
        out.push_str(&format!(
            "| `{key}` | {pacc} | {robust} | {allowed} | {meaning} |\n"
        ));
    };
    for (key, allowed, meaning) in root {
        row(&mut out, key, &[key], allowed, meaning);
    }
    for s in super::TABLE_SETTINGS {
        let key = format!("{}.{}", s.table, s.key);
        row(&mut out, &key, &[s.table, s.key], &(s.allowed)(), s.meaning);
    }
    out
}
