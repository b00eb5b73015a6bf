//! An exercise: a scenario (a bundled one or a file, with keys changed), who flips, the rule an
//! attempt must meet to pass, and a short text for the trainee. Written as TOML:
//!
//! ```toml
//! [exercise]
//! id = "off-centre"
//! title = "A target off the centre line"
//! text = "The target sits 3 mm above the straight line: let the controller bend toward it."
//! order = 2
//! base = "paper-set1"        # a bundled scenario, or a path relative to this file
//! mode = "automatic"         # "automatic" | "advisory" | "manual": who flips
//!
//! [exercise.pass]
//! error_mm = 1.0             # |targeting error| at most this (the target hit)
//! max_rotations = 12         # optional
//!
//! [scenario]                 # optional: keys of the base scenario changed
//! target.deflection = 3.0
//! ```
//!
//! The scenario with the changes is validated like any scenario file: a bad key or value names
//! the exercise's file, the key and the allowed range.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::scenario::{LoadedScenario, Scenario};
use crate::steering::Authority;

/// The `[exercise]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExerciseSpec {
    /// Its identifier (`--exercise ID`): letters, digits, `-` and `_`.
    pub id: String,
    /// A short title.
    pub title: String,
    /// What the trainee reads before starting.
    pub text: String,
    /// Its place in the curriculum (lower first).
    #[serde(default)]
    pub order: u32,
    /// The scenario it starts from: a bundled name or a path relative to the exercise's file.
    pub base: String,
    /// Who flips the bevel.
    #[serde(default)]
    pub mode: Authority,
    /// What an attempt must meet to pass.
    pub pass: PassRule,
}

/// What an attempt must meet to pass. Every bound given must hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassRule {
    /// The target hit: |targeting error| at most this, mm (0, 20].
    pub error_mm: f64,
    /// Most rotations (flips).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rotations: Option<u32>,
    /// Most tissue damage, mm².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_damage_mm2: Option<f64>,
    /// Most elapsed time, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_elapsed_s: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExerciseFile {
    exercise: ExerciseSpec,
    #[serde(default)]
    scenario: Option<toml::Table>,
}

/// A loaded exercise: its spec, its scenario with the changes made, and the hash that tells a
/// changed exercise from the one before.
#[derive(Debug, Clone)]
pub struct Exercise {
    /// The `[exercise]` table.
    pub spec: ExerciseSpec,
    /// The scenario the trainee steers in.
    pub loaded: LoadedScenario,
    /// Where it came from: `bundled:<id>` or its path.
    pub origin: String,
    /// CRC-64 of the scenario text and the pass rule, hex: equal while the exercise is the same.
    pub hash: String,
}

/// Why an exercise could not be loaded: the file and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct ExerciseError {
    /// The exercise's file (or `bundled:<id>`).
    pub file: String,
    /// What is wrong, and what is allowed.
    pub message: String,
}

impl Exercise {
    /// Parse an exercise's TOML `text` from `file`; `dir` resolves a relative `base` path.
    pub fn from_toml(text: &str, file: &str, dir: Option<&Path>) -> Result<Self, ExerciseError> {
        let fail = |message: String| ExerciseError {
            file: file.to_string(),
            message,
        };
        let parsed: ExerciseFile =
            toml::from_str(text).map_err(|e| fail(e.to_string().trim_end().to_string()))?;
        let spec = parsed.exercise;
        check_spec(&spec).map_err(fail)?;
        let base = resolve_base(&spec.base, dir);
        let base = crate::scenario::load(&base)
            .map_err(|e| fail(format!("`exercise.base` = {:?}: {e}", spec.base)))?;
        let mut value: toml::Table = toml::from_str(&base.source)
            .map_err(|e| fail(format!("the base scenario does not parse: {e}")))?;
        if let Some(changes) = parsed.scenario {
            merge(&mut value, changes);
        }
        let source = toml::to_string_pretty(&value)
            .map_err(|e| fail(format!("the scenario cannot be written: {e}")))?;
        let scenario = Scenario::from_toml(&source, &format!("[scenario] over {}", spec.base))
            .map_err(|e| fail(e.to_string()))?;
        let hash = {
            let crc = crc::Crc::<u64>::new(&crc::CRC_64_ECMA_182);
            let mut d = crc.digest();
            d.update(source.as_bytes());
            d.update(format!("{:?}{:?}", spec.pass, spec.mode).as_bytes());
            format!("{:016x}", d.finalize())
        };
        Ok(Self {
            loaded: LoadedScenario {
                scenario,
                source,
                origin: format!("{file} (exercise {})", spec.id),
            },
            origin: file.to_string(),
            spec,
            hash,
        })
    }

