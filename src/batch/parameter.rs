//! One swept parameter (`[[parameter]]` of a sweep file): a dotted key into a base config's TOML and
//! its values, listed or as an evenly spaced range, and how a value is written into a config table.

use serde::{Deserialize, Serialize};

/// Significant digits a range value is rounded to, so that `from = 0.1, to = 0.5, count = 5` gives
/// 0.3 and not 0.30000000000000004 (in configs, labels and the summary alike).
const RANGE_DIGITS: usize = 12;

/// `[[parameter]]`: `key` and either `values = [...]` or `range = { from, to, count }`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Dotted path into the base config's TOML, e.g. `links.strength_ratio`; a numeric segment indexes a
    /// list (`oedometer.phases.0.until_strain`). With `command = "deposit+oedometer"` it starts with
    /// `deposit.` or `oedometer.` (the config it goes into).
    pub key: String,
    /// The values, any TOML values (numbers, strings such as orientation modes, tables).
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// Evenly spaced numbers instead of a list.
    #[serde(default)]
    pub range: Option<Range>,
}

/// The most values a range gives: each is at least one run.
pub const MAX_RANGE_COUNT: usize = 100_000;

/// `range = { from, to, count }`: `count` evenly spaced numbers from `from` to `to`, both included.
/// Integers when `from` and `to` are TOML integers (then the spacing must be a whole number).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// First value.
    pub from: toml::Value,
    /// Last value.
    pub to: toml::Value,
    /// Number of values (>= 1; with 1, `from` must equal `to`).
    pub count: usize,
}

impl ParameterSpec {
    /// The values, checked; `origin` (the sweep file) starts the messages.
    pub fn expand(&self, origin: &str) -> Result<Vec<toml::Value>, String> {
        let name = format!("{origin}: parameter \"{}\"", self.key);
        match (&self.values, &self.range) {
            (Some(_), Some(_)) => Err(format!(
                "{name}: give values = [...] or range = {{ from, to, count }}, not both"
            )),
            (None, None) => Err(format!(
                "{name}: give values = [...] or range = {{ from, to, count }}"
            )),
            (Some(v), None) if v.is_empty() => {
                Err(format!("{name}: values is empty: list at least one value"))
            }
            (Some(v), None) => Ok(v.clone()),
            (None, Some(r)) => r.expand().map_err(|e| format!("{name}: range: {e}")),
        }
    }
}

impl Range {
    fn expand(&self) -> Result<Vec<toml::Value>, String> {
        use toml::Value::{Float, Integer};
        if self.count == 0 {
            return Err("count = 0 gives no value: count must be >= 1".into());
        }
        if self.count > MAX_RANGE_COUNT {
            return Err(format!(
                "count = {} is more than {MAX_RANGE_COUNT} values: a sweep that large is a typo (each value is a run)",
                self.count
            ));
        }
        let steps = self.count as i64 - 1;
        match (&self.from, &self.to) {
            (Integer(a), Integer(b)) => {
                if steps == 0 {
                    return if a == b {
                        Ok(vec![Integer(*a)])
                    } else {
                        Err(format!("count = 1 needs from = to (got {a} and {b})"))
                    };
                }
                if (b - a) % steps != 0 {
                    return Err(format!(
                        "integers from {a} to {b} in {} values are not evenly spaced: change count, or write from and to as floats",
                        self.count
                    ));
                }
                let step = (b - a) / steps;
                Ok((0..=steps).map(|k| Integer(a + k * step)).collect())
            }
            (from, to) => {
                let number = |v: &toml::Value, name: &str| match v {
                    Integer(i) => Ok(*i as f64),
                    Float(f) if f.is_finite() => Ok(*f),
                    other => Err(format!("{name} = {other} must be a finite number")),
                };
                let (a, b) = (number(from, "from")?, number(to, "to")?);
                if steps == 0 {
                    return if a == b {
                        Ok(vec![Float(a)])
                    } else {
                        Err(format!("count = 1 needs from = to (got {a} and {b})"))
                    };
                }
                Ok((0..=steps)
                    .map(|k| Float(rounded(a + (b - a) * k as f64 / steps as f64)))
                    .collect())
            }
        }
    }
}

fn rounded(x: f64) -> f64 {
    format!("{x:.*e}", RANGE_DIGITS - 1)
        .parse()
        .expect("a formatted float parses")
}

/// Sets `key` (dotted, see [`ParameterSpec::key`]) in `table` to `value`; lists are indexed by number.
/// A table (or list) missing on the way is copied from `defaults` (the config type's defaults as TOML)
/// before the key is set in it, so that the run gets the config the base would give with that one key
/// changed: serde would otherwise fill the new table's other keys from the table type's own defaults,
/// which can differ from the config's (the oedometer's contacts are not `ContactsConfig::default()`).
pub fn set_key(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
    defaults: &toml::Table,
) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!(
            "key \"{key}\" has an empty segment: write it like links.strength_ratio"
        ));
    }
    let mut root = toml::Value::Table(std::mem::take(table));
    let defaults = toml::Value::Table(defaults.clone());
    let r = set_in(&mut root, &parts, value, "", Some(&defaults));
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

