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
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "render failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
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
