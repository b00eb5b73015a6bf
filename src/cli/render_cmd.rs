//! `needlesteer render`: draw a scenario's scene offscreen to a PNG, or benchmark the renderer.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};

use crate::insertion;
use crate::plant::TrialDraw;
use crate::render::{Camera, Offscreen, RenderOptions, ViewPreset};
use crate::scenario;
use crate::scene::{PathRecorder, SceneStatic};
use crate::session::Session;
use crate::session::stepping;

/// The preset views on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum View {
    /// Side view of the y–z plane.
    Side,
    /// Top view of the x–z plane.
    Top,
    /// Along the needle from behind the entry point.
    Needle,
}

impl From<View> for ViewPreset {
    fn from(v: View) -> Self {
        match v {
            View::Side => ViewPreset::Side,
            View::Top => ViewPreset::Top,
            View::Needle => ViewPreset::AlongNeedle,
        }
    }
}

/// Arguments of `render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scenario file, or a bundled name (see `needlesteer scenarios`).
    #[arg(long, short, default_value = "paper-set1")]
    pub scenario: String,
    /// Run the session until the tip reaches this depth, mm (default: the full insertion).
    #[arg(long, allow_negative_numbers = true)]
    pub at_depth: Option<f64>,
    /// Image size in px, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Camera preset.
    #[arg(long, value_enum, default_value = "side")]
    pub view: View,
    /// Exaggeration of the y and x axes (1 = true scale), 0.1–1000.
    #[arg(long, default_value_t = 10.0)]
    pub exaggerate: f32,
    /// Needle radius as a multiple of the true radius, 0.1–50.
    #[arg(long, default_value_t = 1.0)]
    pub radius_scale: f32,
    /// Draw the sliding-surface ribbon and the ±s_s band.
    #[arg(long)]
    pub ribbon: bool,
    /// Leave out the text labels.
    #[arg(long)]
    pub no_labels: bool,
    /// Master seed of the trial drawn (default: the scenario's monte_carlo.seed).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Output PNG (required unless --bench-frames; with it, the last benchmark frame, and with
    /// --bench-orbit also that view once the camera rests, as NAME-still.png).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Benchmark instead: render this many frames of a full insertion (waiting for the GPU
    /// each frame, no read-back) and print the frame rate and p50/p95 frame times.
    #[arg(long, allow_negative_numbers = true)]
    pub bench_frames: Option<u32>,
    /// With --bench-frames: turn the camera a little every frame (the worst case, as while the
    /// user orbits: the cached tissue pass is redrawn every frame).
    #[arg(long, requires = "bench_frames")]
    pub bench_orbit: bool,
}

/// Parse `WIDTHxHEIGHT` (each 1–16384 px).
pub fn parse_size(text: &str) -> Result<[u32; 2]> {
    let bad = || {
        anyhow::anyhow!(
            "--size {text:?}: expected WIDTHxHEIGHT in px, each 1–16384 (e.g. 1280x720)"
        )
    };
    let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(bad());
    }
    Ok([w, h])
}

