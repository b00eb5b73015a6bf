//! Interop with pyigtl 0.3.4 through committed fixtures
//! (tests/fixtures/igtl/make_pyigtl_fixtures.py wrote them; the constants here
//! mirror the script's).

use std::path::{Path, PathBuf};
use std::process::Command;

use needlesteer::link::igtl::*;

const TIMESTAMP: f64 = 1_700_000_000.25;
const TIMESTAMP_INEXACT: f64 = 1_700_000_123.123456;
/// Homogeneous row-major matrix from the script.
const MATRIX: [[f32; 4]; 4] = [
    [0.0, -1.0, 0.0, 10.5],
    [1.0, 0.0, 0.0, -20.25],
    [0.0, 0.0, 1.0, 300.125],
    [0.0, 0.0, 0.0, 1.0],
];
const POSITION_XYZ: [f32; 3] = [1.5, -2.5, 100.25];
const POSITION_QUAT: [f32; 4] = [0.0, 0.0, 0.6, 0.8];

fn fixture(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/igtl")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Decodes a fixture that holds exactly one frame, pushed in 7-byte chunks.
fn decode_one(name: &str) -> Decoded {
    let bytes = fixture(name);
    let mut d = Decoder::new();
    let mut out = Vec::new();
    for chunk in bytes.chunks(7) {
        d.push(chunk);
        while let Some(item) = d.next().unwrap() {
            out.push(item);
        }
    }
    assert_eq!(out.len(), 1, "{name}: {out:?}");
    assert_eq!(d.buffered(), 0);
    assert_eq!(d.stats().bytes, bytes.len() as u64);
    out.remove(0)
}

fn decode_message(name: &str) -> Message {
    match decode_one(name) {
        Decoded::Message(m) => m,
        other => panic!("{name}: {other:?}"),
    }
}

fn expected_transform() -> Transform {
    let m = MATRIX;
    Transform::from_rotation_translation(
        [
            m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1], m[0][2], m[1][2], m[2][2],
        ],
        [m[0][3], m[1][3], m[2][3]],
    )
}

fn transform_message() -> Message {
    Message {
        device_name: "NeedleTipToReference".into(),
        timestamp: Timestamp::from_secs_f64(TIMESTAMP),
        content: Content::Transform(expected_transform()),
    }
}

fn string_message(timestamp: Timestamp) -> Message {
    Message {
        device_name: "Console".into(),
        timestamp,
        content: Content::String(IgtlString::new("Hello needlesteer")),
    }
}

fn position_message() -> Message {
    Message {
        device_name: "Tracker".into(),
        timestamp: Timestamp::from_secs_f64(TIMESTAMP),
        content: Content::Position(Position {
            position: POSITION_XYZ,
            quaternion: Some(POSITION_QUAT),
        }),
    }
}

fn point_message() -> Message {
    let element = |name: &str, position, rgba, diameter| PointElement {
        name: name.into(),
        group: "Fiducial".into(),
        rgba,
        position,
        diameter,
        owner: "CT".into(),
    };
    Message {
        device_name: "Targets".into(),
        timestamp: Timestamp::from_secs_f64(TIMESTAMP),
        content: Content::Point(vec![
            element("Entry", [1.0, 2.0, 3.0], [255, 0, 0, 255], 2.0),
            element("Target", [-4.5, 5.25, 600.0], [0, 255, 0, 128], 3.5),
        ]),
    }
}

fn status_message() -> Message {
    Message {
        device_name: "Robot".into(),
        timestamp: Timestamp::from_secs_f64(TIMESTAMP),
        content: Content::Status(Status {
            code: Status::CODE_OK,
            subcode: 0,
            error_name: "OK".into(),
            message: "homed".into(),
        }),
    }
}

#[test]
fn pyigtl_transform_v1() {
    let m = decode_message("pyigtl_transform_v1.bin");
    assert_eq!(m, transform_message());
    let Content::Transform(t) = &m.content else {
        unreachable!()
    };
    assert_eq!(t.to_rows(), MATRIX);
    assert_eq!(m.timestamp, Timestamp::new(1_700_000_000, 0x4000_0000));
    // Rust's encoding of the same message is byte-identical to pyigtl's.
    assert_eq!(encode(&m).unwrap(), fixture("pyigtl_transform_v1.bin"));
}

