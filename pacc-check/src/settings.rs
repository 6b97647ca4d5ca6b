//! Settings declared once: a configuration struct whose fields carry their allowed values and
//! meaning, from which come the range check of every field, a list of the settings (for
//! documentation tables) and a *patch*: the same keys, each optional, that a file sets on top
//! of a named profile's values.
//!
//! [`settings!`](macro@crate::settings) declares the struct. Its setting fields come first, in a
//! `keys PatchName { .. }` block, each as `name: Type = allowed;` (with `as KeyType` when the
//! file spells the value in another type, e.g. a `Vector3<f64>` as `[f64; 3]`, and `, serde(..)`
//! for an attribute of the patch's field); the struct's other fields (not settings) follow.
//!
//! ```
//! use pacc_check::{settings, Allowed};
//!
//! settings! {
//!     /// Swing-foot settings.
//!     #[derive(Debug, Clone, PartialEq)]
//!     pub struct Swing {
//!         keys SwingPatch {
//!             /// Apex height, m.
//!             pub height_m: f64 = Allowed::Closed(0.0, 0.3);
//!             /// Stiffness per axis, N/m.
//!             pub kp_n_per_m: [f64; 3] = Allowed::Closed(0.0, 1e5);
//!         }
//!         /// Not a setting: filled in by the code.
//!         pub samples: usize,
//!     }
//! }
//!
//! let mut swing = Swing { height_m: 0.07, kp_n_per_m: [500.0; 3], samples: 0 };
//! assert!(swing.check_settings().is_ok());
//! assert_eq!(Swing::SETTINGS[0].key, "height_m");
//! assert_eq!(Swing::SETTINGS[0].allowed_text(), "[0, 0.3]");
//! assert_eq!(Swing::SETTINGS[1].meaning(), "Stiffness per axis, N/m.");
//!
//! // A patch sets the keys it has, each checked against its range.
//! let patch = SwingPatch { height_m: Some(0.1), ..SwingPatch::default() };
//! patch.apply_to(&mut swing).unwrap();
//! assert_eq!(swing.height_m, 0.1);
//! let bad = SwingPatch { kp_n_per_m: Some([1.0, -1.0, 0.0]), ..SwingPatch::default() };
//! let e = bad.apply_to(&mut swing).unwrap_err();
//! assert_eq!(e.to_string(), "`kp_n_per_m[1]` = -1 is out of range (allowed: [0, 1e5])");
//! // And the patch of a struct has every key set.
//! assert_eq!(SwingPatch::of(&swing).height_m, Some(0.1));
//! ```

use std::fmt;

/// The values a setting accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Allowed {
    /// `[lo, hi]`.
    Closed(f64, f64),
    /// `(lo, hi]`.
    AboveUpTo(f64, f64),
    /// `[lo, hi)`.
    FromBelow(f64, f64),
    /// `(lo, hi)`.
    Open(f64, f64),
    /// Every value of the setting's type; the text lists them (`bool`, names).
    Any(&'static str),
}

impl Allowed {
    /// `v` is finite and allowed.
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Allowed::Closed(lo, hi) => v >= lo && v <= hi,
                Allowed::AboveUpTo(lo, hi) => v > lo && v <= hi,
                Allowed::FromBelow(lo, hi) => v >= lo && v < hi,
                Allowed::Open(lo, hi) => v > lo && v < hi,
                Allowed::Any(_) => true,
            }
    }

    /// The range in interval notation (`[1, 100]`, `(0, 1]`), or the listed values.
    pub fn text(self) -> String {
        let n = show_number;
        match self {
            Allowed::Closed(lo, hi) => format!("[{}, {}]", n(lo), n(hi)),
            Allowed::AboveUpTo(lo, hi) => format!("({}, {}]", n(lo), n(hi)),
            Allowed::FromBelow(lo, hi) => format!("[{}, {})", n(lo), n(hi)),
            Allowed::Open(lo, hi) => format!("({}, {})", n(lo), n(hi)),
            Allowed::Any(text) => text.to_string(),
        }
    }
}

/// A number as the error messages and documentation tables write it (exponent form outside
/// [1e-3, 1e5)).
pub fn show_number(f: f64) -> String {
    if f != 0.0 && (f.abs() < 1e-3 || f.abs() >= 1e5) {
        format!("{f:e}")
    } else {
        format!("{f}")
    }
}

/// A setting's value outside its allowed values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettingError {
    /// The setting (the field's name).
    pub key: &'static str,
    /// The component, for an array.
    pub index: Option<usize>,
    /// The rejected value.
    pub value: f64,
    /// What the setting accepts.
    pub allowed: Allowed,
}

