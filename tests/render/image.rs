//! The received ultrasound frame (`link.image_device`) in the 3D scene: an OpenIGTLink IMAGE
//! put through the wire codec and the link's frame mapping (`link.reference_to_insertion`) is
//! drawn where its own IJK-to-world matrix puts it, so a wrong probe calibration shows as a
//! shifted frame. Set `NEEDLESTEER_TEST_PNG_DIR` to keep the renders as PNG files.
#![cfg(feature = "render")]

use std::f64::consts::FRAC_PI_2;

use glam::{DVec3, Vec2};
use needlesteer::insertion;
use needlesteer::link::Frames;
use needlesteer::link::igtl::{Content, Image, encode_content};
use needlesteer::link::image_frame::{image_of_gray, transverse_frame};
use needlesteer::render::{Camera, Offscreen, RenderOptions, ViewPreset};
use needlesteer::scenario::{self, UltrasoundSpec};
use needlesteer::scene::{ImagePixels, SceneSnapshot, SceneStatic, UltrasoundImage};
use needlesteer::sensing::image::TransverseFrame;
use needlesteer::sensing::image::bmode::{PlaneContent, Window, synthesize};

const W: u32 = 640;
const H: u32 = 360;

/// Frame size (pixels) and pixel size (mm) of the test frame, and its plane's depth.
const COLS: u16 = 64;
const ROWS: u16 = 48;
const PIXEL: f64 = 0.1;
const PLANE_Z: f64 = 50.0;
/// The bright spot: 5 × 5 pixels centred on this pixel (column, row).
const SPOT: [u16; 2] = [17, 37];

/// Reference → insertion: a quarter turn about x and a shift (so the matrix is really used),
/// plus `dx` mm along the insertion frame's x (a wrong calibration).
fn frames(dx: f64) -> Frames {
    Frames::from_row_major(&[
        1.0,
        0.0,
        0.0,
        4.0 + dx,
        0.0,
        0.0,
        -1.0,
        0.0,
        0.0,
        1.0,
        0.0,
        10.0,
        0.0,
        0.0,
        0.0,
        1.0,
    ])
    .expect("rigid")
}

/// The frame's placement in the insertion frame (with the true calibration): columns along
/// +x, rows along −y, centred on the axis at `PLANE_Z`.
fn placement() -> (DVec3, DVec3, DVec3) {
    let origin = DVec3::new(
        -0.5 * (f64::from(COLS) - 1.0) * PIXEL,
        0.5 * (f64::from(ROWS) - 1.0) * PIXEL,
        PLANE_Z,
    );
    (
        origin,
        DVec3::new(PIXEL, 0.0, 0.0),
        DVec3::new(0.0, -PIXEL, 0.0),
    )
}

/// The IMAGE a tracker sends (in its reference frame) for a dark frame with the bright spot.
fn spot_image() -> Image {
    let mut gray = vec![20u8; usize::from(COLS) * usize::from(ROWS)];
    for r in SPOT[1] - 2..=SPOT[1] + 2 {
        for c in SPOT[0] - 2..=SPOT[0] + 2 {
            gray[usize::from(r) * usize::from(COLS) + usize::from(c)] = 255;
        }
    }
    let f = frames(0.0);
    let (origin, col, row) = placement();
    Image::gray8(
        COLS,
        ROWS,
        gray,
        f.direction_to_reference(col).to_array(),
        f.direction_to_reference(row).to_array(),
        f.to_reference(origin).to_array(),
    )
}

/// `image` over the wire and into the insertion frame through `frames`, as the link does.
fn receive(image: &Image, frames: &Frames, spec: &UltrasoundSpec) -> TransverseFrame {
    let bytes = encode_content(&Content::Image(image.clone())).expect("encodes");
    let Some(Ok(Content::Image(decoded))) = Content::decode("IMAGE", &bytes) else {
        panic!("the IMAGE does not decode");
    };
    transverse_frame(&decoded, frames, spec).expect("a 2D frame")
}

