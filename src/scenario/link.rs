//! The `[link]` table: how a linked rig is reached over OpenIGTLink (`docs/link.md`). Every key is
//! also a flag of `headless` and the app. Units: mm, s.

use serde::{Deserialize, Serialize};

/// Default OpenIGTLink device name of the tracked tip pose.
pub const DEFAULT_TIP_DEVICE: &str = "NeedleTipToReference";
/// The default device name of the tracked target pose.
pub const DEFAULT_TARGET_DEVICE: &str = "TargetToReference";
/// Default device name of the robot's state.
pub const DEFAULT_BASE_DEVICE: &str = "NeedleBaseToRobot";
/// Default device name of needlesteer's commands.
pub const DEFAULT_COMMAND_DEVICE: &str = "NeedleCommand";

/// The row-major 4×4 identity.
pub const IDENTITY_4X4: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, //
    0.0, 1.0, 0.0, 0.0, //
    0.0, 0.0, 1.0, 0.0, //
    0.0, 0.0, 0.0, 1.0,
];

/// Connection of needlesteer to a tracker and a needle robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Tracker URL `igtl://HOST:PORT` (none: not linked).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracker: Option<String>,
    /// Robot URL `igtl://HOST:PORT`; the tracker's URL means one shared connection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Where to publish the estimated tip and the target (e.g. 3D Slicer), `igtl://HOST:PORT`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub publish: Option<String>,
    /// Device name of the tracked tip pose.
    #[serde(default = "default_tip_device")]
    pub tip_device: String,
    /// Device name of the tracked target pose (`TRANSFORM` or `POSITION`, e.g. a marker the
    /// tracker sees): when it arrives, the controller side steers to it and re-plans; with
    /// none, to the scenario's target.
    #[serde(default = "default_target_device")]
    pub target_device: String,
    /// Device name of the transverse ultrasound frames (OpenIGTLink `IMAGE`, e.g. PlusServer's
    /// `Image_Reference`): when set, the tip comes from these images (detection and shape fit,
    /// `[ultrasound]`'s settings) and the tracker's tip pose is not used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image_device: Option<String>,
    /// Device name of the robot's state.
    #[serde(default = "default_base_device")]
    pub base_device: String,
    /// Device name of the commands sent to the robot.
    #[serde(default = "default_command_device")]
    pub command_device: String,
    /// Row-major 4×4 rigid transform from the tracker's reference frame to the insertion frame, mm.
    #[serde(default = "identity")]
    pub reference_to_insertion: [f64; 16],
    /// Data older than this is stale, s.
    #[serde(default = "default_stale_after")]
    pub stale_after: f64,
    /// Period of the command heartbeat, s.
    #[serde(default = "default_command_period")]
    pub command_period: f64,
    /// Time allowed for a TCP connection to open, s.
    #[serde(default = "default_connect_timeout")]
    pub connect_timeout: f64,
    /// Hard limit of the insertion speed sent to the robot, mm/s.
    #[serde(default = "default_max_speed")]
    pub max_speed: f64,
    /// The tracker's known latency from acquisition to arrival, s: the estimate is predicted
    /// forward by it (with the fitted derivative) before the controller decides. 0: none.
    #[serde(default)]
    pub tracker_latency: f64,
    /// The tracker's and needlesteer's clocks are synchronised (NTP, PTP): the latency is
    /// measured once from the first samples' timestamps (arrival − acquisition, median) and
    /// compensated, instead of `tracker_latency`.
    #[serde(default)]
    pub clock_synced: bool,
}

impl Default for LinkSpec {
    fn default() -> Self {
        Self {
            tracker: None,
            robot: None,
            publish: None,
            tip_device: default_tip_device(),
            target_device: default_target_device(),
            image_device: None,
            base_device: default_base_device(),
            command_device: default_command_device(),
            reference_to_insertion: IDENTITY_4X4,
            stale_after: default_stale_after(),
            command_period: default_command_period(),
            connect_timeout: default_connect_timeout(),
            max_speed: default_max_speed(),
            tracker_latency: 0.0,
            clock_synced: false,
        }
    }
}

