//! Sweepable scenario parameters: every numeric key of a scenario, addressed by its dotted TOML
//! key (`controller.b`, `tissue.layers[1].curvature_scale`), by its last component when that is
//! unique (`b`, `switching_threshold`, `noise`), or by an alias (`s_s`, `k0`, `v`, `y_d`).
//! Values are set on the TOML tree and the scenario is re-parsed and re-validated, so a bad value
//! is refused with the same message a scenario file would get. Units are the keys' own (mm, s, rad).

use toml::Value;

use crate::scenario::{Scenario, violations};

/// Short aliases for the paper's symbols.
pub const ALIASES: &[(&str, &str)] = &[
    ("s_s", "controller.switching_threshold"),
    ("k0", "needle.curvature"),
    ("v", "insertion.speed"),
    ("y_d", "target.deflection"),
    ("theta_star", "design.theta_max"),
];

/// Keys that exist only when set (Option fields), sweepable all the same.
const OPTIONAL_KEYS: &[&str] = &["controller.b_depth", "insertion.max_time"];

/// Keys a sweep owns itself and so may not vary.
const EXCLUDED: &[&str] = &["monte_carlo.trials", "monte_carlo.seed"];

/// A resolved parameter: its full dotted key and whether it is an integer key.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Full dotted key, e.g. `controller.switching_threshold`.
    pub key: String,
    /// True for integer keys (values must be whole numbers).
    pub integer: bool,
}

/// Every sweepable key of `sc`: (dotted key, is integer), in file order.
pub fn sweepable(sc: &Scenario) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    if let Ok(v) = Value::try_from(sc) {
        walk(&v, String::new(), &mut out);
    }
    for k in OPTIONAL_KEYS {
        if !out.iter().any(|(n, _)| n == k) {
            out.push((k.to_string(), false));
        }
    }
    out.retain(|(k, _)| !EXCLUDED.contains(&k.as_str()));
    out
}

fn walk(v: &Value, prefix: String, out: &mut Vec<(String, bool)>) {
    match v {
        Value::Table(t) => {
            for (k, child) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                walk(child, key, out);
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                walk(child, format!("{prefix}[{i}]"), out);
            }
        }
        Value::Float(_) => out.push((prefix, false)),
        Value::Integer(_) => out.push((prefix, true)),
        // "inf" rotation speed: sweepable as a number of rad/s.
        Value::String(s) if prefix == "needle.rotation_speed" && s.eq_ignore_ascii_case("inf") => {
            out.push((prefix, false))
        }
        _ => {}
    }
}

/// Resolve a user-given name to a parameter of `sc`, or an error listing the allowed names.
pub fn resolve(sc: &Scenario, name: &str) -> Result<Param, String> {
    let keys = sweepable(sc);
    let wanted = ALIASES
        .iter()
        .find(|(a, _)| *a == name)
        .map_or(name, |(_, k)| *k);
    if let Some((k, integer)) = keys.iter().find(|(k, _)| k == wanted) {
        return Ok(Param {
            key: k.clone(),
            integer: *integer,
        });
    }
    let leaf = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let matches: Vec<&(String, bool)> = keys.iter().filter(|(k, _)| leaf(k) == wanted).collect();
    match matches.as_slice() {
        [(k, integer)] => Ok(Param {
            key: k.clone(),
            integer: *integer,
        }),
        [] => Err(format!("unknown parameter `{name}`. {}", allowed_names(sc))),
        many => Err(format!(
            "parameter `{name}` is ambiguous: it could be {}; give the full key",
            many.iter()
                .map(|(k, _)| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// The allowed names, for error messages.
pub fn allowed_names(sc: &Scenario) -> String {
    let keys: Vec<String> = sweepable(sc).into_iter().map(|(k, _)| k).collect();
    let aliases: Vec<String> = ALIASES.iter().map(|(a, k)| format!("{a} = {k}")).collect();
    format!(
        "Allowed: any of {} (or the last part of a key when it is unique, e.g. `b`, `switching_threshold`); aliases: {}",
        keys.join(", "),
        aliases.join(", ")
    )
}

/// `sc` with each (parameter, value) applied, re-parsed and validated.
pub fn apply(sc: &Scenario, values: &[(&Param, f64)]) -> Result<Scenario, String> {
    let mut tree =
        Value::try_from(sc).map_err(|e| format!("cannot serialise the scenario: {e}"))?;
    for (p, v) in values {
        let value = if p.integer {
            if v.fract() != 0.0 || !v.is_finite() {
                return Err(format!("`{}` takes whole numbers, got {v}", p.key));
            }
            Value::Integer(*v as i64)
        } else {
            Value::Float(*v)
        };
        set(&mut tree, &p.key, value).map_err(|e| format!("`{}`: {e}", p.key))?;
    }
    let out: Scenario = tree
        .try_into()
        .map_err(|e: toml::de::Error| e.to_string().trim_end().to_string())?;
    let bad = violations(&out);
    if bad.is_empty() {
        Ok(out)
    } else {
        Err(bad
            .iter()
            .map(|v| format!("`{}` {}", v.key, v.message))
            .collect::<Vec<_>>()
            .join("; "))
    }
}

fn set(tree: &mut Value, key: &str, value: Value) -> Result<(), String> {
    let mut node = tree;
    let parts: Vec<&str> = key.split('.').collect();
    for (depth, part) in parts.iter().enumerate() {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .trim_end_matches(']')
                    .parse::<usize>()
                    .map_err(|_| format!("bad index in `{part}`"))?;
                (n, Some(i))
            }
            None => (*part, None),
        };
        let last = depth + 1 == parts.len();
        let table = node
            .as_table_mut()
            .ok_or_else(|| format!("`{name}` is not inside a table"))?;
        if last && index.is_none() {
            table.insert(name.to_string(), value);
            return Ok(());
        }
        let child = table
            .entry(name.to_string())
            .or_insert_with(|| Value::Table(Default::default()));
        node = match index {
            Some(i) => child
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or_else(|| format!("no element {i} in `{name}`"))?,
            None => child,
        };
    }
    Err("empty key".into())
}