impl SettingError {
    /// The key with the component index, e.g. `kp_n_per_m[1]`.
    pub fn key_with_index(&self) -> String {
        match self.index {
            Some(i) => format!("{}[{i}]", self.key),
            None => self.key.to_string(),
        }
    }
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` = {} is out of range (allowed: {})",
            self.key_with_index(),
            self.value,
            self.allowed.text()
        )
    }
}

impl std::error::Error for SettingError {}

/// A setting's value type: how it is checked against its [`Allowed`] values.
pub trait SettingValue: Clone {
    /// `Ok` if allowed, else the rejected component (index for arrays) and its value.
    fn check(&self, allowed: Allowed) -> Result<(), (Option<usize>, f64)>;
    /// The allowed values in words.
    fn allowed_text(allowed: Allowed) -> String {
        allowed.text()
    }
}

fn check_number(v: f64, allowed: Allowed) -> Result<(), (Option<usize>, f64)> {
    if allowed.contains(v) {
        Ok(())
    } else {
        Err((None, v))
    }
}

impl SettingValue for f64 {
    fn check(&self, allowed: Allowed) -> Result<(), (Option<usize>, f64)> {
        check_number(*self, allowed)
    }
}

impl SettingValue for u32 {
    fn check(&self, allowed: Allowed) -> Result<(), (Option<usize>, f64)> {
        check_number(*self as f64, allowed)
    }
}

impl SettingValue for usize {
    fn check(&self, allowed: Allowed) -> Result<(), (Option<usize>, f64)> {
        check_number(*self as f64, allowed)
    }
}

impl<const N: usize> SettingValue for [f64; N] {
    fn check(&self, allowed: Allowed) -> Result<(), (Option<usize>, f64)> {
        for (i, x) in self.iter().enumerate() {
            check_number(*x, allowed).map_err(|(_, v)| (Some(i), v))?;
        }
        Ok(())
    }
    fn allowed_text(allowed: Allowed) -> String {
        format!("{N} x {}", allowed.text())
    }
}

/// Implements [`SettingValue`] for types whose every value is allowed (`bool`, enums of
/// names): the check always passes.
#[macro_export]
macro_rules! any_setting_value {
    ($($t:ty),* $(,)?) => {$(
        impl $crate::SettingValue for $t {
            fn check(&self, _allowed: $crate::Allowed) -> Result<(), (Option<usize>, f64)> {
                Ok(())
            }
        }
    )*};
}

any_setting_value!(bool);

/// `value` checked as setting `key`.
pub fn check_setting<T: SettingValue>(
    key: &'static str,
    value: &T,
    allowed: Allowed,
) -> Result<(), SettingError> {
    value.check(allowed).map_err(|(index, value)| SettingError {
        key,
        index,
        value,
        allowed,
    })
}

/// One declared setting: its key, allowed values and meaning.
#[derive(Debug, Clone, Copy)]
pub struct Setting {
    /// The key (the field's name).
    pub key: &'static str,
    /// Its allowed values.
    pub allowed: Allowed,
    /// The allowed values in words, as its type writes them (`3 x [0, 1e5]` for an array).
    pub allowed_text: fn(Allowed) -> String,
    /// Its doc comment, as written (lines joined by spaces).
    pub doc: &'static str,
}

impl Setting {
    /// Its doc comment in one line (runs of white space made one space).
    pub fn meaning(&self) -> String {
        self.doc.split_whitespace().collect::<Vec<_>>().join(" ")
    }

    /// The allowed values in words.
    pub fn allowed_text(&self) -> String {
        (self.allowed_text)(self.allowed)
    }
}

/// The type a key is written in: the field's own, or the one after `as`.
#[doc(hidden)]
#[macro_export]
macro_rules! __setting_key_type {
    ($ty:ty) => {
        $ty
    };
    ($ty:ty, $kty:ty) => {
        $kty
    };
}

/// Declares a configuration struct with its settings (see the [module documentation](mod@crate::settings)).
#[macro_export]
macro_rules! settings {
    (
        $(#[$smeta:meta])*
        $vis:vis struct $Name:ident {
            keys $Patch:ident {
                $(
                    $(#[doc = $kdoc:literal])*
                    $kvis:vis $key:ident: $ty:ty $(as $kty:ty)? = $allowed:expr
                        $(, serde($($sattr:tt)*))?;
                )*
            }
            $(
                $(#[$ometa:meta])*
                $ovis:vis $other:ident: $oty:ty,
            )*
        }
    ) => {
        $(#[$smeta])*
        $vis struct $Name {
            $(
                $(#[doc = $kdoc])*
                $kvis $key: $ty,
            )*
            $(
                $(#[$ometa])*
                $ovis $other: $oty,
            )*
        }

        impl $Name {
            /// The settings of this struct: key, allowed values, meaning.
            pub const SETTINGS: &'static [$crate::Setting] = &[
                $( $crate::Setting {
                    key: stringify!($key),
                    allowed: $allowed,
                    allowed_text: <$crate::__setting_key_type!($ty $(, $kty)?) as $crate::SettingValue>::allowed_text,
                    doc: concat!($($kdoc, " "),*),
                }, )*
            ];

            /// Checks every setting against its allowed values; the error names the first
            /// one out of range.
            pub fn check_settings(&self) -> Result<(), $crate::SettingError> {
                $(
                    let v: $crate::__setting_key_type!($ty $(, $kty)?) =
                        ::core::convert::From::from(::core::clone::Clone::clone(&self.$key));
                    $crate::check_setting(stringify!($key), &v, $allowed)?;
                )*
                Ok(())
            }
        }

        #[doc = concat!("The settings of [`", stringify!($Name), "`], each optional: what a file \
                         sets on top of a profile's values. Its fields are the struct's.")]
        #[derive(Debug, Clone, PartialEq, Default)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
        pub struct $Patch {
            $(
                $(#[doc = $kdoc])*
                $(#[cfg_attr(feature = "serde", serde($($sattr)*))])?
                pub $key: Option<$crate::__setting_key_type!($ty $(, $kty)?)>,
            )*
        }

        impl $Patch {
            /// Sets the given keys on `target`, each checked against its allowed values
            /// first (nothing is set past the first key out of range).
            pub fn apply_to(&self, target: &mut $Name) -> Result<(), $crate::SettingError> {
                $(
                    if let Some(v) = &self.$key {
                        $crate::check_setting(stringify!($key), v, $allowed)?;
                    }
                )*
                $(
                    if let Some(v) = &self.$key {
                        target.$key = ::core::convert::From::from(::core::clone::Clone::clone(v));
                    }
                )*
                Ok(())
            }

            /// Every key set to its value in `source`.
            pub fn of(source: &$Name) -> Self {
                $Patch {
                    $( $key: Some(::core::convert::From::from(
                        ::core::clone::Clone::clone(&source.$key),
                    )), )*
                }
            }
        }
    };
}
