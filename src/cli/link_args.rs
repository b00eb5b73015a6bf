//! The `[link]` table as command-line flags, flattened into `headless` (and the app): each flag
//! overrides its scenario key, then the whole table is validated like the scenario file.

use anyhow::{Result, bail};
use clap::Args;

use crate::scenario::{self, Scenario};

/// Flags of the OpenIGTLink link (`docs/link.md`); each overrides `link.<key>`.
#[derive(Debug, Clone, Default, Args)]
pub struct LinkArgs {
    /// Tracker URL igtl://HOST:PORT: run linked to a real (or `needlesteer rig`) tracker.
    #[arg(long, value_name = "URL")]
    pub tracker: Option<String>,
    /// Robot URL igtl://HOST:PORT (the tracker's URL: one shared connection; default: the tracker's).
    #[arg(long, value_name = "URL")]
    pub robot: Option<String>,
    /// Publish the estimated tip and the target to igtl://HOST:PORT (e.g. 3D Slicer's server connector).
    #[arg(long, value_name = "URL")]
    pub publish: Option<String>,
    /// Device name of the tracked tip (default NeedleTipToReference).
    #[arg(long, value_name = "NAME")]
    pub tip_device: Option<String>,
    /// Device name of the ultrasound frames (OpenIGTLink IMAGE, e.g. Image_Reference): track the
    /// tip in these images instead of the tracker's tip pose.
    #[arg(long, value_name = "NAME")]
    pub image_device: Option<String>,
    /// Device name of the robot's state (default NeedleBaseToRobot).
    #[arg(long, value_name = "NAME")]
    pub base_device: Option<String>,
    /// Device name of the commands (default NeedleCommand).
    #[arg(long, value_name = "NAME")]
    pub command_device: Option<String>,
    /// Reference-to-insertion transform: 16 numbers, row-major, comma-separated, mm.
    #[arg(long, value_name = "M11,M12,…,M44", allow_hyphen_values = true)]
    pub reference_to_insertion: Option<String>,
    /// Data older than this is stale, s (default 0.25), in (0, 10].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub stale_after: Option<f64>,
    /// Command heartbeat period, s (default 0.05), in (0, 1].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub command_period: Option<f64>,
    /// Time allowed to open a link connection, s (default 3), in (0, 60].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub link_connect_timeout: Option<f64>,
    /// Hard insertion speed limit sent to the robot, mm/s (default 10), in (0, 50].
    #[arg(long, value_name = "MM_S", allow_negative_numbers = true)]
    pub max_speed: Option<f64>,
    /// The tracker's known latency, s (default 0), in [0, 2]: decisions use the estimate
    /// predicted forward by it.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub tracker_latency: Option<f64>,
    /// The tracker's and this machine's clocks are synchronised (NTP/PTP): measure the latency
    /// from the timestamps and compensate it.
    #[arg(long)]
    pub clock_synced: bool,
    /// Fault injection for the clean-stop tests: a thread panics after this many seconds of the
    /// linked run, in (0, 86400].
    #[arg(long, value_name = "S", hide = true, allow_negative_numbers = true)]
    pub panic_after: Option<f64>,
}

impl LinkArgs {
    /// With `--panic-after S`, start a thread that panics after S seconds (the test of the
    /// clean stop on a panic in any thread).
    pub fn inject_faults(&self) -> Result<()> {
        let Some(s) = self.panic_after else {
            return Ok(());
        };
        if !(s.is_finite() && s > 0.0 && s <= 86_400.0) {
            bail!("--panic-after is {s} s, allowed range (0, 86400] s");
        }
        std::thread::Builder::new()
            .name("fault injection".into())
            .spawn(move || {
                std::thread::sleep(std::time::Duration::from_secs_f64(s));
                panic!("--panic-after {s}: injected fault");
            })?;
        Ok(())
    }

