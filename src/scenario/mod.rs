//! Scenarios: TOML files describing needle, tissue, insertion, target, controller and sensing.
//! Loading refuses a bad file before anything runs, naming the file, the key and the range.

mod bundled;
mod edit;
mod link;
mod model;
mod motion;
mod obstacles;
mod reach;
mod ultrasound;
mod validate;

use std::path::{Path, PathBuf};

pub use bundled::{BUNDLED, bundled, bundled_names};
pub use edit::{PLACED_RADIUS, WorldEdit, anchor};
pub use link::{
    DEFAULT_BASE_DEVICE, DEFAULT_COMMAND_DEVICE, DEFAULT_TIP_DEVICE, IDENTITY_4X4, IgtlUrl,
};
pub use model::*;
pub use reach::{Reach, entry_pose, reach, target_point};
pub use ultrasound::UltrasoundSpec;
pub use validate::{Violation, rigid_problem, violations};

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file does not exist or cannot be read.
    #[error("{file}: cannot read scenario: {reason} (bundled scenarios: {bundled})")]
    Read {
        /// The path that was tried.
        file: String,
        /// The operating system's reason.
        reason: String,
        /// Names that can be used instead of a path.
        bundled: String,
    },
    /// TOML syntax, an unknown key or a wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message, with the key and line.
        message: String,
    },
    /// Values out of range.
    #[error("{file}: invalid scenario:\n{}", .violations.iter().map(|v| format!("  `{}` {}", v.key, v.message)).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// The file.
        file: String,
        /// Each problem found.
        violations: Vec<Violation>,
    },
}

/// A scenario together with where it came from and its source text (kept so that recordings
/// and Rerun streams are self-describing).
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The parsed, validated scenario.
    pub scenario: Scenario,
    /// The TOML text it was parsed from.
    pub source: String,
    /// A path, or `bundled:<name>`.
    pub origin: String,
}

impl LoadedScenario {
    /// A short id: the bundled name, or the file's stem (`paper-set1`, `my-case`).
    pub fn id(&self) -> String {
        match self.origin.strip_prefix("bundled:") {
            Some(name) => name.to_string(),
            None => std::path::Path::new(&self.origin)
                .file_stem()
                .map_or_else(|| self.origin.clone(), |s| s.to_string_lossy().into_owned()),
        }
    }
}

impl Scenario {
    /// Parse and validate TOML text; `file` names the source in error messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let found = violations(&scenario);
        if found.is_empty() {
            Ok(scenario)
        } else {
            Err(ScenarioError::Invalid {
                file: file.to_string(),
                violations: found,
            })
        }
    }

    /// The scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

/// Load a scenario from a path, or from a bundled name such as `paper-set1`.
pub fn load(spec: &str) -> Result<LoadedScenario, ScenarioError> {
    let path = PathBuf::from(spec);
    if !path.exists() {
        let name = spec
            .trim_start_matches("bundled:")
            .trim_end_matches(".toml");
        if let Some(text) = bundled(name) {
            let origin = format!("bundled:{name}");
            let scenario = Scenario::from_toml(text, &origin)?;
            return Ok(LoadedScenario {
                scenario,
                source: text.to_string(),
                origin,
            });
        }
    }
    load_path(&path)
}

/// Load a scenario from a file path.
pub fn load_path(path: &Path) -> Result<LoadedScenario, ScenarioError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
        file: file.clone(),
        reason: e.to_string(),
        bundled: bundled_names().join(", "),
    })?;
    let scenario = Scenario::from_toml(&text, &file)?;
    Ok(LoadedScenario {
        scenario,
        source: text,
        origin: file,
    })
}
