//! `needlesteer headless`: run one insertion with no window and stream it to Rerun viewers
//! (`--connect`, `--spawn`) and/or recordings (`--save`, `--stdout`).

use std::time::Duration;

use anyhow::{Result, bail};

use crate::rerun_sink::{self, Pacing, SinkRequest, SpeedProfile, StreamOutcome, StreamSpec};
use crate::scenario;

use super::headless_args::HeadlessArgs;

/// Run `headless`.
pub fn headless(args: HeadlessArgs) -> Result<()> {
    let loaded = scenario::load(&args.scenario)?;
    let mut sc = loaded.scenario.clone();
    let mut text = loaded.source.clone();
    if let Some(profile) = &args.speed_profile {
        let profile = SpeedProfile::parse(profile).map_err(anyhow::Error::msg)?;
        profile.apply_to(&mut sc).map_err(anyhow::Error::msg)?;
        let found = scenario::violations(&sc);
        if !found.is_empty() {
            let lines: Vec<String> = found
                .iter()
                .map(|v| format!("  `{}` {}", v.key, v.message))
                .collect();
            bail!(
                "--speed-profile makes {} invalid:\n{}",
                loaded.origin,
                lines.join("\n")
            );
        }
        // The recording describes the scenario that actually ran.
        text = format!(
            "# {} with --speed-profile \"{}\"\n{}",
            loaded.origin,
            args.speed_profile.as_deref().unwrap_or(""),
            sc.to_toml()
        );
    }
    args.link.apply(&mut sc)?;
    if !(args.connect_timeout > 0.0 && args.connect_timeout <= 60.0) {
        bail!(
            "--connect-timeout is {} s, allowed range (0, 60] s",
            args.connect_timeout
        );
    }
    if !(args.image_rate.is_finite() && (0.0..=20.0).contains(&args.image_rate)) {
        bail!(
            "--image-rate is {}, allowed range [0, 20] images per second",
            args.image_rate
        );
    }
    let req = SinkRequest {
        connect: args.connect.clone(),
        spawn: args.spawn.then_some(args.port),
        save: args.save.clone(),
        stdout: args.stdout,
        keep_going: args.keep_going,
        connect_timeout: Duration::from_secs_f64(args.connect_timeout),
        ..SinkRequest::default()
    };
    let pacing = match (args.fast, args.realtime, args.speedup) {
        (_, _, Some(x)) if !(x.is_finite() && x > 0.0 && x <= 1000.0) => {
            bail!("--speedup is {x}, allowed range (0, 1000] simulated seconds per second")
        }
        (true, _, _) => Pacing::AsFastAsPossible,
        (false, _, Some(x)) => Pacing::Realtime { speedup: x },
        (false, true, None) => Pacing::Realtime { speedup: 1.0 },
        (false, false, None) if req.has_viewer() && !req.has_file() => {
            Pacing::Realtime { speedup: 1.0 }
        }
        (false, false, None) => Pacing::AsFastAsPossible,
    };
    if args.link.linked(&sc) {
        if args.fast || args.speedup.is_some() {
            bail!("a linked run goes at the rig's own pace: drop --fast/--speedup");
        }
        // Rerun is optional for a linked run: the result is printed either way.
        let sinks = if req.has_viewer() || req.has_file() {
            rerun_sink::preflight(&req).map_err(anyhow::Error::msg)?;
            Some(rerun_sink::open(&req).map_err(anyhow::Error::msg)?)
        } else {
            None
        };
        return super::headless_linked::stream_linked_insertion(
            &args,
            &sc,
            &text,
            &loaded.origin,
            sinks,
        );
    }
    if args.journal.is_some() {
        bail!(
            "--journal is for linked runs (--tracker URL): a simulated run replays from its seed"
        );
    }
    // Refuse bad paths and URLs before connecting anywhere.
    rerun_sink::preflight(&req).map_err(anyhow::Error::msg)?;
    let seed = args.seed.unwrap_or(sc.monte_carlo.seed);
    let pacing_text = match pacing {
        Pacing::AsFastAsPossible => "as fast as possible".to_string(),
        Pacing::Realtime { speedup: 1.0 } => "real time".to_string(),
        Pacing::Realtime { speedup } => format!("{speedup}× real time"),
    };
    eprintln!(
        "headless: {} ({}), seed {seed}, trial {}, {pacing_text}",
        sc.name, loaded.origin, args.trial
    );
    let sinks = rerun_sink::open(&req).map_err(anyhow::Error::msg)?;
    for v in &sinks.viewers {
        match v.loss() {
            Some(loss) => eprintln!(
                "warning: {}: {loss}; running anyway (--keep-going)",
                v.label
            ),
            None => eprintln!("  streaming to {}", v.label),
        }
    }
    let spec = StreamSpec {
        scenario: &sc,
        scenario_text: &text,
        origin: &loaded.origin,
        seed,
        trial: args.trial,
        pacing,
        image_rate: args.image_rate,
    };
    let outcome = rerun_sink::stream_session(&spec, sinks).map_err(anyhow::Error::msg)?;
    print_outcome(&outcome, &args);
    Ok(())
}