impl LinkSpec {
    /// True when every key has its default (the table is then left out of written scenarios).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

fn default_tip_device() -> String {
    DEFAULT_TIP_DEVICE.into()
}
fn default_target_device() -> String {
    DEFAULT_TARGET_DEVICE.into()
}
fn default_base_device() -> String {
    DEFAULT_BASE_DEVICE.into()
}
fn default_command_device() -> String {
    DEFAULT_COMMAND_DEVICE.into()
}
fn identity() -> [f64; 16] {
    IDENTITY_4X4
}
fn default_stale_after() -> f64 {
    0.25
}
fn default_command_period() -> f64 {
    0.05
}
fn default_connect_timeout() -> f64 {
    3.0
}
fn default_max_speed() -> f64 {
    10.0
}

/// An `igtl://HOST:PORT` address (the port defaults to 18944).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct IgtlUrl {
    /// Host name or address.
    pub host: String,
    /// TCP port.
    pub port: u16,
}

impl IgtlUrl {
    /// The OpenIGTLink default port.
    pub const DEFAULT_PORT: u16 = 18944;

    /// Parse `igtl://HOST[:PORT]` (an IPv6 host in brackets: `igtl://[::1]:18944`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let rest = text.strip_prefix("igtl://").ok_or_else(|| {
            format!("`{text}` is not an OpenIGTLink URL: expected igtl://HOST:PORT")
        })?;
        let rest = rest.strip_suffix('/').unwrap_or(rest);
        let (host, port) = if let Some(v6) = rest.strip_prefix('[') {
            let (h, after) = v6
                .split_once(']')
                .ok_or_else(|| format!("`{text}`: unclosed `[` in the host"))?;
            (h, after.strip_prefix(':'))
        } else {
            match rest.rsplit_once(':') {
                Some((h, p)) => (h, Some(p)),
                None => (rest, None),
            }
        };
        if host.is_empty() || host.contains(['/', ' ', '@']) {
            return Err(format!("`{text}`: the host is missing or malformed"));
        }
        let port = match port {
            None => Self::DEFAULT_PORT,
            Some(p) => match p.parse::<u16>() {
                Ok(n) if n > 0 => n,
                _ => {
                    return Err(format!(
                        "`{text}`: port `{p}` is not in the range [1, 65535]"
                    ));
                }
            },
        };
        Ok(Self {
            host: host.to_string(),
            port,
        })
    }

    /// `HOST:PORT` for a socket address lookup.
    pub fn authority(&self) -> String {
        if self.host.contains(':') {
            format!("[{}]:{}", self.host, self.port)
        } else {
            format!("{}:{}", self.host, self.port)
        }
    }
}

impl std::fmt::Display for IgtlUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "igtl://{}", self.authority())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_parse_with_and_without_port() {
        let u = IgtlUrl::parse("igtl://127.0.0.1:18945").unwrap();
        assert_eq!((u.host.as_str(), u.port), ("127.0.0.1", 18945));
        assert_eq!(IgtlUrl::parse("igtl://localhost").unwrap().port, 18944);
        let v6 = IgtlUrl::parse("igtl://[::1]:9").unwrap();
        assert_eq!(
            (v6.host.as_str(), v6.authority()),
            ("::1", "[::1]:9".into())
        );
        assert_eq!(v6.to_string(), "igtl://[::1]:9");
    }

    #[test]
    fn bad_urls_say_what_is_wrong() {
        for (bad, says) in [
            ("tcp://x:1", "igtl://HOST:PORT"),
            ("igtl://:18944", "host"),
            ("igtl://h:0", "[1, 65535]"),
            ("igtl://h:70000", "[1, 65535]"),
            ("igtl://h:-1", "[1, 65535]"),
            ("igtl://[::1", "unclosed"),
        ] {
            let e = IgtlUrl::parse(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