fn offscreen() -> Offscreen {
    match Offscreen::new([W, H]) {
        Ok(o) => o,
        Err(e) => panic!(
            "no graphics adapter for the render tests: {e}\n(software Vulkan: apt-get install \
             mesa-vulkan-drivers libvulkan1; scripts/test.sh installs them)"
        ),
    }
}

/// Looking along +z from behind the entry point, orthographic, centred on the plane.
fn face_on() -> Camera {
    Camera {
        target: DVec3::new(0.0, 0.0, PLANE_Z),
        yaw: -FRAC_PI_2 as f32,
        pitch: 0.0,
        distance: 150.0,
        orthographic: true,
        ..Camera::default()
    }
}

fn keep_png(off: &Offscreen, name: &str) {
    if let Some(dir) = std::env::var_os("NEEDLESTEER_TEST_PNG_DIR") {
        let path = std::path::Path::new(&dir).join(name);
        off.save_png(&path).expect("write the PNG");
        eprintln!("wrote {}", path.display());
    }
}

fn min_channel(px: &[u8]) -> u8 {
    px[0].min(px[1]).min(px[2])
}

/// Centroid (pixels, y down) and count of the pixels that are white with the frame and were
/// not without it (the tissue's tint has a blue channel below 215, a white spot above 230).
fn bright_spot(with: &[u8], without: &[u8]) -> (Vec2, usize) {
    let (mut sum, mut n) = (Vec2::ZERO, 0);
    for (i, (a, b)) in with.chunks(4).zip(without.chunks(4)).enumerate() {
        if min_channel(a) > 230 && min_channel(b) < 215 {
            sum += Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
            n += 1;
        }
    }
    (sum / n.max(1) as f32, n)
}

#[test]
fn a_received_frame_is_drawn_where_its_matrix_puts_it_and_a_wrong_calibration_shifts_it() {
    let sc = scenario::load("paper-set1").expect("bundled").scenario;
    let spec = sc.ultrasound.clone();
    let scene = SceneStatic::from_scenario(&sc);
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, 60.0);
    let base = SceneSnapshot {
        ultrasound_center: DVec3::new(0.0, 0.0, PLANE_Z),
        ..session.snapshot(&scene, &path.points)
    };
    assert!(base.image.is_none(), "paper-set1 has no image tracker");
    let image = spot_image();
    let right = receive(&image, &frames(0.0), &spec);
    let wrong = receive(&image, &frames(3.0), &spec);
    let spot_px = [f64::from(SPOT[0]), f64::from(SPOT[1])];
    let (origin, col, row) = placement();
    let spot = origin + spot_px[0] * col + spot_px[1] * row;
    assert!((right.point_at(spot_px[0], spot_px[1]) - spot).length() < 1e-3);
    assert!(
        (wrong.point_at(spot_px[0], spot_px[1]) - (spot + DVec3::X * 3.0)).length() < 1e-3,
        "the wrong calibration puts the spot 3 mm along x"
    );
    let options = RenderOptions::default();
    let camera = face_on();
    let mut off = offscreen();
    let mut draw = |frame: Option<(u64, &TransverseFrame)>, name: &str| {
        let snapshot = SceneSnapshot {
            image: frame.map(|(index, f)| {
                UltrasoundImage::of_frame(
                    index,
                    f,
                    ImagePixels::Amplitudes {
                        values: &f.values,
                        spec: &spec,
                    },
                )
            }),
            ..base.clone()
        };
        off.render(&snapshot, &camera, &options).expect("render");
        keep_png(&off, name);
        (
            off.read_rgba().expect("read back"),
            off.renderer().ultrasound_uploads(),
        )
    };
    let (without, uploads0) = draw(None, "received-none.png");
    let (with_right, uploads1) = draw(Some((1, &right)), "received-right.png");
    let (again, uploads2) = draw(Some((1, &right)), "received-right-again.png");
    let (with_wrong, uploads3) = draw(Some((2, &wrong)), "received-wrong.png");
    assert_eq!(
        (uploads0, uploads1, uploads2, uploads3),
        (0, 1, 1, 2),
        "a frame is uploaded once, a new index again"
    );
    assert!(again == with_right, "the same frame draws the same picture");

    // The spot lies where the camera projects its world position (the display transform of the
    // needle, ×10 in x and y).
    let size = [W, H];
    let expect_right = camera.project(spot, size, &options).expect("in view");
    let expect_wrong = camera
        .project(spot + DVec3::X * 3.0, size, &options)
        .expect("in view");
    let (seen_right, n_right) = bright_spot(&with_right, &without);
    let (seen_wrong, n_wrong) = bright_spot(&with_wrong, &without);
    // 0.5 mm × 10 across, about 3.8 px per display unit: some 19 × 19 px.
    for (n, seen, expect) in [
        (n_right, seen_right, expect_right),
        (n_wrong, seen_wrong, expect_wrong),
    ] {
        assert!((150..800).contains(&n), "{n} bright pixels at {seen}");
        assert!(
            seen.distance(expect) < 3.0,
            "the spot is drawn at {seen}, its position projects to {expect}"
        );
    }
    // The wrong calibration moves it 3 mm (30 display units) across the screen.
    let moved = seen_wrong - seen_right;
    let expected = expect_wrong - expect_right;
    assert!(expected.length() > 60.0, "{expected}");
    assert!(
        (moved - expected).length() < 3.0,
        "moved {moved}, expected {expected}"
    );
    // Nothing bright of the right frame remains where the wrong one is drawn, and vice versa.
    let near = |img: &[u8], p: Vec2| {
        let i = ((p.y as u32) * W + p.x as u32) as usize * 4;
        min_channel(&img[i..i + 4])
    };
    assert!(near(&with_right, seen_wrong) < 215 && near(&with_wrong, seen_right) < 215);
}

