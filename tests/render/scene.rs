//! Offscreen renders of real scenarios on whatever adapter is present (lavapipe in CI), with
//! pixel assertions: the needle is where its path projects and nowhere else, the target is
//! where it projects, layer tints differ, a 60 mm insertion ends mid-block, an empty scene is
//! background only.
#![cfg(feature = "render")]

use glam::{DVec3, Vec2};
use needlesteer::insertion;
use needlesteer::process_memory::resident_mb;
use needlesteer::render::{Camera, Offscreen, RenderError, RenderOptions, ViewPreset};
use needlesteer::scenario;
use needlesteer::scene::{SceneSnapshot, SceneStatic};

const W: u32 = 640;
const H: u32 = 360;

fn offscreen(size: [u32; 2]) -> Offscreen {
    match Offscreen::new(size) {
        Ok(o) => o,
        Err(e) => panic!(
            "no graphics adapter for the render tests: {e}\n(software Vulkan: apt-get install \
             mesa-vulkan-drivers libvulkan1; scripts/test.sh installs them)"
        ),
    }
}

struct Image {
    px: Vec<u8>,
    w: u32,
    h: u32,
}

impl Image {
    fn at(&self, x: i64, y: i64) -> Option<[i32; 3]> {
        if x < 0 || y < 0 || x >= self.w as i64 || y >= self.h as i64 {
            return None;
        }
        let i = ((y as u32 * self.w + x as u32) * 4) as usize;
        Some([
            self.px[i] as i32,
            self.px[i + 1] as i32,
            self.px[i + 2] as i32,
        ])
    }

    fn pixels(&self) -> impl Iterator<Item = (i64, i64, [i32; 3])> + '_ {
        (0..self.h as i64).flat_map(move |y| {
            (0..self.w as i64).map(move |x| (x, y, self.at(x, y).unwrap_or([0; 3])))
        })
    }
}

/// The needle's bevel colours (orange for mode 1, blue for mode 2) after shading, sRGB.
fn is_needle(c: [i32; 3]) -> bool {
    let [r, g, b] = c;
    (r > g + 45 && r > b + 90) || (b > r + 90 && b > g + 40)
}

fn is_target(c: [i32; 3]) -> bool {
    let [r, g, b] = c;
    g > r + 60 && g > b + 60
}

fn render(
    sc_name: &str,
    depth: f64,
    preset: ViewPreset,
    options: &RenderOptions,
) -> (Image, Camera, Vec<DVec3>, SceneStatic) {
    let sc = scenario::load(sc_name).expect("bundled scenario").scenario;
    let scene = SceneStatic::from_scenario(&sc);
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, depth);
    let snapshot = session.snapshot(&scene, &path.points);
    let camera = Camera::preset_with(preset, &scene, options);
    let mut off = offscreen([W, H]);
    off.render(&snapshot, &camera, options).expect("render");
    let px = off.read_rgba().expect("read back");
    assert_eq!(px.len(), (W * H * 4) as usize);
    let points = path.points.iter().map(|p| p.position).collect();
    (Image { px, w: W, h: H }, camera, points, scene)
}

fn dist_to_polyline(p: Vec2, line: &[Vec2]) -> f32 {
    line.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let ab = b - a;
            let t = if ab.length_squared() > 0.0 {
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            p.distance(a + ab * t)
        })
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn needle_colour_follows_the_projected_path_and_nowhere_else() {
    let options = RenderOptions::default();
    let (img, cam, path, _) = render("paper-set1", 120.0, ViewPreset::Side, &options);
    let size = [W, H];
    let line: Vec<Vec2> = path
        .iter()
        .filter_map(|p| cam.project(*p, size, &options))
        .collect();
    assert!(line.len() > 100, "the path should project into the image");
    let tip = *line.last().unwrap();

    // Along the path (leaving out the first and last few mm): needle colour within 3 px.
    let mut hits = 0;
    let mut samples = 0;
    for p in path.iter().filter(|p| p.z > 5.0 && p.z < 112.0).step_by(10) {
        let q = cam.project(*p, size, &options).unwrap();
        samples += 1;
        let found = (-3..=3).any(|dy| {
            (-3..=3).any(|dx| {
                img.at(q.x as i64 + dx, q.y as i64 + dy)
                    .is_some_and(is_needle)
            })
        });
        hits += found as u32;
    }
    assert!(samples > 50);
    assert!(
        hits as f32 >= 0.95 * samples as f32,
        "needle colour found at only {hits} of {samples} path samples"
    );

    // Nowhere else: every needle-coloured pixel is on the tube (radius ≈ 0.635 mm ≈ 3 px here)
    // or on the tip glyph.
    let mut count = 0;
    for (x, y, c) in img.pixels() {
        if !is_needle(c) {
            continue;
        }
        count += 1;
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let d = dist_to_polyline(p, &line);
        assert!(
            d <= 6.0 || p.distance(tip) <= 25.0,
            "needle colour at ({x}, {y}), {d:.1} px from the path"
        );
    }
    assert!(count > 300, "only {count} needle pixels");
}

