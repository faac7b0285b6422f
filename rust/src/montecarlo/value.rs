//! A plain data tree (numbers, strings, booleans, lists, maps): the form in
//! which a study travels from Python, from a study file or to a cluster worker,
//! parsed here so that every check of a study lives in one place.

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// Most nodes (numbers, strings, lists, maps, map entries) of one study, counted
/// as the tree is read: a node reached twice (a YAML alias, a Python list held
/// twice) counts twice, so a few lines of aliases that expand into billions of
/// nodes are refused after this many instead of exhausting memory. The largest
/// sensible study (a 1000-value choice per drawn quantity) has some thousands.
pub const MAX_NODES: usize = 100_000;
/// Most bytes of text (keys and strings) of one study.
pub const MAX_TEXT_BYTES: usize = 1 << 20;
/// Deepest nesting of a study (a distribution inside a table inside the study
/// is three levels).
pub const MAX_DEPTH: usize = 16;

/// The budget of one study as it is read into a [`Value`] tree: nodes, text
/// bytes and depth, each checked as it is spent.
#[derive(Debug, Default)]
pub struct Budget {
    nodes: usize,
    bytes: usize,
}

impl Budget {
    /// Spends one node holding `text_bytes` bytes of text at nesting `depth`.
    pub fn spend(&mut self, depth: usize, text_bytes: usize) -> Result<()> {
        if depth > MAX_DEPTH {
            return Err(Error::argument(
                "study",
                "nested too deeply",
                &format!("at most {MAX_DEPTH} levels"),
            ));
        }
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return Err(Error::argument(
                "study",
                format!("more than {MAX_NODES} values"),
                "is too large (a node reached twice, as through a YAML alias, counts twice)",
            ));
        }
        self.bytes = self.bytes.saturating_add(text_bytes);
        if self.bytes > MAX_TEXT_BYTES {
            return Err(Error::argument(
                "study",
                format!("more than {MAX_TEXT_BYTES} bytes of text"),
                "is too large",
            ));
        }
        Ok(())
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_counts_nodes_bytes_and_depth() {
        let mut b = Budget::default();
        for _ in 0..MAX_NODES {
            b.spend(0, 0).expect("within");
        }
        let err = b.spend(0, 0).expect_err("one node too many");
        assert!(err.to_string().contains("100000 values"), "{err}");
        let mut b = Budget::default();
        b.spend(0, MAX_TEXT_BYTES).expect("within");
        assert!(b.spend(0, 1).is_err());
        let mut b = Budget::default();
        b.spend(MAX_DEPTH, 0).expect("within");
        assert!(b.spend(MAX_DEPTH + 1, 0).is_err());
    }
}
