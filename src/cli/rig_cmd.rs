//! `needlesteer rig`: serve a simulated tracker and needle robot over OpenIGTLink
//! (`docs/link.md`), on loopback unless told otherwise.

use std::net::IpAddr;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Args;

use super::interrupt::Stopped;
use crate::link::rig::{Rig, RigOptions, RigSummary};
use crate::scenario;
use crate::shutdown;

/// Arguments of `rig`.
#[derive(Debug, Args)]
pub struct RigArgs {
    /// Scenario file, or a bundled name: the needle, tissue and tracker to simulate.
    #[arg(long, short)]
    pub scenario: String,
    /// Address to listen on (127.0.0.1: this machine only; 0.0.0.0 exposes the rig to the network).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// TCP port (0: any free port, printed on start).
    #[arg(long, default_value_t = 18944, allow_negative_numbers = true)]
    pub port: u16,
    /// Tracker latency, s (replaces sensing.latency), in [0, 5].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub latency: Option<f64>,
    /// Extra probability that a tracker frame is lost, in [0, 1).
    #[arg(long, value_name = "P", allow_negative_numbers = true)]
    pub dropout: Option<f64>,
    /// Master seed (default: the scenario's monte_carlo.seed).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Trial index under the seed (the same draws as trial N of `simulate`).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub trial: u64,
    /// Stop after this many seconds, in (0, 86400].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub exit_after: Option<f64>,
    /// Stop when the client that commanded the robot disconnects.
    #[arg(long)]
    pub once: bool,
    /// Fault injection: the tracker goes silent after this many seconds of needle motion.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub tracker_stops_after: Option<f64>,
    /// ... for this many seconds (default: for good).
    #[arg(
        long,
        value_name = "S",
        allow_negative_numbers = true,
        requires = "tracker_stops_after"
    )]
    pub tracker_silent_for: Option<f64>,
    /// Send the probe's transverse frames as OpenIGTLink IMAGE under this device name (replaces
    /// link.image_device), e.g. Image_Reference.
    #[arg(long, value_name = "NAME")]
    pub image_device: Option<String>,
    /// Print the summary (with the true tip at the end) as JSON on standard output.
    #[arg(long)]
    pub json: bool,
}

/// Run `rig`.
pub fn serve_rig(args: RigArgs) -> Result<()> {
    let loaded = scenario::load(&args.scenario)?;
    let mut sc = loaded.scenario;
    if let Some(l) = args.latency {
        if !(l.is_finite() && (0.0..=5.0).contains(&l)) {
            bail!("--latency is {l} s, allowed range [0, 5] s");
        }
        sc.sensing.latency = l;
    }
    if let Some(d) = &args.image_device {
        sc.link.image_device = Some(d.clone());
        let problems: Vec<String> = scenario::violations(&sc)
            .into_iter()
            .filter(|v| v.key == "link.image_device")
            .map(|v| format!("--image-device {}", v.message))
            .collect();
        if !problems.is_empty() {
            bail!("{}", problems.join("; "));
        }
    }
    let dropout = args.dropout.unwrap_or(0.0);
    if !(dropout.is_finite() && (0.0..1.0).contains(&dropout)) {
        bail!("--dropout is {dropout}, allowed range [0, 1)");
    }
    for (flag, v) in [
        ("--exit-after", args.exit_after),
        ("--tracker-stops-after", args.tracker_stops_after),
        ("--tracker-silent-for", args.tracker_silent_for),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v > 0.0 && v <= 86_400.0)
        {
            bail!("{flag} is {v} s, allowed range (0, 86400] s");
        }
    }
    let opts = RigOptions {
        bind: args.bind,
        port: args.port,
        seed: args.seed.unwrap_or(sc.monte_carlo.seed),
        trial: args.trial,
        dropout,
        exit_after: args.exit_after,
        once: args.once,
        tracker_stops_after: args.tracker_stops_after,
        tracker_silent_for: args.tracker_silent_for,
        ..RigOptions::default()
    };
    let rig = Rig::start(&sc, &opts).map_err(anyhow::Error::msg)?;
    if !args.bind.is_loopback() {
        eprintln!(
            "warning: rig listens on {} — reachable from other machines on the network",
            args.bind
        );
    }
    eprintln!(
        "rig: {} ({}), seed {} trial {}: tracker {} Hz{}, latency {} s; listening on igtl://{}",
        sc.name,
        loaded.origin,
        opts.seed,
        opts.trial,
        sc.sensing.rate,
        sc.link
            .image_device
            .as_ref()
            .map_or(String::new(), |d| format!(" with ultrasound frames as {d}")),
        sc.sensing.latency,
        rig.addr()
    );
    if let Err(e) = shutdown::install() {
        eprintln!("warning: {e}");
    }
    while !rig.is_finished() && shutdown::requested().is_none() {
        std::thread::sleep(Duration::from_millis(10));
    }
    let summary = rig.stop();
    if let Some(cause) = shutdown::requested() {
        eprintln!(
            "rig: {}: needle stopped at {:.2} mm inserted (it was moving at {:.2} mm/s), connections closed",
            cause.describe(),
            summary.inserted_mm,
            summary.speed_at_end
        );
        print_summary(&summary, args.json)?;
        return Err(Stopped { cause }.into());
    }
    print_summary(&summary, args.json)?;
    Ok(())
}

fn print_summary(s: &RigSummary, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(s)?);
    } else {
        eprintln!(
            "rig: {:.1} s, {} clients, {} commands ({} malformed), {} roll changes, {} dead-man stops, \
             {} image frames; true tip ({:.3}, {:.3}, {:.3}) mm, error {:+.3} mm",
            s.duration_s,
            s.clients,
            s.commands,
            s.malformed_commands,
            s.roll_changes,
            s.deadman_stops,
            s.image_frames,
            s.tip_mm[0],
            s.tip_mm[1],
            s.tip_mm[2],
            s.target_error_mm
        );
    }
    Ok(())
}