#[test]
fn target_pixels_are_where_the_target_projects() {
    let options = RenderOptions::default();
    let (img, cam, _, scene) = render("paper-set1", 30.0, ViewPreset::Side, &options);
    let t = cam
        .project(scene.target, [W, H], &options)
        .expect("target in view");
    // The crosshair is drawn over the sphere's centre, so look within a few pixels of it.
    let near = (-3..=3).any(|dy| {
        (-3..=3).any(|dx| {
            img.at(t.x as i64 + dx, t.y as i64 + dy)
                .is_some_and(is_target)
        })
    });
    assert!(near, "no target colour near the projected target {t}");
    // The green blob in a 60 px window is centred on the projection.
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for y in (t.y as i64 - 30)..(t.y as i64 + 30) {
        for x in (t.x as i64 - 30)..(t.x as i64 + 30) {
            if img.at(x, y).is_some_and(is_target) {
                sx += x as f32 + 0.5;
                sy += y as f32 + 0.5;
                n += 1.0;
            }
        }
    }
    assert!(n > 4.0);
    let c = Vec2::new(sx / n, sy / n);
    assert!(
        c.distance(t) < 2.0,
        "target blob centred at {c}, projection at {t}"
    );
    // And it is not drawn somewhere else, e.g. mid-block.
    let mid = cam
        .project(DVec3::new(0.0, 0.0, 60.0), [W, H], &options)
        .unwrap();
    assert!(
        !img.at(mid.x as i64, mid.y as i64 - 40)
            .is_some_and(is_target)
    );
}

fn patch_mean(img: &Image, c: Vec2, r: i64) -> [f32; 3] {
    let mut v = Vec::new();
    for y in (c.y as i64 - r)..=(c.y as i64 + r) {
        for x in (c.x as i64 - r)..=(c.x as i64 + r) {
            v.extend(img.at(x, y));
        }
    }
    let n = v.len() as f32;
    let s = v.iter().fold([0.0f32; 3], |a, p| {
        [a[0] + p[0] as f32, a[1] + p[1] as f32, a[2] + p[2] as f32]
    });
    [s[0] / n, s[1] / n, s[2] / n]
}

#[test]
fn layer_tints_differ() {
    let options = RenderOptions {
        show_grid: false,
        ..RenderOptions::default()
    };
    let (img, cam, _, scene) = render("paper-set6", 10.0, ViewPreset::Side, &options);
    assert_eq!(scene.layers.len(), 2);
    let size = [W, H];
    // Inside each layer, away from the needle (below the axis).
    let y = -scene.half_extent * 0.05;
    let a = cam
        .project(DVec3::new(0.0, y, 15.0), size, &options)
        .unwrap();
    let b = cam
        .project(DVec3::new(0.0, y, 80.0), size, &options)
        .unwrap();
    let (ca, cb) = (patch_mean(&img, a, 3), patch_mean(&img, b, 3));
    let diff = (0..3).map(|i| (ca[i] - cb[i]).abs()).fold(0.0, f32::max);
    assert!(diff > 15.0, "layer colours too close: {ca:?} vs {cb:?}");
    // Both are tissue, not background.
    let bg = patch_mean(&img, Vec2::new(3.0, H as f32 - 4.0), 2);
    for c in [ca, cb] {
        assert!(
            (0..3).any(|i| (c[i] - bg[i]).abs() > 20.0),
            "layer colour {c:?} looks like the background {bg:?}"
        );
    }
}

