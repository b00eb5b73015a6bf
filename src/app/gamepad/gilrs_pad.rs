//! Gamepads through `gilrs` (macOS, Windows and the BSDs).

use gilrs::{Button, EventType, Gilrs};

use super::{PadFrame, status_line};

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
        self.status = status_line(connected);
        out
    }
}
