//! Parameter sweeps: a grid over one or more scenario parameters (see [`super::param`]), the
//! same trials (same master seed and trial indices) at every grid point, and the trade-off
//! between mean targeting error and mean rotations with its Pareto front. Usable as a library
//! (e.g. the app's design panel: a live trade-off over s_s) and by `needlesteer sweep`.
//! Units are the parameters' own (mm, s, rad); errors in mm.

use rayon::prelude::*;
use serde::Serialize;

use super::param::{self, Param};
use crate::montecarlo;
use crate::scenario::Scenario;
use crate::session::{TrialMetrics, lanes};
use crate::stats::TrialStats;

/// Largest number of grid points accepted.
pub const MAX_POINTS: usize = 100_000;

/// One axis of a grid: a parameter and its values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    /// The name as given (e.g. `switching_threshold`).
    pub name: String,
    /// The full dotted key it resolved to (e.g. `controller.switching_threshold`).
    pub key: String,
    /// The values, in order.
    pub values: Vec<f64>,
    #[serde(skip)]
    param: Param,
}

/// A grid: the cartesian product of its axes (the first axis varies slowest).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    /// The axes.
    pub axes: Vec<Axis>,
}

impl Axis {
    /// Parse `name=start:stop:step` (inclusive) or `name=v1,v2,…` against `sc`'s parameters.
    pub fn parse(sc: &Scenario, spec: &str) -> Result<Self, String> {
        let (name, range) = spec
            .split_once('=')
            .ok_or_else(|| format!("`{spec}`: expected NAME=START:STOP:STEP or NAME=V1,V2,… (e.g. switching_threshold=0.2:2.0:0.1)"))?;
        let name = name.trim();
        let param = param::resolve(sc, name)?;
        let values = parse_values(range.trim()).map_err(|e| format!("`{spec}`: {e}"))?;
        if param.integer
            && let Some(v) = values.iter().find(|v| v.fract() != 0.0)
        {
            return Err(format!(
                "`{spec}`: `{}` takes whole numbers, got {v}",
                param.key
            ));
        }
        Ok(Self {
            name: name.to_string(),
            key: param.key.clone(),
            values,
            param,
        })
    }

    /// An axis from already known values (for library callers).
    pub fn new(sc: &Scenario, name: &str, values: Vec<f64>) -> Result<Self, String> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return Err(format!("`{name}`: values must be finite and non-empty"));
        }
        let param = param::resolve(sc, name)?;
        Ok(Self {
            name: name.to_string(),
            key: param.key.clone(),
            values,
            param,
        })
    }
}

/// Parse `start:stop:step` (inclusive, rounded to the inputs' decimals) or `v1,v2,…`.
pub fn parse_values(range: &str) -> Result<Vec<f64>, String> {
    let num = |s: &str| -> Result<f64, String> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a number"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{s}` is not finite"))
        }
    };
    if range.contains(':') {
        let parts: Vec<&str> = range.split(':').collect();
        let [a, b, c] = parts.as_slice() else {
            return Err("a range is START:STOP:STEP (three numbers)".into());
        };
        let (start, stop, step) = (num(a)?, num(b)?, num(c)?);
        if step <= 0.0 {
            return Err(format!("STEP must be > 0, got {step}"));
        }
        if stop < start {
            return Err(format!("STOP ({stop}) must not be below START ({start})"));
        }
        let count = ((stop - start) / step + 1e-9).floor() as usize + 1;
        if count > MAX_POINTS {
            return Err(format!("{count} values; at most {MAX_POINTS}"));
        }
        let decimals = [a, b, c]
            .iter()
            .map(|s| s.trim().split_once('.').map_or(0, |(_, f)| f.len()))
            .max()
            .unwrap_or(0) as i32;
        let scale = 10f64.powi(decimals.min(12));
        Ok((0..count)
            .map(|i| ((start + i as f64 * step) * scale).round() / scale)
            .collect())
    } else {
        let values = range.split(',').map(num).collect::<Result<Vec<_>, _>>()?;
        if values.is_empty() {
            return Err("no values".into());
        }
        Ok(values)
    }
}