    /// Load an exercise file.
    pub fn load_path(path: &Path) -> Result<Self, ExerciseError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ExerciseError {
            file: file.clone(),
            message: format!("cannot read it: {e}"),
        })?;
        Self::from_toml(&text, &file, path.parent())
    }

    /// Whether `score` passes.
    pub fn passes(&self, score: &super::Score) -> bool {
        let p = &self.spec.pass;
        score.reached
            && score.error_mm.abs() <= p.error_mm
            && p.max_rotations.is_none_or(|m| score.rotations <= m)
            && p.max_damage_mm2
                .is_none_or(|m| score.tissue_damage_mm2 <= m)
            && p.max_elapsed_s.is_none_or(|m| score.elapsed_s <= m)
            && !score.margin_entered
    }

    /// The pass rule in words: "|e| ≤ 1.0 mm, ≤ 12 rotations".
    pub fn pass_text(&self) -> String {
        let p = &self.spec.pass;
        let mut parts = vec![format!("|e| ≤ {:.1} mm", p.error_mm)];
        if let Some(m) = p.max_rotations {
            parts.push(format!("≤ {m} rotations"));
        }
        if let Some(m) = p.max_damage_mm2 {
            parts.push(format!("damage ≤ {m:.0} mm²"));
        }
        if let Some(m) = p.max_elapsed_s {
            parts.push(format!("≤ {m:.0} s"));
        }
        if !self.loaded.scenario.obstacles.is_empty() {
            parts.push("no margin entered".into());
        }
        parts.join(", ")
    }
}

fn resolve_base(base: &str, dir: Option<&Path>) -> String {
    match dir {
        Some(d) if !crate::scenario::bundled_names().contains(&base) => {
            let p = PathBuf::from(base);
            if p.is_absolute() {
                base.to_string()
            } else {
                d.join(p).display().to_string()
            }
        }
        _ => base.to_string(),
    }
}

fn check_spec(spec: &ExerciseSpec) -> Result<(), String> {
    let id_ok = !spec.id.is_empty()
        && spec.id.len() <= 64
        && spec
            .id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if !id_ok {
        return Err(format!(
            "`exercise.id` = {:?}: 1 to 64 letters, digits, `-` or `_`",
            spec.id
        ));
    }
    if spec.title.trim().is_empty() {
        return Err("`exercise.title` is empty: give the trainee a title".into());
    }
    let p = &spec.pass;
    if !(p.error_mm > 0.0 && p.error_mm <= 20.0) {
        return Err(format!(
            "`exercise.pass.error_mm` = {}: must be in (0, 20] mm",
            p.error_mm
        ));
    }
    if let Some(d) = p.max_damage_mm2
        && !(d > 0.0 && d.is_finite())
    {
        return Err(format!(
            "`exercise.pass.max_damage_mm2` = {d}: must be positive and finite"
        ));
    }
    if let Some(t) = p.max_elapsed_s
        && !(t > 0.0 && t.is_finite())
    {
        return Err(format!(
            "`exercise.pass.max_elapsed_s` = {t}: must be positive and finite"
        ));
    }
    Ok(())
}

/// Merge `changes` into `into`: tables key by key, anything else replaced.
fn merge(into: &mut toml::Table, changes: toml::Table) {
    for (k, v) in changes {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}