#[test]
fn at_60_mm_the_path_ends_mid_block() {
    let options = RenderOptions::default();
    let (img, cam, path, scene) = render("paper-set1", 60.0, ViewPreset::Side, &options);
    let last = path.last().unwrap();
    assert!(
        (last.z - 60.0).abs() < 0.2,
        "the run stopped at {} mm",
        last.z
    );
    let size = [W, H];
    let x0 = cam.project(DVec3::ZERO, size, &options).unwrap().x;
    let x1 = cam
        .project(DVec3::new(0.0, 0.0, scene.block_depth), size, &options)
        .unwrap()
        .x;
    let rightmost = img
        .pixels()
        .filter(|p| is_needle(p.2))
        .map(|p| p.0 as f32)
        .fold(f32::MIN, f32::max);
    let frac = (rightmost - x0) / (x1 - x0);
    // 60 mm of a 130 mm block, plus the tip glyph (a few mm).
    assert!(
        (0.44..0.52).contains(&frac),
        "the needle ends at {frac:.3} of the block"
    );
}

#[test]
fn an_empty_scene_is_background_only() {
    let sc = scenario::load("paper-set1").unwrap().scenario;
    let mut scene = SceneStatic::from_scenario(&sc);
    scene.layers.clear();
    scene.target_radius = 0.0;
    let (session, _) = insertion::run_to_depth(&sc, 1, 0.0);
    let snapshot = SceneSnapshot {
        path: &[],
        ..session.snapshot(&scene, &[])
    };
    let options = RenderOptions {
        background: [0.2, 0.1, 0.05, 1.0],
        ..RenderOptions::default()
    };
    let camera = Camera::preset(ViewPreset::AlongNeedle, &scene);
    let mut off = offscreen([160, 90]);
    off.render(&snapshot, &camera, &options).unwrap();
    let px = off.read_rgba().unwrap();
    // sRGB of the linear background.
    let want = [124i32, 89, 63];
    for c in px.chunks(4) {
        for i in 0..3 {
            assert!(
                (c[i] as i32 - want[i]).abs() <= 2,
                "pixel {c:?} is not the background {want:?}"
            );
        }
        assert_eq!(c[3], 255);
    }
}

#[test]
fn zero_size_is_refused_and_resize_to_zero_and_back_works() {
    assert!(matches!(
        Offscreen::new([0, 0]),
        Err(RenderError::ZeroSize { .. })
    ));
    assert!(matches!(
        Offscreen::new([640, 0]),
        Err(RenderError::ZeroSize { .. })
    ));
    let mut off = offscreen([64, 48]);
    let err = off.resize([0, 0]).unwrap_err();
    assert!(err.to_string().contains("0x0"), "{err}");
    assert_eq!(off.size(), [64, 48]);
    off.resize([200, 120]).unwrap();
    let sc = scenario::load("paper-set1").unwrap().scenario;
    let scene = SceneStatic::from_scenario(&sc);
    let (session, path) = insertion::run_to_depth(&sc, 1, 20.0);
    let snapshot = session.snapshot(&scene, &path.points);
    let camera = Camera::preset(ViewPreset::Side, &scene);
    let options = RenderOptions::default();
    off.render(&snapshot, &camera, &options).unwrap();
    assert_eq!(off.read_rgba().unwrap().len(), 200 * 120 * 4);

    // The renderer itself: targets of changing sizes (its attachments and tissue cache follow),
    // with and without COPY_DST (the cached path and the direct one).
    let mut r = needlesteer::render::SceneRenderer::new(
        off.device(),
        needlesteer::render::OFFSCREEN_FORMAT,
        1,
    );
    for (size, copy) in [
        ([96, 64], true),
        ([1, 1], true),
        ([96, 64], false),
        ([96, 64], true),
    ] {
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if copy {
            usage |= wgpu::TextureUsages::COPY_DST;
        }
        let tex = off.device().create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: needlesteer::render::OFFSCREEN_FORMAT,
            usage,
            view_formats: &[],
        });
        let mut enc = off.device().create_command_encoder(&Default::default());
        r.render(
            off.device(),
            off.queue(),
            &mut enc,
            &tex,
            &snapshot,
            &camera,
            &options,
        );
        off.queue().submit([enc.finish()]);
    }
    off.device()
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
}

