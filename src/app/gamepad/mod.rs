//! A gamepad, gracefully absent: the right trigger is an analog speed pedal, South (A/✕)
//! confirms a flip, Start pauses. Unplugging mid-run releases the pedal (the insertion stops);
//! no gamepad or no gamepad support is not an error. On Linux the kernel's evdev interface is
//! read directly (no libudev, so building needs no system package); elsewhere `gilrs`.

#[cfg(target_os = "linux")]
mod evdev_pad;
#[cfg(not(target_os = "linux"))]
mod gilrs_pad;

#[cfg(target_os = "linux")]
pub use evdev_pad::Gamepad;
#[cfg(not(target_os = "linux"))]
pub use gilrs_pad::Gamepad;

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

/// The UI's status line for `connected` gamepads.
fn status_line(connected: usize) -> String {
    match connected {
        0 => "no gamepad".to_string(),
        1 => "gamepad: RT = speed pedal, A = flip, Start = pause".to_string(),
        n => format!("{n} gamepads: RT = speed pedal, A = flip, Start = pause"),
    }
}

impl Default for Gamepad {
    fn default() -> Self {
        Self::new()
    }
}