/// Run `render`.
pub fn render(args: RenderArgs) -> Result<()> {
    let size = parse_size(&args.size)?;
    if !(args.exaggerate.is_finite() && (0.1..=1000.0).contains(&args.exaggerate)) {
        bail!(
            "--exaggerate {}: must be between 0.1 and 1000 (1 = true scale)",
            args.exaggerate
        );
    }
    if !(args.radius_scale.is_finite() && (0.1..=50.0).contains(&args.radius_scale)) {
        bail!(
            "--radius-scale {}: must be between 0.1 and 50",
            args.radius_scale
        );
    }
    let loaded = scenario::load(&args.scenario)?;
    let sc = &loaded.scenario;
    let seed = args.seed.unwrap_or(sc.monte_carlo.seed);
    let options = RenderOptions {
        exaggeration: args.exaggerate,
        needle_radius_scale: args.radius_scale,
        show_surface_ribbon: args.ribbon,
        show_labels: !args.no_labels,
        ..RenderOptions::default()
    };
    let scene = SceneStatic::from_scenario(sc);
    let camera = Camera::preset_with(args.view.into(), &scene, &options);

    if let Some(frames) = args.bench_frames {
        if frames == 0 {
            bail!("--bench-frames 0: must be at least 1");
        }
        return bench(
            sc,
            seed,
            &scene,
            &camera,
            &options,
            size,
            frames,
            args.bench_orbit,
            args.out.as_deref(),
        );
    }
    let Some(out) = args.out else {
        bail!("--out PNG is required (or use --bench-frames N)");
    };
    let depth = match args.at_depth {
        Some(d) if !(d.is_finite() && d >= 0.0 && d <= sc.insertion.depth) => {
            bail!(
                "--at-depth {d}: must be between 0 and the insertion depth {} mm",
                sc.insertion.depth
            )
        }
        Some(d) => d,
        None => f64::INFINITY,
    };
    let (session, path) = insertion::run_to_depth(sc, seed, depth);
    let snapshot = session.snapshot(&scene, &path.points);
    let mut off = Offscreen::new(size)?;
    off.render(&snapshot, &camera, &options)?;
    off.save_png(&out)?;
    let info = off.adapter_info();
    println!(
        "wrote {} ({}x{}, depth {:.1} mm, {} flips, adapter {} [{:?}, {}x MSAA])",
        out.display(),
        size[0],
        size[1],
        snapshot.depth,
        session.flips(),
        info.name,
        info.device_type,
        off.renderer().sample_count()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn bench(
    sc: &scenario::Scenario,
    seed: u64,
    scene: &SceneStatic,
    camera: &Camera,
    options: &RenderOptions,
    size: [u32; 2],
    frames: u32,
    orbit: bool,
    out: Option<&std::path::Path>,
) -> Result<()> {
    let mut camera = *camera;
    let mut off = Offscreen::new(size)?;
    let end = stepping::full_run_time(sc, seed);
    let mut session = Session::new(sc, &TrialDraw::draw(sc, seed, 0));
    let mut path = PathRecorder::new();
    let mut times = Vec::with_capacity(frames as usize);
    let started = Instant::now();
    for i in 1..=frames {
        session.advance_to(end * i as f64 / frames as f64, &mut path);
        path.push_point(session.path_point());
        let snapshot = session.snapshot(scene, &path.points);
        if orbit {
            camera.orbit(0.002, 0.0);
        }
        let t = Instant::now();
        off.render(&snapshot, &camera, options)
            .context("rendering a benchmark frame")?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let wall = started.elapsed().as_secs_f64();
    if let Some(out) = out {
        off.save_png(out)?;
        if orbit {
            // The camera rests: the next frame draws the tissue at full resolution again.
            let snapshot = session.snapshot(scene, &path.points);
            off.render(&snapshot, &camera, options)?;
            let still = out.with_file_name(format!(
                "{}-still.png",
                out.file_stem()
                    .map_or("frame".into(), |s| s.to_string_lossy())
            ));
            off.save_png(&still)?;
            eprintln!("wrote {} and {}", out.display(), still.display());
        } else {
            eprintln!("wrote {}", out.display());
        }
    }
    let render_total: f64 = times.iter().sum::<f64>() / 1e3;
    times.sort_by(f64::total_cmp);
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "{frames} frames, {:.1} fps, p50 {:.1} ms, p95 {:.1} ms",
        frames as f64 / render_total.max(1e-9),
        pct(0.50),
        pct(0.95)
    );
    let info = off.adapter_info();
    eprintln!(
        "({}x{}, adapter {} [{:?}], {}x MSAA, {}, tissue pass cached in {} and drawn at 1/{} resolution in {} of {frames} frames, path {} points, {} tube rings, final depth {:.1} mm, wall {:.2} s incl. simulation)",
        size[0],
        size[1],
        info.name,
        info.device_type,
        off.renderer().sample_count(),
        if orbit {
            "camera orbiting"
        } else {
            "still camera"
        },
        off.renderer().tissue_cache_hits(),
        crate::render::MOVING_SCALE,
        off.renderer().moving_frames(),
        path.points.len(),
        off.renderer().tube_rings(),
        session.tip_position().z,
        wall
    );
    Ok(())
}
