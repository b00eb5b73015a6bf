//! The arguments of `needlesteer headless`, simulated and linked alike.

use std::path::PathBuf;

use clap::Args;

use crate::rerun_sink::DEFAULT_CONNECT_URL;

/// Arguments of `headless`.
#[derive(Debug, Args)]
pub struct HeadlessArgs {
    /// Scenario file, or a bundled name (see `needlesteer scenarios`).
    #[arg(long, short)]
    pub scenario: String,
    /// Stream over gRPC to a running Rerun viewer (default rerun+http://127.0.0.1:9876/proxy);
    /// may be given more than once.
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_CONNECT_URL)]
    pub connect: Vec<String>,
    /// Start a Rerun viewer (`rerun` on PATH) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Port of the viewer started by --spawn (an existing viewer there is reused).
    #[arg(
        long,
        default_value_t = 9876,
        requires = "spawn",
        allow_negative_numbers = true
    )]
    pub port: u16,
    /// Write the recording to this .rrd file (checked before the run starts).
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Write the stream to standard output, e.g. `needlesteer headless … --stdout | rerun -`.
    #[arg(long)]
    pub stdout: bool,
    /// Advance at wall-clock speed (the default when only viewers are given).
    #[arg(long, conflicts_with = "fast")]
    pub realtime: bool,
    /// Run as fast as possible (the default with --save or --stdout).
    #[arg(long)]
    pub fast: bool,
    /// With real-time pacing: simulated seconds per wall-clock second, in (0, 1000] (implies --realtime).
    #[arg(
        long,
        value_name = "X",
        conflicts_with = "fast",
        allow_negative_numbers = true
    )]
    pub speedup: Option<f64>,
    /// Commanded insertion speed over time, `seconds:mm_per_s` pairs, e.g. "0:2,10:4,20:0.5";
    /// replaces the scenario's [[insertion.schedule]].
    #[arg(long, value_name = "T:V,…")]
    pub speed_profile: Option<String>,
    /// Run to the end even if a viewer cannot be reached; report what it missed.
    #[arg(long)]
    pub keep_going: bool,
    /// Master seed (default: the scenario's monte_carlo.seed).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Trial index under the seed (the same draws as trial N of `simulate`).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub trial: u64,
    /// Seconds to wait for a viewer to accept the connection, in (0, 60].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 3.0,
        allow_negative_numbers = true
    )]
    pub connect_timeout: f64,
    /// With the image tracker (`sensing.kind = "image"`): ultrasound images per second of session
    /// time in the stream, in [0, 20] (0: none; the detections still go at the tracker rate).
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = crate::rerun_sink::DEFAULT_IMAGE_RATE,
        allow_negative_numbers = true
    )]
    pub image_rate: f64,
    /// Print benchmark figures: speed-up over real time, .rrd size per minute of insertion, peak
    /// memory; linked, the sample-to-command latency.
    #[arg(long)]
    pub report: bool,
    /// Linked runs: print the result as one JSON object on standard output.
    #[arg(long)]
    pub json: bool,
    /// Linked runs: write the link journal (what the controller side took in and sent, JSON
    /// lines) to this file, for a bit-for-bit replay (docs/link.md, "Replay").
    #[arg(long, value_name = "FILE.jsonl")]
    pub journal: Option<PathBuf>,
    /// The OpenIGTLink link: with --tracker the run is linked to a tracker and robot.
    #[command(flatten)]
    pub link: super::LinkArgs,
}
