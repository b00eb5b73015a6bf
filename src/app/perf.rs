//! Frame statistics for `--fps-report`: presented frames per second and the app's own work per
//! frame (session update + UI build + scene render + waiting for that render), in ms.

use std::time::Instant;

/// Collected frame timings.
#[derive(Debug, Clone)]
pub struct FrameStats {
    start: Instant,
    /// Work per frame, ms.
    pub work_ms: Vec<f64>,
    /// eframe's own CPU time per frame (previous frame, whole integration), ms.
    pub cpu_ms: Vec<f64>,
}

impl Default for FrameStats {
    fn default() -> Self {
        Self {
            start: Instant::now(),
            work_ms: Vec::new(),
            cpu_ms: Vec::new(),
        }
    }
}

fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let i = ((p / 100.0) * (s.len() - 1) as f64).round() as usize;
    s[i.min(s.len() - 1)]
}

impl FrameStats {
    /// Record one frame's work, ms.
    pub fn push(&mut self, work_ms: f64, cpu_ms: Option<f64>) {
        self.work_ms.push(work_ms);
        if let Some(c) = cpu_ms {
            self.cpu_ms.push(c);
        }
    }

    /// Frames recorded.
    pub fn frames(&self) -> usize {
        self.work_ms.len()
    }

    /// Work percentile p (0–100), ms.
    pub fn work_percentile(&self, p: f64) -> f64 {
        percentile(&self.work_ms, p)
    }

    /// The one-line report, e.g. `612 frames, 15.2 fps presented, work p50 6.1 ms, p95 9.8 ms`.
    pub fn report(&self) -> String {
        let secs = self.start.elapsed().as_secs_f64();
        let fps = if secs > 0.0 {
            self.frames() as f64 / secs
        } else {
            0.0
        };
        let mut line = format!(
            "{} frames, {:.1} fps presented, work p50 {:.1} ms, p95 {:.1} ms",
            self.frames(),
            fps,
            self.work_percentile(50.0),
            self.work_percentile(95.0)
        );
        if !self.cpu_ms.is_empty() {
            line += &format!(
                " (eframe frame CPU incl. tessellation and UI paint: p50 {:.1} ms, p95 {:.1} ms)",
                percentile(&self.cpu_ms, 50.0),
                percentile(&self.cpu_ms, 95.0)
            );
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles() {
        let mut s = FrameStats::default();
        for i in 1..=100 {
            s.push(i as f64, None);
        }
        assert_eq!(s.work_percentile(50.0), 51.0);
        assert_eq!(s.work_percentile(95.0), 95.0);
        assert!(s.report().starts_with("100 frames, "));
    }
}
