//! [`Options`] as flat `name = value` settings: the form of a scenario's
//! `[solver]` section and of Python's keyword arguments.
//!
//! Each setting is read on its own first, so that every wrong one is
//! reported, by name, with a message that says what was expected; then all
//! are read together. The names, types and defaults are those of the
//! option structs (through serde), not a second list.
//!
//! ```
//! use satcons_core::ode::{Options, Setting};
//! let o = Options::from_settings([("max_step", Setting::Float(0.5)), ("max_steps", Setting::Int(7))])
//!     .unwrap();
//! assert_eq!((o.step.max_step, o.limits.max_steps), (Some(0.5), 7));
//! let bad = Options::from_settings([("max_steps", Setting::Float(1.5)), ("shiny", Setting::Bool(true))])
//!     .unwrap_err();
//! assert_eq!(bad[0].name, "max_steps");
//! assert!(bad[1].message.contains("shiny"));
//! ```

use std::fmt;

use serde::de::value::{MapDeserializer, SeqDeserializer};
use serde::de::{self, IntoDeserializer, Visitor};
use serde::Deserialize;

use super::Options;

/// One setting's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Setting {
    /// `true` / `false`.
    Bool(bool),
    /// A whole number.
    Int(i64),
    /// A real number.
    Float(f64),
    /// Text.
    Str(String),
    /// A list of real numbers (per-component tolerances).
    List(Vec<f64>),
}

/// What is wrong with one setting.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingProblem {
    /// The setting's name (empty for a problem of the whole set).
    pub name: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SettingProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// The error serde reports through, with messages in plain words.
#[derive(Debug)]
struct Problem {
    message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Problem {}

impl de::Error for Problem {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Problem {
            message: msg.to_string(),
        }
    }

    fn invalid_type(got: de::Unexpected, expected: &dyn de::Expected) -> Self {
        // serde names the float type as Rust spells it.
        let expected = match expected.to_string() {
            e if e == "f64" => "a real number".to_string(),
            e if e.starts_with("enum ") => {
                "the name of one of its choices, as a string".to_string()
            }
            e => e,
        };
        Self::custom(format_args!("expected {expected}, not {got}"))
    }
}

/// A setting as serde reads it.
struct Reader(Setting);

impl<'de> IntoDeserializer<'de, Problem> for Reader {
    type Deserializer = Self;
    fn into_deserializer(self) -> Self {
        self
    }
}

impl<'de> de::Deserializer<'de> for Reader {
    type Error = Problem;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Problem> {
        match self.0 {
            Setting::Bool(b) => v.visit_bool(b),
            Setting::Int(i) => v.visit_i64(i),
            Setting::Float(x) => v.visit_f64(x),
            Setting::Str(s) => v.visit_string(s),
            Setting::List(xs) => v.visit_seq(SeqDeserializer::new(xs.into_iter())),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Problem> {
        v.visit_some(self)
    }

    /// A choice among names (`method = "dopri5"`) is a string.
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Problem> {
        match self.0 {
            Setting::Str(s) => v.visit_enum(s.into_deserializer()),
            other => Reader(other).deserialize_any(v),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct newtype_struct seq tuple
        tuple_struct map struct identifier ignored_any
    }
}

impl Options {
    /// Options from flat settings, the defaults for every setting not given.
    ///
    /// # Errors
    /// Every setting that is unknown or of the wrong type, each named. The
    /// values' ranges are checked by [`Options::validate`].
    pub fn from_settings<K: Into<String>>(
        settings: impl IntoIterator<Item = (K, Setting)>,
    ) -> Result<Options, Vec<SettingProblem>> {
        let settings: Vec<(String, Setting)> =
            settings.into_iter().map(|(k, v)| (k.into(), v)).collect();
        let read = |pairs: Vec<(String, Setting)>| {
            let pairs = pairs.into_iter().map(|(k, v)| (k, Reader(v)));
            Options::deserialize(MapDeserializer::<_, Problem>::new(pairs))
        };
        let problems: Vec<SettingProblem> = settings
            .iter()
            .filter_map(|(name, value)| {
                let e = read(vec![(name.clone(), value.clone())]).err()?;
                Some(SettingProblem {
                    name: name.clone(),
                    message: e.message,
                })
            })
            .collect();
        if !problems.is_empty() {
            return Err(problems);
        }
        read(settings).map_err(|e| {
            vec![SettingProblem {
                name: String::new(),
                message: e.message,
            }]
        })
    }
}
