//! Gamepads through Linux evdev (`/dev/input/event*`): any device with a South button is a
//! gamepad; its right analog trigger (ABS_RZ, or ABS_GAS on some pads) is the pedal, or the
//! digital TR2 button where there is no analog one. Devices are looked for again every few
//! seconds (hot-plug); a device that errors is dropped (unplugged), which releases the pedal.

use std::io::ErrorKind;
use std::time::{Duration, Instant};

use evdev::{AbsoluteAxisCode, Device, EventSummary, KeyCode};

use super::{PadFrame, status_line};

/// How often to look for newly plugged gamepads.
const RESCAN: Duration = Duration::from_secs(3);

/// The analog range of a trigger axis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Trigger {
    axis: AbsoluteAxisCode,
    min: i32,
    max: i32,
}

impl Trigger {
    /// 0–1 for a raw axis value.
    fn normalise(&self, v: i32) -> f64 {
        let span = f64::from(self.max) - f64::from(self.min);
        if span <= 0.0 {
            return 0.0;
        }
        ((f64::from(v) - f64::from(self.min)) / span).clamp(0.0, 1.0)
    }
}

struct Pad {
    path: std::path::PathBuf,
    device: Device,
    trigger: Option<Trigger>,
    pedal: f64,
}

/// The gamepad context.
pub struct Gamepad {
    pads: Vec<Pad>,
    scanned: Option<Instant>,
    status: String,
}

fn open_pad(path: std::path::PathBuf, device: Device) -> Option<Pad> {
    let is_pad = device
        .supported_keys()
        .is_some_and(|k| k.contains(KeyCode::BTN_SOUTH));
    if !is_pad || device.set_nonblocking(true).is_err() {
        return None;
    }
    let trigger = device.get_absinfo().ok().and_then(|infos| {
        let infos: Vec<_> = infos.collect();
        [AbsoluteAxisCode::ABS_RZ, AbsoluteAxisCode::ABS_GAS]
            .into_iter()
            .find_map(|axis| {
                infos
                    .iter()
                    .find(|(a, _)| *a == axis)
                    .map(|(_, i)| Trigger {
                        axis,
                        min: i.minimum(),
                        max: i.maximum(),
                    })
            })
    });
    Some(Pad {
        path,
        device,
        trigger,
        pedal: 0.0,
    })
}

impl Gamepad {
    /// Look for gamepads; never fails (no permission on /dev/input is "no gamepad").
    pub fn new() -> Self {
        let mut g = Self {
            pads: Vec::new(),
            scanned: None,
            status: String::new(),
        };
        g.rescan();
        g
    }

    fn rescan(&mut self) {
        self.scanned = Some(Instant::now());
        for (path, device) in evdev::enumerate() {
            if self.pads.iter().any(|p| p.path == path) {
                continue;
            }
            if let Some(p) = open_pad(path, device) {
                self.pads.push(p);
            }
        }
        self.status = status_line(self.pads.len());
    }

    /// A short status line for the UI.
    pub fn status(&self) -> &str {
        &self.status
    }

    /// Read this frame's events.
    pub fn poll(&mut self) -> PadFrame {
        if self.scanned.is_none_or(|t| t.elapsed() >= RESCAN) {
            self.rescan();
        }
        let mut out = PadFrame::default();
        self.pads.retain_mut(|pad| {
            let events = match pad.device.fetch_events() {
                Ok(events) => events.collect::<Vec<_>>(),
                Err(e) if e.kind() == ErrorKind::WouldBlock => Vec::new(),
                // Unplugged (or any other failure): forget the pad, which releases its pedal.
                Err(_) => return false,
            };
            for ev in events {
                match ev.destructure() {
                    EventSummary::Key(_, KeyCode::BTN_SOUTH, 1) => out.flip = true,
                    EventSummary::Key(_, KeyCode::BTN_START, 1) => out.pause = true,
                    EventSummary::Key(_, KeyCode::BTN_TR2, v) if pad.trigger.is_none() => {
                        pad.pedal = if v > 0 { 1.0 } else { 0.0 };
                    }
                    EventSummary::AbsoluteAxis(_, axis, v)
                        if pad.trigger.is_some_and(|t| t.axis == axis) =>
                    {
                        pad.pedal = pad.trigger.map_or(0.0, |t| t.normalise(v));
                    }
                    _ => {}
                }
            }
            out.pedal = Some(out.pedal.unwrap_or(0.0).max(pad.pedal));
            true
        });
        self.status = status_line(self.pads.len());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trigger_values_are_normalised_to_0_1_and_clamped() {
        let t = Trigger {
            axis: AbsoluteAxisCode::ABS_RZ,
            min: 0,
            max: 255,
        };
        assert_eq!(t.normalise(0), 0.0);
        assert_eq!(t.normalise(255), 1.0);
        assert!((t.normalise(51) - 0.2).abs() < 1e-12);
        assert_eq!(t.normalise(300), 1.0);
        let centred = Trigger {
            axis: AbsoluteAxisCode::ABS_GAS,
            min: -1023,
            max: 1023,
        };
        assert_eq!(centred.normalise(-1023), 0.0);
        assert_eq!(centred.normalise(0), 0.5);
        let broken = Trigger {
            min: 5,
            max: 5,
            ..t
        };
        assert_eq!(broken.normalise(5), 0.0);
    }

    #[test]
    fn no_gamepad_is_not_an_error() {
        // This machine has no gamepad (or no permission): an empty, working context.
        let mut g = Gamepad::new();
        let frame = g.poll();
        assert!(!frame.flip && !frame.pause);
        assert!(g.status().contains("gamepad"));
    }
}
