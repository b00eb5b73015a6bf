//! The `needlesteer` binary.

fn main() -> std::process::ExitCode {
    ensure_runtime_dir();
    needlesteer::cli::main()
}

/// Without a desktop session (ssh, Xvfb, CI) `XDG_RUNTIME_DIR` is unset, and the Wayland client
/// library that the Vulkan and GL stacks load prints `error: XDG_RUNTIME_DIR is invalid or not
/// set in the environment.` on every start, although nothing failed (X11 or offscreen is used).
/// Point it at a private, empty directory instead, as a login session would: the Wayland
/// probe then fails quietly. A valid value is left alone.
fn ensure_runtime_dir() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        let valid = std::env::var_os("XDG_RUNTIME_DIR")
            .map(std::path::PathBuf::from)
            .is_some_and(|p| p.is_absolute() && p.is_dir());
        if valid {
            return;
        }
        let uid = std::fs::metadata("/proc/self").map_or(0, |m| m.uid());
        let dir = std::env::temp_dir().join(format!("needlesteer-runtime-{uid}"));
        let made = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        let private = std::fs::metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
        if (made.is_ok() || dir.is_dir()) && private {
            // SAFETY: called first thing in `main`, before any thread exists, so nothing reads
            // the environment concurrently.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}
