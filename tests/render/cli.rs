//! The `render` subcommand end to end: a PNG at --at-depth, and clear errors for bad sizes.
#![cfg(feature = "render")]

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_needlesteer"))
}

#[test]
fn renders_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frame.png");
    let o = bin()
        .args([
            "render",
            "--scenario",
            "paper-set1",
            "--at-depth",
            "60",
            "--size",
            "320x180",
            "--view",
            "top",
            "--out",
        ])
        .arg(&out)
        // As on a machine without a desktop session.
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "render failed: {stderr}");
    // Harmless platform noise must not reach the user as an error.
    assert!(!stderr.contains("error"), "{stderr}");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), (320, 180));
    assert!(String::from_utf8_lossy(&o.stdout).contains("depth 60.0 mm"));
}

#[test]
fn bad_sizes_and_flags_are_clear_errors() {
    for (args, needle) in [
        (vec!["--size", "0x0"], "--size"),
        (vec!["--size", "garbage"], "--size"),
        (vec!["--size", "1280x"], "--size"),
        (vec!["--at-depth", "500"], "--at-depth"),
        // A negative number is a value with a range message, not an unknown argument.
        (vec!["--at-depth", "-5"], "must be between 0"),
        (vec!["--exaggerate", "0"], "--exaggerate"),
    ] {
        let o = bin()
            .arg("render")
            .args(&args)
            .args(["--out", "/nonexistent/x.png"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?} should fail with exit 2");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(needle),
            "{args:?}: error should name {needle}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    }
}

#[test]
fn an_unwritable_output_names_the_file_and_its_cause_once() {
    let o = bin()
        .args(["render", "--scenario", "paper-set1", "--size", "64x36"])
        .args(["--out", "/nonexistent/dir/x.png"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/nonexistent/dir/x.png"), "{err}");
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}