#[test]
fn the_cached_tissue_pass_gives_the_same_pixels_and_follows_the_camera() {
    let sc = scenario::load("paper-set1").unwrap().scenario;
    let scene = SceneStatic::from_scenario(&sc);
    let options = RenderOptions::default();
    let side = Camera::preset_with(ViewPreset::Side, &scene, &options);
    let top = Camera::preset_with(ViewPreset::Top, &scene, &options);
    let mut off = offscreen([W, H]);
    let mut frame = |depth: f64, camera: &Camera| {
        let (session, path) = insertion::run_to_depth(&sc, 1, depth);
        let snapshot = session.snapshot(&scene, &path.points);
        off.render(&snapshot, camera, &options).unwrap();
        let r = off.renderer();
        (
            off.read_rgba().unwrap(),
            r.tissue_cache_hits(),
            r.moving_frames(),
            r.needs_refine(),
        )
    };
    let (first, hits0, moving0, refine0) = frame(60.0, &side);
    assert!(!refine0 && moving0 == 0, "a first frame is drawn sharp");
    let (again, hits1, _, _) = frame(60.0, &side);
    assert_eq!(hits1, hits0 + 1, "a still camera reuses the tissue pass");
    assert!(
        first == again,
        "the cached frame differs from the drawn one"
    );
    // A deeper path over the cached tissue: the new needle pixels appear.
    let (deeper, _, _, _) = frame(100.0, &side);
    assert!(deeper != first);
    // Another camera: the camera moved, so the tissue is drawn coarse and a refine is due.
    let (top_px, hits3, moving3, refine3) = frame(60.0, &top);
    assert_eq!(hits3, hits1 + 1, "only the deeper side frame was a hit");
    assert_eq!(moving3, 1);
    assert!(refine3, "a coarse frame asks for the sharp one");
    assert!(top_px != first);
    // The camera rests: the same view again is drawn sharp, and differs from the coarse one.
    let (top_sharp, _, moving4, refine4) = frame(60.0, &top);
    assert_eq!(moving4, 1);
    assert!(!refine4);
    assert!(
        top_sharp != top_px,
        "the sharp frame refines the coarse one"
    );
    // The coarse frame is the same picture at a lower resolution: close to the sharp one.
    let differing = top_sharp
        .chunks(4)
        .zip(top_px.chunks(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 48))
        .count();
    assert!(
        differing * 10 < top_sharp.len() / 4,
        "{differing} of {} pixels differ a lot between the coarse and the sharp frame",
        top_sharp.len() / 4
    );
    // Back to the side view: coarse while moving, then the same picture as the first.
    let (_, hits5, moving5, _) = frame(60.0, &side);
    assert_eq!(
        (hits5, moving5),
        (hits3, 2),
        "back to the side view is a miss"
    );
    let (back, _, _, _) = frame(60.0, &side);
    assert!(
        back == first,
        "the side view after the top view is the same picture"
    );
}

#[test]
fn the_image_tracker_frame_is_drawn_at_the_probe_plane_and_uploaded_once_per_frame() {
    let text = scenario::bundled("paper-set1")
        .unwrap()
        .replace("[sensing]", "[sensing]\nkind = \"image\"");
    let sc = needlesteer::scenario::Scenario::from_toml(&text, "image.toml").unwrap();
    let scene = SceneStatic::from_scenario(&sc);
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, 70.0);
    let snapshot = session.snapshot(&scene, &path.points);
    assert!(snapshot.ultrasound.is_some());
    let with = RenderOptions::default();
    let camera = Camera::preset_with(ViewPreset::AlongNeedle, &scene, &with);
    let mut off = offscreen([W, H]);
    off.render(&snapshot, &camera, &with).expect("render");
    let shown = off.read_rgba().expect("read back");
    assert_eq!(off.renderer().ultrasound_uploads(), 1);
    off.render(&snapshot, &camera, &with).expect("render again");
    assert_eq!(
        off.renderer().ultrasound_uploads(),
        1,
        "the same tracker frame is not uploaded twice"
    );
    let without = RenderOptions {
        show_ultrasound: false,
        ..RenderOptions::default()
    };
    off.render(&snapshot, &camera, &without).expect("render");
    let hidden = off.read_rgba().expect("read back");
    // Speckle is grey: where the image is drawn, pixels turn from the tissue's tint to grey.
    let grey = |px: &[u8]| {
        let (r, g, b) = (px[0] as i32, px[1] as i32, px[2] as i32);
        (r - g).abs() < 12 && (g - b).abs() < 12 && r > 20
    };
    let count = |img: &[u8]| img.chunks(4).filter(|p| grey(p)).count();
    let (on, off_) = (count(&shown), count(&hidden));
    assert!(
        on > off_ + (W * H / 20) as usize,
        "grey pixels with the image {on}, without {off_}"
    );
}