impl Grid {
    /// Parse `--param` specs against `sc`.
    pub fn parse(sc: &Scenario, specs: &[String]) -> Result<Self, String> {
        if specs.is_empty() {
            return Err(format!(
                "give at least one --param NAME=START:STOP:STEP. {}",
                param::allowed_names(sc)
            ));
        }
        let axes = specs
            .iter()
            .map(|s| Axis::parse(sc, s))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(format!("`{}` is given twice", a.key));
            }
        }
        let grid = Self { axes };
        if grid.len() > MAX_POINTS {
            return Err(format!(
                "the grid has {} points; at most {MAX_POINTS}",
                grid.len()
            ));
        }
        Ok(grid)
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// True for a grid without points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values of point `index` (first axis slowest).
    pub fn point(&self, mut index: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.axes.len()];
        for (k, axis) in self.axes.iter().enumerate().rev() {
            let n = axis.values.len();
            out[k] = axis.values[index % n];
            index /= n;
        }
        out
    }

    /// The scenario at every grid point, validated; an error names the point and the key.
    pub fn scenarios(&self, base: &Scenario) -> Result<Vec<Scenario>, String> {
        (0..self.len())
            .map(|i| {
                let values = self.point(i);
                let pairs: Vec<(&Param, f64)> = self
                    .axes
                    .iter()
                    .map(|a| &a.param)
                    .zip(values.iter().copied())
                    .collect();
                param::apply(base, &pairs)
                    .map_err(|e| format!("at {}: {e}", self.describe(&values)))
            })
            .collect()
    }

    /// `name = value, …` for one point.
    pub fn describe(&self, values: &[f64]) -> String {
        self.axes
            .iter()
            .zip(values)
            .map(|(a, v)| format!("{} = {v}", a.name))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// One grid point's result.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Parameter values, in axis order.
    pub values: Vec<f64>,
    /// Statistics over the trials at this point.
    pub stats: TrialStats,
    /// True when on the Pareto front of (mean rotations, mean targeting error).
    pub pareto: bool,
}

/// A whole sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    /// The grid.
    pub grid: Grid,
    /// Trials per point.
    pub trials: u64,
    /// Master seed (the same trials at every point).
    pub seed: u64,
    /// Points in grid order.
    pub points: Vec<SweepPoint>,
    /// Indices of the Pareto-optimal points, by increasing mean rotations.
    pub pareto_front: Vec<usize>,
}

/// Run `trials` trials at every point of `grid` over `base` with master seed `seed`.
pub fn sweep_grid(
    base: &Scenario,
    grid: &Grid,
    trials: u64,
    seed: u64,
) -> Result<SweepResult, String> {
    sweep_grid_with_progress(base, grid, trials, seed, |_| {})
}

/// [`sweep_grid`] with a progress callback (total trials done, out of points × trials).
///
/// All (point, trial) pairs of a batch of points run in one parallel pass, so small per-point
/// trial counts still keep every core busy; results are collected in order and summarised per
/// point, so the sweep is bit-identical whatever the thread count.
pub fn sweep_grid_with_progress<F: FnMut(u64)>(
    base: &Scenario,
    grid: &Grid,
    trials: u64,
    seed: u64,
    mut progress: F,
) -> Result<SweepResult, String> {
    if trials == 0 {
        return Err("trials must be at least 1".into());
    }
    let scenarios = grid.scenarios(base)?;
    let per_batch = (8192 / trials as usize).max(1);
    let mut stats = Vec::with_capacity(scenarios.len());
    for (b, chunk) in scenarios.chunks(per_batch).enumerate() {
        // Blocks of one point's trials, each run in lock-step lanes, in (point, trial) order.
        let blocks = trials.div_ceil(montecarlo::BLOCK);
        let metrics: Vec<TrialMetrics> = (0..chunk.len() as u64 * blocks)
            .into_par_iter()
            .flat_map_iter(|j| {
                let from = (j % blocks) * montecarlo::BLOCK;
                let to = (from + montecarlo::BLOCK).min(trials);
                lanes::simulate_range(&chunk[(j / blocks) as usize], seed, from..to)
            })
            .collect();
        stats.extend(metrics.chunks(trials as usize).map(TrialStats::from_trials));
        progress(((b * per_batch + chunk.len()) as u64) * trials);
    }
    let front = pareto_front(&stats);
    let points = stats
        .into_iter()
        .enumerate()
        .map(|(i, s)| SweepPoint {
            values: grid.point(i),
            stats: s,
            pareto: front.contains(&i),
        })
        .collect();
    Ok(SweepResult {
        grid: grid.clone(),
        trials,
        seed,
        points,
        pareto_front: front,
    })
}

/// Indices of the points not dominated in (mean rotations, mean |targeting error|), both
/// minimised, sorted by mean rotations.
pub fn pareto_front(stats: &[TrialStats]) -> Vec<usize> {
    let key = |s: &TrialStats| (s.mean_rotations, s.target_mean_abs_error_mm);
    let mut front: Vec<usize> = (0..stats.len())
        .filter(|&i| {
            let (ri, ei) = key(&stats[i]);
            !stats.iter().any(|o| {
                let (r, e) = key(o);
                r <= ri && e <= ei && (r < ri || e < ei)
            })
        })
        .collect();
    front.sort_by(|&a, &b| {
        key(&stats[a])
            .0
            .total_cmp(&key(&stats[b]).0)
            .then(a.cmp(&b))
    });
    front
}
