//! Overrides of the episode parameters: a study file's `[episode]` table or
//! `--set PATH=VALUE` flags, by the names the episode records use
//! (`belief.detect_cost_base`, `sim.robot.linear_speed`, …). They are applied to any
//! serialisable parameter struct, so the crate stays ignorant of what an episode is;
//! an unknown name or a value of the wrong kind is refused before anything runs.

use crate::Error;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Episode parameters to change, as a nested TOML table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Overrides(pub toml::Table);

impl Overrides {
    /// Whether nothing is overridden.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Adds `PATH=VALUE` (a dotted path; the value in TOML syntax, a bare word read
    /// as a string), replacing an earlier value of the same path.
    pub fn set(&mut self, assignment: &str) -> Result<(), Error> {
        let bad = |why: &str| Error::Config(format!("--set `{assignment}`: {why}"));
        let (path, text) = assignment
            .split_once('=')
            .ok_or_else(|| bad("expected PATH=VALUE, e.g. belief.detect_cost_base=10"))?;
        let keys: Vec<&str> = path.trim().split('.').map(str::trim).collect();
        if keys.iter().any(|k| k.is_empty()) {
            return Err(bad("an empty name in the path"));
        }
        let value = parse_value(text.trim());
        let (last, parents) = keys.split_last().expect("split gives one key at least");
        let mut table = &mut self.0;
        for k in parents {
            let entry = table
                .entry(k.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry
                .as_table_mut()
                .ok_or_else(|| bad(&format!("`{k}` is set to a value above")))?;
        }
        table.insert(last.to_string(), value);
        Ok(())
    }

    /// `base` with these overrides; the paths in `reserved` (set by the study or the
    /// method) may not be overridden.
    pub fn apply<T: Serialize + DeserializeOwned>(
        &self,
        base: &T,
        reserved: &[&str],
    ) -> Result<T, Error> {
        let mut v = serde_json::to_value(base).expect("parameters serialise");
        let patch = serde_json::to_value(&self.0).expect("a TOML table serialises");
        merge(&mut v, &patch, "", reserved)?;
        serde_json::from_value(v).map_err(|e| Error::Config(format!("episode parameters: {e}")))
    }
}

/// A value in TOML syntax (`10`, `0.5`, `true`, `[0.1, 0.1]`, `"x"`), or else the
/// text itself as a string.
fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// Writes `patch` into `v`, checking each name and the kind of each value.
fn merge(v: &mut Value, patch: &Value, prefix: &str, reserved: &[&str]) -> Result<(), Error> {
    let (Value::Object(fields), Value::Object(changes)) = (v, patch) else {
        unreachable!("merge is called on objects")
    };
    for (key, new) in changes {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        if reserved.contains(&path.as_str()) {
            return Err(Error::Config(format!(
                "episode parameter `{path}` is set by the study or the method, not by overrides"
            )));
        }
        let Some(old) = fields.get_mut(key) else {
            let mut known: Vec<&str> = fields.keys().map(String::as_str).collect();
            known.sort_unstable();
            return Err(Error::Config(format!(
                "unknown episode parameter `{path}`; known here: {}",
                known.join(", ")
            )));
        };
        match (old.is_object(), new.is_object()) {
            (true, true) => merge(old, new, &path, reserved)?,
            _ => {
                check_kind(old, new, &path)?;
                *old = new.clone();
            }
        }
    }
    Ok(())
}

/// Refuses a value of another kind than the parameter's.
fn check_kind(old: &Value, new: &Value, path: &str) -> Result<(), Error> {
    let kind = |v: &Value| match v {
        Value::Null => "nothing",
        Value::Bool(_) => "a boolean",
        Value::Number(n) if n.is_f64() => "a number",
        Value::Number(_) => "an integer",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "a table",
    };
    let fits = match (old, new) {
        (Value::Number(o), Value::Number(n)) => o.is_f64() || !n.is_f64(),
        (Value::Null, _) => true,
        (o, n) => std::mem::discriminant(o) == std::mem::discriminant(n),
    };
    if fits {
        Ok(())
    } else {
        Err(Error::Config(format!(
            "episode parameter `{path}` is {}, got {} ({new})",
            kind(old),
            kind(new)
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Inner {
        cost: f64,
        count: usize,
        sigma: Vec<f64>,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Params {
        seed: u64,
        search: String,
        inner: Inner,
    }

    fn base() -> Params {
        Params {
            seed: 3,
            search: "astar-ff".into(),
            inner: Inner {
                cost: 1.0,
                count: 2000,
                sigma: vec![0.05, 0.05],
            },
        }
    }

    fn set(list: &[&str]) -> Result<Overrides, Error> {
        let mut o = Overrides::default();
        for a in list {
            o.set(a)?;
        }
        Ok(o)
    }

    #[test]
    fn assignments_change_only_their_parameters() {
        let o = set(&[
            "inner.cost=10",
            "inner.count = 500",
            "inner.sigma=[0.1, 0.2]",
            "search=gbfs-ff",
        ])
        .unwrap();
        let p = o.apply(&base(), &["seed"]).unwrap();
        assert_eq!(
            p,
            Params {
                seed: 3,
                search: "gbfs-ff".into(),
                inner: Inner {
                    cost: 10.0,
                    count: 500,
                    sigma: vec![0.1, 0.2]
                }
            }
        );
        // An integer is a fine value for a real parameter; the table form is the same.
        let table: Overrides = toml::from_str("[inner]\ncost = 10").unwrap();
        assert_eq!(table, set(&["inner.cost=10"]).unwrap());
    }

    #[test]
    fn unknown_names_wrong_kinds_and_reserved_paths_are_refused() {
        let err = |list: &[&str]| {
            set(list)
                .unwrap()
                .apply(&base(), &["seed"])
                .unwrap_err()
                .to_string()
        };
        assert!(err(&["inner.cots=1"])
            .contains("unknown episode parameter `inner.cots`; known here: cost, count, sigma"));
        assert!(err(&["inner.count=0.5"]).contains("`inner.count` is an integer, got a number"));
        assert!(err(&["inner.cost=yes"]).contains("`inner.cost` is a number, got a string"));
        assert!(err(&["inner=1"]).contains("`inner` is a table"));
        assert!(err(&["seed=4"]).contains("set by the study or the method"));
        assert!(set(&["no-value"]).is_err());
        assert!(set(&["inner..cost=1"]).is_err());
        assert!(set(&["search=x", "search.deep=1"]).is_err());
    }
}