#[test]
fn orbiting_frames_keep_memory_flat() {
    // lavapipe (Mesa 22) leaked about 1 MB per draw of the tissue shader while it branched on
    // a uniform: 150 orbiting frames grew this process by about 170 MB (docs/render.md).
    let sc = scenario::load("paper-set1").unwrap().scenario;
    let scene = SceneStatic::from_scenario(&sc);
    let options = RenderOptions::default();
    let mut camera = Camera::preset_with(ViewPreset::Side, &scene, &options);
    let (session, path) = insertion::run_to_depth(&sc, 1, 60.0);
    let snapshot = session.snapshot(&scene, &path.points);
    let mut off = offscreen([W, H]);
    let mut orbit = |frames: u32| {
        for _ in 0..frames {
            camera.orbit(0.01, 0.0);
            off.render(&snapshot, &camera, &options).unwrap();
        }
    };
    orbit(30);
    let Some(before) = resident_mb() else { return };
    orbit(150);
    let after = resident_mb().unwrap_or(before);
    assert!(
        after - before < 40.0,
        "150 orbiting frames grew resident memory from {before:.0} to {after:.0} MB"
    );
    assert_eq!(
        off.renderer().moving_frames(),
        179,
        "every frame after the first moved"
    );
}

/// Obstacles (issue 24): the lesion's shell is drawn where it projects, in the obstacle colour,
/// and only when the scene has it; the plan replaces the straight desired line.
#[test]
fn obstacles_and_the_plan_are_drawn_where_they_project() {
    let options = RenderOptions::default();
    let sc = scenario::load("avoid-obstacles").unwrap().scenario;
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, 40.0);
    let with = SceneStatic::from_scenario(&sc);
    let mut without = with.clone();
    without.obstacles.clear();
    let camera = Camera::preset_with(ViewPreset::Side, &with, &options);
    let mut off = offscreen([W, H]);
    let mut draw = |scene: &SceneStatic, plan: bool| {
        let mut snap = session.snapshot(scene, &path.points);
        if !plan {
            snap.plan = None;
        }
        off.render(&snap, &camera, &options).expect("render");
        Image {
            px: off.read_rgba().expect("read back"),
            w: W,
            h: H,
        }
    };
    let lesion = DVec3::new(0.0, 1.4, 55.0);
    let at = camera.project(lesion, [W, H], &options).expect("in view");
    let pinkish = |c: [i32; 3]| c[0] > c[1] + 40 && c[2] > c[1] + 15;
    let near = |img: &Image, p: Vec2, test: &dyn Fn([i32; 3]) -> bool| {
        (-2..=2)
            .any(|dy| (-2..=2).any(|dx| img.at(p.x as i64 + dx, p.y as i64 + dy).is_some_and(test)))
    };
    let shown = draw(&with, true);
    assert!(
        near(&shown, at, &pinkish),
        "no obstacle colour at the lesion {at}"
    );
    assert!(
        !near(&draw(&without, true), at, &pinkish),
        "a lesion drawn without obstacles"
    );
    // The plan at 80 mm (ahead of the tip, where only the plan is drawn) runs below the
    // straight line, in the desired path's green.
    let plan = session.steering().plan().expect("a plan");
    let (p, _) = plan.at_depth(80.0).expect("the plan reaches 80 mm");
    assert!(p.y < -0.5, "{p:?}");
    let greenish = |c: [i32; 3]| c[1] > c[0] + 40 && c[1] > c[2] + 40;
    let on_plan = camera.project(p, [W, H], &options).unwrap();
    let on_line = camera
        .project(DVec3::new(0.0, 0.0, 80.0), [W, H], &options)
        .unwrap();
    assert!(near(&shown, on_plan, &greenish), "no plan at {on_plan}");
    assert!(
        !near(&shown, on_line, &greenish),
        "the straight line is drawn with a plan"
    );
    let straight = draw(&with, false);
    assert!(
        near(&straight, on_line, &greenish),
        "no straight line without a plan"
    );
}

