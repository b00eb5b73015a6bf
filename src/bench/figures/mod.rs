//! PNG figures for the bench (feature `figures`, plotters' bitmap backend). The font is
//! DejaVu Sans, compiled in from `assets/fonts/` (plotters' ab_glyph text needs a registered
//! font; no system font is looked up). Axes are in mm.

mod accuracy_plot;
mod field_plot;
mod fig5;
mod grid3d_plot;
mod sweep_plots;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result};
use plotters::prelude::*;

pub use accuracy_plot::accuracy_figure;
pub use field_plot::field_figure;
pub use fig5::{draw_set_row, set_figures};
pub use grid3d_plot::grid3d_figure;
pub use sweep_plots::{compare_figure, sweep_figures};

use super::report::BenchReport;
use super::sets::BenchSet;

/// DejaVu Sans (Bitstream Vera licence, see assets/fonts/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The family name every figure uses.
pub(crate) const FAMILY: &str = "sans-serif";

static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();

/// Register the compiled-in font with plotters (once per process).
pub fn ensure_font() -> Result<()> {
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the compiled-in DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

/// Trials used for the error envelopes (all of them up to this many).
pub const ENVELOPE_TRIALS: u64 = 400;

/// Write every bench figure into `dir`: per set `setN-trial.png` (one trial, flips and bevel
/// pattern, the error over trials and the targeting-error histogram), and `fig5.png` with all
/// sets, one row each. Returns the files written.
pub fn bench_figures(dir: &Path, sets: &[BenchSet], report: &BenchReport) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create the directory", dir.display()))?;
    let mut written = Vec::new();
    let data: Vec<fig5::SetData> = sets
        .iter()
        .zip(&report.sets)
        .map(|(set, result)| {
            fig5::SetData::compute(
                set,
                result,
                ENVELOPE_TRIALS.min(report.trials_per_set.max(1)),
            )
        })
        .collect();
    for d in &data {
        let path = dir.join(format!("{}.png", d.id));
        set_figures(&path, d)?;
        written.push(path);
    }
    let path = dir.join("fig5.png");
    let rows = data.len().max(1);
    {
        let root = BitMapBackend::new(&path, (1800, 420 * rows as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        for (area, d) in root.split_evenly((rows, 1)).iter().zip(&data) {
            draw_set_row(area, d)?;
        }
        root.present().map_err(plot_err)?;
    }
    written.push(path);
    Ok(written)
}

/// Turn a plotters error into anyhow (plotters' errors borrow the backend's error type).
pub(crate) fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing a figure failed: {e:?}")
}

/// A padded range covering `values` (at least `min_span` wide).
pub(crate) fn padded(values: impl Iterator<Item = f64>, min_span: f64) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let mid = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo)).max(0.5 * min_span) * 1.1;
    (mid - half)..(mid + half)
}
