//! A plain data tree (numbers, strings, booleans, lists, maps): the form in
//! which a study travels from Python, from a study file or to a cluster worker,
//! parsed here so that every check of a study lives in one place.

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// One node of a study description.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Absent / `None` / `null`.
    Null,
    /// A boolean.
    Bool(bool),
    /// Any number (integers are carried as f64; counts are checked for integrality).
    Num(f64),
    /// A string.
    Str(String),
    /// A list.
    List(Vec<Value>),
    /// A mapping with string keys.
    Map(BTreeMap<String, Value>),
}

impl Value {
    /// Short description for error messages.
    pub fn describe(&self) -> String {
        match self {
            Value::Null => "null".into(),
            Value::Bool(b) => b.to_string(),
            Value::Num(x) => x.to_string(),
            Value::Str(s) => format!("'{s}'"),
            Value::List(items) => {
                let inner: Vec<String> = items.iter().take(6).map(Value::describe).collect();
                if items.len() > 6 {
                    format!("[{}, ...]", inner.join(", "))
                } else {
                    format!("[{}]", inner.join(", "))
                }
            }
            Value::Map(map) => {
                let keys: Vec<&str> = map.keys().map(String::as_str).take(6).collect();
                format!("{{{}}}", keys.join(", "))
            }
        }
    }

    /// The number, or an error naming `what`.
    pub fn number(&self, what: &str) -> Result<f64> {
        match self {
            Value::Num(x) => Ok(*x),
            other => Err(Error::argument(what, other.describe(), "must be a number")),
        }
    }

    /// A finite number.
    pub fn finite(&self, what: &str) -> Result<f64> {
        let x = self.number(what)?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(Error::argument(what, x, "must be finite"))
        }
    }

    /// A string.
    pub fn string(&self, what: &str) -> Result<&str> {
        match self {
            Value::Str(s) => Ok(s),
            other => Err(Error::argument(what, other.describe(), "must be a string")),
        }
    }

    /// A boolean.
    pub fn boolean(&self, what: &str) -> Result<bool> {
        match self {
            Value::Bool(b) => Ok(*b),
            other => Err(Error::argument(
                what,
                other.describe(),
                "must be true or false",
            )),
        }
    }

    /// A mapping.
    pub fn map(&self, what: &str) -> Result<&BTreeMap<String, Value>> {
        match self {
            Value::Map(m) => Ok(m),
            other => Err(Error::argument(what, other.describe(), "must be a mapping")),
        }
    }

    /// A whole number in `[lo, hi]`.
    pub fn count(&self, what: &str, lo: u64, hi: u64) -> Result<u64> {
        let x = self.number(what)?;
        if !(x.is_finite() && x.fract() == 0.0 && x >= lo as f64 && x <= hi as f64) {
            return Err(Error::argument(
                what,
                x,
                &format!("must be a whole number from {lo} to {hi}"),
            ));
        }
        Ok(x as u64)
    }
}

/// Fails on the first key of `map` not in `allowed`, naming it and the section.
pub fn check_keys(map: &BTreeMap<String, Value>, section: &str, allowed: &[&str]) -> Result<()> {
    if let Some(key) = map.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(Error::argument(
            &format!("{section} key"),
            format!("'{key}'"),
            &format!("is unknown (known: {})", allowed.join(", ")),
        ));
    }
    Ok(())
}
