//! `needlesteer scenarios`: list or print the bundled scenarios.

use anyhow::Result;
use clap::Args;

use crate::scenario::{BUNDLED, Scenario};

/// Arguments of `scenarios`.
#[derive(Debug, Args)]
pub struct ScenariosArgs {
    /// Print this scenario's TOML instead of the list.
    #[arg(long)]
    pub show: Option<String>,
}

/// Run `scenarios`.
pub fn scenarios(args: ScenariosArgs) -> Result<()> {
    if let Some(name) = args.show {
        let text = crate::scenario::bundled(&name).ok_or_else(|| {
            anyhow::anyhow!(
                "no bundled scenario named {name:?} (available: {})",
                crate::scenario::bundled_names().join(", ")
            )
        })?;
        print!("{text}");
        return Ok(());
    }
    println!("Bundled scenarios (use the name wherever a scenario file is expected):");
    for (name, text) in BUNDLED {
        let title = Scenario::from_toml(text, name)
            .map(|s| s.name)
            .unwrap_or_else(|e| format!("INVALID: {e}"));
        println!("  {name:<26} {title}");
    }
    Ok(())
}