#[test]
fn pyigtl_transform_v2_with_metadata() {
    let bytes = fixture("pyigtl_transform_v2_meta.bin");
    let header = Header::parse_slice(&bytes).unwrap();
    assert_eq!(header.version, 2);
    assert_eq!(header.body_size, 12 + 48 + (2 + 2 * 8) + (6 + 2 + 4 + 2));
    assert_eq!(
        header.crc,
        crc64(&bytes[HEADER_SIZE..]),
        "CRC covers the whole v2 body"
    );

    let parts = split_body(2, &bytes[HEADER_SIZE..]).unwrap();
    assert_eq!(
        parts.extended_header,
        Some(ExtendedHeader {
            extended_header_size: 12,
            metadata_header_size: 18,
            metadata_size: 14,
            message_id: 42,
        })
    );
    assert_eq!(parts.content.len(), 48);
    assert_eq!(
        parts.metadata,
        vec![
            MetadataEntry {
                key: "Status".into(),
                encoding: 3,
                value: "OK".into()
            },
            MetadataEntry {
                key: "Unit".into(),
                encoding: 3,
                value: "mm".into()
            },
        ]
    );

    assert_eq!(
        decode_message("pyigtl_transform_v2_meta.bin"),
        transform_message()
    );
}

#[test]
fn pyigtl_transform_v2_without_metadata() {
    let bytes = fixture("pyigtl_transform_v2_nometa.bin");
    let parts = split_body(2, &bytes[HEADER_SIZE..]).unwrap();
    let ext = parts.extended_header.unwrap();
    // pyigtl writes a 2-byte metadata header (index count 0) even without metadata.
    assert_eq!(
        (ext.metadata_header_size, ext.metadata_size, ext.message_id),
        (2, 0, 0)
    );
    assert!(parts.metadata.is_empty());
    assert_eq!(
        decode_message("pyigtl_transform_v2_nometa.bin"),
        transform_message()
    );
}

#[test]
fn pyigtl_string() {
    let m = decode_message("pyigtl_string.bin");
    assert_eq!(m, string_message(m.timestamp));
    assert!(
        (m.timestamp.as_secs_f64() - TIMESTAMP_INEXACT).abs() < 1e-6,
        "{:?}",
        m.timestamp
    );
    assert_eq!(encode(&m).unwrap(), fixture("pyigtl_string.bin"));
}

#[test]
fn pyigtl_position_spec_layouts() {
    let full = decode_message("pyigtl_position_28.bin");
    assert_eq!(full, position_message());
    assert_eq!(encode(&full).unwrap(), fixture("pyigtl_position_28.bin"));

    let q3 = decode_message("pyigtl_position_24.bin");
    let Content::Position(p) = q3.content else {
        panic!("{q3:?}")
    };
    let q = p.quaternion.unwrap();
    assert_eq!(p.position, POSITION_XYZ);
    assert_eq!(&q[..3], &POSITION_QUAT[..3]);
    assert!((q[3] - 0.8).abs() < 1e-6, "implied w = {}", q[3]);

    let only = decode_message("pyigtl_position_12.bin");
    assert_eq!(
        only.content,
        Content::Position(Position {
            position: POSITION_XYZ,
            quaternion: None
        })
    );
    assert_eq!(encode(&only).unwrap(), fixture("pyigtl_position_12.bin"));
}