#[test]
fn a_tilted_calibration_tilts_the_drawn_frame() {
    // In the side view (y–z, orthographic, looking along x) a transverse frame is seen edge on:
    // it covers no area. A calibration turned 30° about y turns its columns out of the x axis,
    // and the frame becomes a band as deep as the columns' z reach, where its corners project.
    let sc = scenario::load("paper-set1").expect("bundled").scenario;
    let spec = sc.ultrasound.clone();
    let scene = SceneStatic::from_scenario(&sc);
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, 60.0);
    let base = session.snapshot(&scene, &path.points);
    let options = RenderOptions {
        exaggeration: 1.0,
        ..RenderOptions::default()
    };
    let camera = Camera::preset_with(ViewPreset::Side, &scene, &options);
    let bright = vec![255u8; usize::from(COLS) * usize::from(ROWS)];
    let (origin, col, row) = placement();
    let id = Frames::from_row_major(&needlesteer::scenario::IDENTITY_4X4).expect("rigid");
    let mut off = offscreen();
    off.render(&base, &camera, &options).expect("render");
    let without = off.read_rgba().expect("read back");
    let mut band = |turn: f64| {
        // A frame of 0.2 mm pixels (12.8 × 9.6 mm), turned about y through its centre.
        let (s, c) = turn.sin_cos();
        let rot = |v: DVec3| DVec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
        let centre = origin + 0.5 * (f64::from(COLS) - 1.0) * col;
        let img = Image::gray8(
            COLS,
            ROWS,
            bright.clone(),
            rot(col * 2.0).to_array(),
            (row * 2.0).to_array(),
            (centre + rot(origin - centre) * 2.0).to_array(),
        );
        let frame = receive(&img, &id, &spec);
        let view = UltrasoundImage::of_frame(1, &frame, ImagePixels::Gray8(&bright));
        let snapshot = SceneSnapshot {
            image: Some(view),
            ..base.clone()
        };
        off.render(&snapshot, &camera, &options).expect("render");
        keep_png(
            &off,
            &format!("received-side-{:.0}deg.png", turn.to_degrees()),
        );
        let px = off.read_rgba().expect("read back");
        // Screen columns of the pixels the white frame turned white.
        let xs: Vec<u32> = px
            .chunks(4)
            .zip(without.chunks(4))
            .enumerate()
            .filter(|(_, (p, q))| min_channel(p) > 230 && min_channel(q) < 215)
            .map(|(i, _)| i as u32 % W)
            .collect();
        let seen = xs
            .iter()
            .min()
            .zip(xs.iter().max())
            .map(|(&a, &b)| [a as f32, b as f32 + 1.0]);
        let corners = view.placement.corners(view.width, view.height);
        let projected: Vec<f32> = corners
            .iter()
            .filter_map(|&p| camera.project(p, [W, H], &options))
            .map(|p| p.x)
            .collect();
        let expect = [
            projected.iter().copied().fold(f32::INFINITY, f32::min),
            projected.iter().copied().fold(f32::NEG_INFINITY, f32::max),
        ];
        (seen, expect, xs.len())
    };
    let (straight, _, n) = band(0.0);
    assert!(
        straight.is_none_or(|[a, b]| b - a <= 2.0),
        "an untilted frame is edge on: {straight:?}, {n} pixels"
    );
    let (tilted, expect, n) = band(30f64.to_radians());
    let [a, b] = tilted.expect("the tilted frame is drawn");
    // 12.8 mm × sin 30°: 6.4 mm of depth, about 3.8 px per mm in this view.
    assert!(expect[1] - expect[0] > 20.0, "{expect:?}");
    assert!(
        (a - expect[0]).abs() < 2.5 && (b - expect[1]).abs() < 2.5,
        "the tilted frame covers screen x {a}..{b}, its corners project to {expect:?} ({n} px)"
    );
}