fn print_outcome(o: &StreamOutcome, args: &HeadlessArgs) {
    let m = &o.metrics;
    let speedup = o.sim_time / o.wall_s.max(1e-9);
    eprintln!(
        "  simulated {:.2} s in {:.2} s ({speedup:.1}× real time): {} ticks, {} controller ticks, {} events",
        o.sim_time, o.wall_s, o.ticks, o.controller_ticks, o.events
    );
    let error = if m.three_d {
        format!(
            "3D error {:.3} mm (x − x_d {:+.3}, y − y_d {:+.3})",
            m.target_error_mm.hypot(m.target_lateral_mm),
            m.target_lateral_mm,
            m.target_error_mm
        )
    } else {
        format!("error {:+.3} mm", m.target_error_mm)
    };
    eprintln!(
        "  {}: {error}, {} rotations, mean |e| {:.3} mm, max |e| {:.3} mm",
        if m.reached {
            "target depth reached"
        } else {
            "timed out"
        },
        m.rotations,
        m.path_mean_abs_error_mm,
        m.path_max_abs_error_mm
    );
    let size = args
        .save
        .as_ref()
        .and_then(|p| std::fs::metadata(p).ok())
        .map(|md| md.len());
    let minutes = o.sim_time / 60.0;
    if let (Some(path), Some(bytes)) = (&args.save, size) {
        eprintln!(
            "  saved {} ({:.3} MB, {:.3} MB per minute of insertion)",
            path.display(),
            bytes as f64 / 1e6,
            bytes as f64 / 1e6 / minutes.max(1e-9)
        );
    }
    let mut viewer_trouble = false;
    for v in &o.viewers {
        match (&v.loss, v.noticed_at) {
            (None, _) => eprintln!("  {}: {} messages delivered", v.label, v.handed_over),
            (Some(loss), noticed) => {
                viewer_trouble = true;
                let when = match noticed {
                    Some((t, d)) if v.handed_over > 0 => format!(" at t ≈ {t:.2} s ({d:.1} mm)"),
                    _ => String::new(),
                };
                let copy = if o.files.is_empty() {
                    "no complete copy was written (add --save FILE.rrd to keep one)".to_string()
                } else {
                    format!("the complete recording is in {}", o.files.join(" and "))
                };
                eprintln!(
                    "warning: {} stopped receiving{when}: {loss}; it missed {} of {} messages; {copy}",
                    v.label,
                    v.missed,
                    v.missed + v.handed_over
                );
            }
        }
    }
    if let Err(e) = &o.flush
        && !viewer_trouble
    {
        eprintln!("warning: not every sink confirmed the end of the stream: {e}");
    }
    if args.report {
        let mut lines = vec![
            format!(
                "speed-up: {speedup:.1}× real time ({:.2} s simulated in {:.3} s wall)",
                o.sim_time, o.wall_s
            ),
            format!(
                "ticks: {} ({} controller ticks), events: {}",
                o.ticks, o.controller_ticks, o.events
            ),
        ];
        if let Some(bytes) = size {
            lines.push(format!(
                "rrd size: {bytes} bytes = {:.3} MB per minute of insertion",
                bytes as f64 / 1e6 / minutes.max(1e-9)
            ));
        }
        if let Some(kb) = crate::process_memory::peak_kib() {
            lines.push(format!(
                "peak memory (VmHWM): {:.1} MiB",
                kb as f64 / 1024.0
            ));
        }
        let text = lines.join("\n");
        if args.stdout {
            eprintln!("{text}")
        } else {
            println!("{text}")
        }
    }
}