#[test]
fn pyigtl_native_position_is_malformed() {
    // pyigtl 0.3.4's PositionMessage packs a 152-byte POINT-like element
    // (name, group, rgba, xyz, quaternion, diameter, owner), not the spec's
    // 12/24/28-byte POSITION; it is dropped, not misread.
    match decode_one("pyigtl_position_native.bin") {
        Decoded::Dropped(DropReason::Malformed {
            error: MalformedError::Content(ContentError::WrongSize { size: 152, .. }),
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn pyigtl_point() {
    let m = decode_message("pyigtl_point.bin");
    assert_eq!(m, point_message());
    assert_eq!(encode(&m).unwrap(), fixture("pyigtl_point.bin"));
}

#[test]
fn all_fixtures_as_one_stream() {
    let names = [
        "pyigtl_transform_v1.bin",
        "pyigtl_transform_v2_meta.bin",
        "pyigtl_transform_v2_nometa.bin",
        "pyigtl_string.bin",
        "pyigtl_position_native.bin",
        "pyigtl_position_28.bin",
        "pyigtl_position_24.bin",
        "pyigtl_position_12.bin",
        "pyigtl_point.bin",
        "pyigtl_image_u8.bin",
        "pyigtl_image_u16.bin",
    ];
    let stream: Vec<u8> = names.iter().flat_map(|n| fixture(n)).collect();
    let mut d = Decoder::new();
    d.push(&stream);
    let mut count = 0;
    while d.next().unwrap().is_some() {
        count += 1;
    }
    assert_eq!(count, names.len());
    let s = d.stats();
    assert_eq!((s.messages, s.malformed, s.crc_mismatch), (10, 1, 0));
}

/// The script's 5 × 4 frame: 0.2 mm pixels, rows toward −y, pixel (0, 0) at (−10, 15, 40) mm.
const IJK_TO_WORLD: [[f64; 4]; 3] = [
    [0.2, 0.0, 0.0, -10.0],
    [0.0, -0.2, 0.0, 15.0],
    [0.0, 0.0, 1.0, 40.0],
];

fn image_u8() -> Vec<u8> {
    (0..20u32).map(|v| ((12 * v) % 256) as u8).collect()
}

fn assert_matrix(got: &[[f64; 4]; 3]) {
    for (r, row) in got.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            assert!((v - IJK_TO_WORLD[r][c]).abs() < 1e-5, "[{r}][{c}] {got:?}");
        }
    }
}

#[test]
fn pyigtl_image_8_bit() {
    let m = decode_message("pyigtl_image_u8.bin");
    assert_eq!(m.device_name, "Image_Reference");
    let Content::Image(img) = m.content else {
        panic!("{:?}", m.content)
    };
    assert_eq!(
        (img.size, img.components, img.scalar, img.coordinate),
        ([5, 4, 1], 1, ScalarType::U8, Coordinate::Ras)
    );
    // pyigtl sends the image's centre; the decoder gives back voxel (0, 0, 0)'s position.
    assert_matrix(&img.ijk_to_world);
    assert_eq!(img.data, image_u8());
    assert_eq!(img.scalar_at(6), Some(72.0));
}

#[test]
fn pyigtl_image_16_bit_little_endian_lps() {
    let m = decode_message("pyigtl_image_u16.bin");
    let Content::Image(img) = m.content else {
        panic!("{:?}", m.content)
    };
    assert_eq!(
        (img.size, img.scalar, img.big_endian, img.coordinate),
        ([2, 3, 1], ScalarType::U16, false, Coordinate::Lps)
    );
    assert_matrix(&img.ijk_to_world);
    let values: Vec<f64> = (0..6).map(|i| img.scalar_at(i).unwrap()).collect();
    assert_eq!(values, [0.0, 1000.0, 2000.0, 40000.0, 65535.0, 7.0]);
}

fn image_message() -> Message {
    let m = IJK_TO_WORLD;
    Message {
        device_name: "Image_Reference".into(),
        timestamp: Timestamp::from_secs_f64(TIMESTAMP),
        content: Content::Image(Image::gray8(
            5,
            4,
            image_u8(),
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][3], m[1][3], m[2][3]],
        )),
    }
}

/// Writes the Rust-encoded messages that the script's `check` reads.
fn write_rust_fixtures(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let files = [
        ("rust_transform.bin", transform_message()),
        (
            "rust_string.bin",
            string_message(Timestamp::from_secs_f64(TIMESTAMP_INEXACT)),
        ),
        ("rust_point.bin", point_message()),
        ("rust_position.bin", position_message()),
        ("rust_status.bin", status_message()),
        ("rust_image.bin", image_message()),
    ];
    for (name, msg) in files {
        std::fs::write(dir.join(name), encode(&msg).unwrap()).unwrap();
    }
}

/// Rust -> pyigtl: pyigtl 0.3.4 unpacks what needlesteer writes. Needs Python with pyigtl
/// (`scripts/test.sh` installs it into `.venv`; `PYIGTL_PYTHON` names another interpreter).
#[test]
fn pyigtl_unpacks_rust_output() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var_os("PYIGTL_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    let dir = std::env::temp_dir().join(format!("igtl-rust-fixtures-{}", std::process::id()));
    write_rust_fixtures(&dir);
    let out = Command::new(&python)
        .arg(root.join("tests/fixtures/igtl/make_pyigtl_fixtures.py"))
        .arg("check")
        .arg(&dir)
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", python.display()));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "pyigtl check failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