/// The obstacle shells are ray-cast exactly (`shell.wgsl`): a sphere is the exaggerated
/// ellipse where it projects, in the side view (orthographic) and along the needle
/// (perspective), and a capsule is its cylinder with round ends. Probes at 0.8 of a radius
/// from the centre or the axis are inside, at 1.25 outside.
#[test]
fn the_obstacle_shells_are_the_shapes_ray_cast_exactly() {
    use needlesteer::planning::{Obstacle, Shape};
    let options = RenderOptions::default();
    let sc = scenario::load("paper-set1").unwrap().scenario;
    let (session, path) = insertion::run_to_depth(&sc, sc.monte_carlo.seed, 10.0);
    let mut scene = SceneStatic::from_scenario(&sc);
    let (c, r) = (DVec3::new(1.0, 1.0, 60.0), 1.5);
    let (from, to, rc) = (
        DVec3::new(-1.5, -1.5, 85.0),
        DVec3::new(-1.5, -1.5, 100.0),
        1.5,
    );
    scene.obstacles = vec![
        Obstacle {
            name: "ball".into(),
            shape: Shape::Sphere {
                center: c,
                radius: r,
            },
            margin: 0.0,
        },
        Obstacle {
            name: "rod".into(),
            shape: Shape::Capsule {
                from,
                to,
                radius: rc,
            },
            margin: 0.0,
        },
    ];
    let mut empty = scene.clone();
    empty.obstacles.clear();
    let mut ball_only = scene.clone();
    ball_only.obstacles.truncate(1);
    // Side and top (orthographic): both shapes, across and along. Along the needle
    // (perspective, from above and aside): the ball alone, across the view, so no probe's ray
    // meets the other shape behind it.
    let views = [
        (
            ViewPreset::Side,
            &scene,
            [DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z],
        ),
        (
            ViewPreset::Top,
            &scene,
            [DVec3::X, DVec3::NEG_X, DVec3::Z, DVec3::NEG_Z],
        ),
        (
            ViewPreset::AlongNeedle,
            &ball_only,
            [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y],
        ),
    ];
    for (preset, drawn, probes) in views {
        let camera = Camera::preset_with(preset, &scene, &options);
        let mut off = offscreen([W, H]);
        let mut draw = |scene: &SceneStatic| {
            off.render(&session.snapshot(scene, &path.points), &camera, &options)
                .expect("render");
            Image {
                px: off.read_rgba().expect("read back"),
                w: W,
                h: H,
            }
        };
        let (img, bare) = (draw(drawn), draw(&empty));
        // Drawn: the pixel differs from the same view without obstacles, towards magenta.
        let shown = |p: DVec3| {
            let q = camera.project(p, [W, H], &options).expect("in view");
            let (x, y) = (q.x.round() as i64, q.y.round() as i64);
            let (Some(a), Some(b)) = (img.at(x, y), bare.at(x, y)) else {
                return false;
            };
            let magenta = |c: [i32; 3]| c[0] + c[2] - 2 * c[1];
            magenta(a) - magenta(b) > 30
        };
        for u in probes {
            assert!(
                shown(c + u * 0.8 * r),
                "{preset:?}: ball not drawn at 0.8 r along {u}"
            );
            assert!(
                !shown(c + u * 1.25 * r),
                "{preset:?}: ball drawn at 1.25 r along {u}"
            );
        }
        if preset == ViewPreset::AlongNeedle {
            continue;
        }
        let mid = (from + to) / 2.0;
        for u in probes.into_iter().filter(|u| u.z == 0.0) {
            assert!(
                shown(mid + u * 0.8 * rc),
                "{preset:?}: rod not drawn along {u}"
            );
            assert!(
                !shown(mid + u * 1.25 * rc),
                "{preset:?}: rod drawn at 1.25 r along {u}"
            );
        }
        // The round ends, beyond the segment along its axis.
        assert!(
            shown(to + DVec3::Z * 0.8 * rc),
            "{preset:?}: no round far end"
        );
        assert!(
            !shown(to + DVec3::Z * 1.25 * rc),
            "{preset:?}: the rod is too long"
        );
        assert!(
            shown(from - DVec3::Z * 0.8 * rc),
            "{preset:?}: no round near end"
        );
        assert!(
            !shown(from - DVec3::Z * 1.25 * rc),
            "{preset:?}: the rod starts early"
        );
    }
}
