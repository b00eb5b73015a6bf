//! A gamepad through `gilrs`, gracefully absent: the right trigger is an analog speed pedal,
//! South (A/✕) confirms a flip, Start pauses. Unplugging mid-run releases the pedal (the
//! insertion stops); no gamepad or no gamepad support is not an error.

use gilrs::{Button, EventType, Gilrs};

/// What the gamepad asked for this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PadFrame {
    /// Right trigger, 0–1 (None when no gamepad is connected).
    pub pedal: Option<f64>,
    /// Confirm-flip button pressed.
    pub flip: bool,
    /// Pause button pressed.
    pub pause: bool,
}

/// The gamepad context.
pub struct Gamepad {
    gilrs: Option<Gilrs>,
    status: String,
}

impl Gamepad {
    /// Open gamepad support; never fails (the status says why there is none).
    pub fn new() -> Self {
        match Gilrs::new() {
            Ok(g) => {
                let n = g.gamepads().count();
                Self {
                    gilrs: Some(g),
                    status: format!("{n} gamepad(s)"),
                }
            }
            Err(e) => Self {
                gilrs: None,
                status: format!("no gamepad support: {e}"),
            },
        }
    }

    /// A short status line for the UI.
    pub fn status(&self) -> &str {
        &self.status
    }

    /// Read this frame's events.
    pub fn poll(&mut self) -> PadFrame {
        let Some(g) = self.gilrs.as_mut() else {
            return PadFrame::default();
        };
        let mut out = PadFrame::default();
        while let Some(ev) = g.next_event() {
            match ev.event {
                EventType::ButtonPressed(Button::South, _) => out.flip = true,
                EventType::ButtonPressed(Button::Start, _) => out.pause = true,
                _ => {}
            }
        }
        let mut connected = 0;
        for (_, pad) in g.gamepads() {
            if !pad.is_connected() {
                continue;
            }
            connected += 1;
            let v = pad
                .button_data(Button::RightTrigger2)
                .map_or(0.0, |d| d.value());
            out.pedal = Some(out.pedal.unwrap_or(0.0).max(f64::from(v).clamp(0.0, 1.0)));
        }
        self.status = match connected {
            0 => "no gamepad".to_string(),
            1 => "gamepad: RT = speed pedal, A = flip, Start = pause".to_string(),
            n => format!("{n} gamepads: RT = speed pedal, A = flip, Start = pause"),
        };
        out
    }
}

impl Default for Gamepad {
    fn default() -> Self {
        Self::new()
    }
}