#[test]
fn a_synthetic_probe_frame_over_the_link_lies_on_the_needle_unless_miscalibrated() {
    // The rig's path: the synthetic probe's displayed frame at the needle's true cross-section,
    // sent in the reference frame (`image_of_gray`) and received with the right and a wrong
    // calibration. A picture to look at (NEEDLESTEER_TEST_PNG_DIR); the pixels differ.
    let sc = scenario::load("paper-set1").expect("bundled").scenario;
    let p = UltrasoundSpec::default();
    let scene = SceneStatic::from_scenario(&sc);
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, 80.0);
    let plane_z = 70.0;
    let at = path
        .points
        .iter()
        .min_by(|a, b| {
            (a.position.z - plane_z)
                .abs()
                .total_cmp(&(b.position.z - plane_z).abs())
        })
        .map(|q| q.position)
        .unwrap_or_default();
    let content = PlaneContent {
        needle: Some([at.x, at.y]),
        echogenicity: 1.0,
    };
    let env = synthesize(&p, 7, 3, &content, Window::full(&p));
    let truth = frames(0.0);
    let image = image_of_gray(env.to_gray8(&p), plane_z, &p, &truth).expect("fits an IMAGE");
    let options = RenderOptions::default();
    let camera = Camera::preset_with(ViewPreset::AlongNeedle, &scene, &options);
    let base = SceneSnapshot {
        ultrasound_center: DVec3::new(0.0, 0.0, plane_z),
        ..session.snapshot(&scene, &path.points)
    };
    let mut off = offscreen();
    let mut pictures = Vec::new();
    for (i, (dx, name)) in [
        (0.0, "received-probe-right.png"),
        (2.0, "received-probe-wrong.png"),
    ]
    .into_iter()
    .enumerate()
    {
        let frame = receive(&image, &frames(dx), &p);
        let gray = frame.to_gray8(&p);
        let snapshot = SceneSnapshot {
            image: Some(UltrasoundImage::of_frame(
                i as u64,
                &frame,
                ImagePixels::Gray8(&gray),
            )),
            ..base.clone()
        };
        off.render(&snapshot, &camera, &options).expect("render");
        keep_png(&off, name);
        pictures.push(off.read_rgba().expect("read back"));
    }
    assert!(pictures[0] != pictures[1]);
}
