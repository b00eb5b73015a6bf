//! The `NeedleCommand` string: the complete desired state of the robot, `seq=<n> speed=<mm/s>
//! roll=<rad>`. Idempotent: the robot may apply any one it receives, in any number; the newest
//! sequence number wins.

/// One command to the needle robot.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NeedleCommand {
    /// Sequence number, increasing by one per command sent.
    pub seq: u64,
    /// Insertion speed, mm/s (≥ 0).
    pub speed: f64,
    /// Cumulative target roll angle of the needle base, rad.
    pub roll: f64,
}

impl NeedleCommand {
    /// The wire text, e.g. `seq=12 speed=2.000000 roll=3.141593`.
    pub fn to_text(&self) -> String {
        format!(
            "seq={} speed={:.6} roll={:.6}",
            self.seq, self.speed, self.roll
        )
    }

    /// Parse the wire text; the error says what is wrong. Keys must come exactly as written by
    /// [`to_text`](Self::to_text); numbers must be finite and the speed ≥ 0.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut parts = text.split_ascii_whitespace();
        let mut field = |key: &str| -> Result<&str, String> {
            let part = parts
                .next()
                .ok_or_else(|| format!("`{text}`: missing `{key}=`"))?;
            part.strip_prefix(key)
                .and_then(|v| v.strip_prefix('='))
                .ok_or_else(|| format!("`{text}`: expected `{key}=…`, found `{part}`"))
        };
        let seq = field("seq")?;
        let speed = field("speed")?;
        let roll = field("roll")?;
        if parts.next().is_some() {
            return Err(format!(
                "`{text}`: unexpected text after roll (format: seq=N speed=MM_S roll=RAD)"
            ));
        }
        let seq: u64 = seq
            .parse()
            .map_err(|_| format!("`{text}`: seq `{seq}` is not a whole number ≥ 0"))?;
        let num = |name: &str, v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{text}`: {name} `{v}` is not a finite number"))
        };
        let speed = num("speed", speed)?;
        let roll = num("roll", roll)?;
        if speed < 0.0 {
            return Err(format!(
                "`{text}`: speed {speed} is negative (allowed: ≥ 0 mm/s)"
            ));
        }
        Ok(Self { seq, speed, roll })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_round_trips() {
        let c = NeedleCommand {
            seq: 7,
            speed: 2.0,
            roll: std::f64::consts::PI,
        };
        assert_eq!(c.to_text(), "seq=7 speed=2.000000 roll=3.141593");
        let back = NeedleCommand::parse(&c.to_text()).unwrap();
        assert_eq!(back.seq, 7);
        assert!((back.roll - c.roll).abs() < 1e-6);
    }

    #[test]
    fn bad_commands_are_refused_with_a_reason() {
        for (bad, says) in [
            ("", "missing `seq=`"),
            ("seq=1 speed=2", "missing `roll=`"),
            ("seq=-1 speed=2 roll=0", "whole number"),
            ("seq=1 speed=nan roll=0", "finite"),
            ("seq=1 speed=-2 roll=0", "negative"),
            ("seq=1 roll=0 speed=2", "expected `speed=…`"),
            ("seq=1 speed=2 roll=0 extra", "unexpected"),
        ] {
            let e = NeedleCommand::parse(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