    /// True when the run is linked (a tracker is named here or in the scenario).
    pub fn linked(&self, sc: &Scenario) -> bool {
        self.tracker.is_some() || sc.link.tracker.is_some()
    }

    /// Apply the flags to `sc.link` and validate the result.
    pub fn apply(&self, sc: &mut Scenario) -> Result<()> {
        let l = &mut sc.link;
        if let Some(v) = &self.tracker {
            l.tracker = Some(v.clone());
        }
        if let Some(v) = &self.robot {
            l.robot = Some(v.clone());
        }
        if l.robot.is_none() {
            l.robot = l.tracker.clone();
        }
        if let Some(v) = &self.publish {
            l.publish = Some(v.clone());
        }
        for (flag, key) in [
            (&self.tip_device, &mut l.tip_device),
            (&self.base_device, &mut l.base_device),
            (&self.command_device, &mut l.command_device),
        ] {
            if let Some(v) = flag {
                *key = v.clone();
            }
        }
        if let Some(v) = &self.image_device {
            l.image_device = Some(v.clone());
        }
        if let Some(text) = &self.reference_to_insertion {
            l.reference_to_insertion = parse_matrix(text)?;
        }
        for (flag, key) in [
            (self.stale_after, &mut l.stale_after),
            (self.command_period, &mut l.command_period),
            (self.link_connect_timeout, &mut l.connect_timeout),
            (self.max_speed, &mut l.max_speed),
            (self.tracker_latency, &mut l.tracker_latency),
        ] {
            if let Some(v) = flag {
                *key = v;
            }
        }
        if self.clock_synced {
            l.clock_synced = true;
        }
        let found: Vec<String> = scenario::violations(sc)
            .iter()
            .filter(|v| v.key.starts_with("link."))
            .map(|v| format!("  `{}` {}", v.key, v.message))
            .collect();
        if !found.is_empty() {
            bail!("invalid link settings:\n{}", found.join("\n"));
        }
        Ok(())
    }
}

fn parse_matrix(text: &str) -> Result<[f64; 16]> {
    let values: Vec<&str> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    if values.len() != 16 {
        bail!(
            "--reference-to-insertion has {} numbers: it takes 16 (a row-major 4×4 matrix)",
            values.len()
        );
    }
    let mut m = [0.0; 16];
    for (slot, v) in m.iter_mut().zip(&values) {
        *slot = v
            .parse::<f64>()
            .map_err(|_| anyhow::anyhow!("--reference-to-insertion: `{v}` is not a number"))?;
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sc() -> Scenario {
        scenario::load("paper-set1").unwrap().scenario
    }

    #[test]
    fn flags_override_and_the_robot_defaults_to_the_tracker() {
        let mut s = sc();
        let args = LinkArgs {
            tracker: Some("igtl://127.0.0.1:18944".into()),
            max_speed: Some(4.0),
            ..LinkArgs::default()
        };
        args.apply(&mut s).unwrap();
        assert_eq!(s.link.robot.as_deref(), Some("igtl://127.0.0.1:18944"));
        assert_eq!(s.link.max_speed, 4.0);
    }

    #[test]
    fn bad_flags_name_the_key_and_the_range() {
        let cases = [
            (
                LinkArgs {
                    stale_after: Some(-1.0),
                    ..LinkArgs::default()
                },
                "link.stale_after",
            ),
            (
                LinkArgs {
                    tracker: Some("http://x".into()),
                    ..LinkArgs::default()
                },
                "igtl://HOST:PORT",
            ),
            (
                LinkArgs {
                    reference_to_insertion: Some("1,2,3".into()),
                    ..LinkArgs::default()
                },
                "takes 16",
            ),
            (
                LinkArgs {
                    tip_device: Some("a name much longer than twenty".into()),
                    ..LinkArgs::default()
                },
                "1 to 20",
            ),
        ];
        for (args, says) in cases {
            let e = args.apply(&mut sc()).unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
        }
    }
}