fn set_in(
    at: &mut toml::Value,
    parts: &[&str],
    value: toml::Value,
    walked: &str,
    default: Option<&toml::Value>,
) -> Result<(), String> {
    let Some((head, rest)) = parts.split_first() else {
        *at = value;
        return Ok(());
    };
    let here = if walked.is_empty() {
        (*head).to_string()
    } else {
        format!("{walked}.{head}")
    };
    let default = default.and_then(|d| match d {
        toml::Value::Table(t) => t.get(*head),
        toml::Value::Array(a) => head.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    });
    let child = match at {
        toml::Value::Table(t) => t.entry(*head).or_insert_with(|| {
            default
                .cloned()
                .unwrap_or_else(|| toml::Value::Table(toml::Table::new()))
        }),
        toml::Value::Array(a) => {
            let n = a.len();
            let i: usize = head.parse().map_err(|_| {
                format!("{walked} is a list: index it by number ({walked}.0 ... {walked}.{n})")
            })?;
            a.get_mut(i)
                .ok_or_else(|| format!("{walked} has {n} entries: there is no {here}"))?
        }
        other => {
            return Err(format!(
                "{walked} is a {}, not a table: it has no key {head}",
                other.type_str()
            ));
        }
    };
    set_in(child, rest, value, &here, default)
}

/// A value as it appears in labels and in the summary: strings bare, everything else as TOML.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> ParameterSpec {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn ranges_are_even_rounded_and_typed() {
        let v = spec("key = \"a\"\nrange = { from = 0.1, to = 0.5, count = 5 }")
            .expand("s")
            .unwrap();
        let f: Vec<f64> = v.iter().map(|x| x.as_float().unwrap()).collect();
        assert_eq!(f, [0.1, 0.2, 0.3, 0.4, 0.5]);
        let v = spec("key = \"a\"\nrange = { from = 2, to = 8, count = 4 }")
            .expand("s")
            .unwrap();
        let i: Vec<i64> = v.iter().map(|x| x.as_integer().unwrap()).collect();
        assert_eq!(i, [2, 4, 6, 8]);
        let e = spec("key = \"a\"\nrange = { from = 1, to = 4, count = 3 }")
            .expand("s")
            .unwrap_err();
        assert!(e.contains("not evenly spaced"), "{e}");
        let e = spec("key = \"a\"\nrange = { from = 1.0, to = 4.0, count = 0 }")
            .expand("s")
            .unwrap_err();
        assert!(e.contains("s: parameter \"a\": range: count = 0"), "{e}");
        let e = spec("key = \"a\"\nrange = { from = \"x\", to = 4.0, count = 2 }")
            .expand("s")
            .unwrap_err();
        assert!(e.contains("from = \"x\" must be a finite number"), "{e}");
        let e = spec("key = \"a\"\nvalues = []").expand("s").unwrap_err();
        assert!(e.contains("values is empty"), "{e}");
        let e = spec("key = \"a\"").expand("s").unwrap_err();
        assert!(e.contains("give values"), "{e}");
    }

    #[test]
    fn keys_reach_tables_and_list_entries() {
        let mut t: toml::Table =
            toml::from_str("[oedometer]\nphases = [{ action = \"load\", until_strain = 0.3 }]\n")
                .unwrap();
        let defaults: toml::Table =
            toml::from_str("[contact.sector]\nkn = 1.0\nmu = 0.5\n[contact.wall]\nmu = 0.1\n")
                .unwrap();
        let mut set = |k: &str, v: f64| set_key(&mut t, k, v.into(), &defaults);
        set("oedometer.phases.0.until_strain", 0.1).unwrap();
        set("contact.sector.mu", 0.2).unwrap();
        let e = set("oedometer.phases.3.until_strain", 0.1).unwrap_err();
        assert!(e.contains("oedometer.phases has 1 entries"), "{e}");
        let e = set("contact.sector.mu.x", 0.1).unwrap_err();
        assert!(e.contains("contact.sector.mu is a float"), "{e}");
        let e = set("links..q", 0.1).unwrap_err();
        assert!(e.contains("empty segment"), "{e}");
        assert_eq!(
            t["oedometer"]["phases"][0]["until_strain"].as_float(),
            Some(0.1)
        );
        // The missing [contact] came from the defaults, then took the key.
        let expected: toml::Table =
            toml::from_str("[sector]\nkn = 1.0\nmu = 0.2\n[wall]\nmu = 0.1\n").unwrap();
        assert_eq!(t["contact"].as_table(), Some(&expected));
    }
}
