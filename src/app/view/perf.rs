//! Frame statistics for `--fps-report`: presented frames per second and the app's own work per
//! frame (session update + UI build + scene render + waiting for that render), in ms, over the
//! whole run and per report interval, with the process's resident memory. Kept in fixed-size
//! histograms, so a day-long soak costs no more memory than a minute.

use std::time::{Duration, Instant};

use crate::process_memory::resident_mb;

/// Histogram bins per ms (0.1 ms bins).
const BINS_PER_MS: f64 = 10.0;
/// Bins: 0–2 s per frame; slower frames land in the last bin.
const BINS: usize = 20_000;

/// Frame times in fixed 0.1 ms bins (percentiles rounded down to 0.1 ms).
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Vec<u32>,
    total: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            counts: vec![0; BINS],
            total: 0,
        }
    }
}

impl Histogram {
    /// Count one value, ms.
    pub fn add(&mut self, ms: f64) {
        let i = if ms.is_finite() && ms > 0.0 {
            ((ms * BINS_PER_MS) as usize).min(BINS - 1)
        } else {
            0
        };
        self.counts[i] = self.counts[i].saturating_add(1);
        self.total += 1;
    }

    /// Values counted.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// True when nothing was counted.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// Percentile p (0–100) as the lower edge of its bin, ms; NaN when empty.
    pub fn percentile(&self, p: f64) -> f64 {
        if self.total == 0 {
            return f64::NAN;
        }
        let rank = ((p / 100.0).clamp(0.0, 1.0) * (self.total - 1) as f64).round() as u64;
        let mut seen = 0u64;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen > rank {
                return i as f64 / BINS_PER_MS;
            }
        }
        (BINS - 1) as f64 / BINS_PER_MS
    }

    fn clear(&mut self) {
        self.counts.fill(0);
        self.total = 0;
    }
}

/// How often `--fps-report` prints an interval line (wall clock).
pub const REPORT_EVERY: Duration = Duration::from_secs(60);

/// Collected frame timings.
#[derive(Debug, Clone)]
pub struct FrameStats {
    start: Instant,
    work: Histogram,
    session: Histogram,
    scene: Histogram,
    cpu: Histogram,
    interval: Histogram,
    interval_start: Instant,
    peak_mb: f64,
}

impl Default for FrameStats {
    fn default() -> Self {
        Self {
            start: Instant::now(),
            work: Histogram::default(),
            session: Histogram::default(),
            scene: Histogram::default(),
            cpu: Histogram::default(),
            interval: Histogram::default(),
            interval_start: Instant::now(),
            peak_mb: 0.0,
        }
    }
}

impl FrameStats {
    /// Record one frame's work, ms (and eframe's CPU time of the previous frame, ms).
    pub fn push(&mut self, work_ms: f64, cpu_ms: Option<f64>) {
        self.work.add(work_ms);
        self.interval.add(work_ms);
        if let Some(c) = cpu_ms {
            self.cpu.add(c);
        }
    }

    /// Record where one frame's work went, ms: advancing the session (stepping, sensing, the
    /// controller, re-planning) and drawing the 3D scene (render and the wait for it).
    pub fn push_phases(&mut self, session_ms: f64, scene_ms: f64) {
        self.session.add(session_ms);
        self.scene.add(scene_ms);
    }

    /// Frames recorded.
    pub fn frames(&self) -> u64 {
        self.work.len()
    }

    /// Work percentile p (0–100) over the whole run, ms.
    pub fn work_percentile(&self, p: f64) -> f64 {
        self.work.percentile(p)
    }

    /// Once [`REPORT_EVERY`] has passed since the last one: the interval line, e.g.
    /// `soak 5.0 min · session 8.33 h · rss 231 MB · 3580 frames · work p50 6.1 ms, p95 9.8 ms`,
    /// about the frames since the last line. `session_s`: the live session's simulated time.
    pub fn interval_report(&mut self, session_s: f64) -> Option<String> {
        self.interval_report_every(REPORT_EVERY, session_s)
    }

    fn interval_report_every(&mut self, every: Duration, session_s: f64) -> Option<String> {
        if self.interval_start.elapsed() < every {
            return None;
        }
        let rss = resident_mb();
        if let Some(r) = rss {
            self.peak_mb = self.peak_mb.max(r);
        }
        let line = format!(
            "soak {:.1} min · session {:.2} h · rss {} · {} frames · work p50 {:.1} ms, p95 {:.1} ms",
            self.start.elapsed().as_secs_f64() / 60.0,
            session_s / 3600.0,
            rss.map_or("n/a".into(), |r| format!("{r:.0} MB")),
            self.interval.len(),
            self.interval.percentile(50.0),
            self.interval.percentile(95.0)
        );
        self.interval.clear();
        self.interval_start = Instant::now();
        Some(line)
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
        if !self.session.is_empty() {
            line += &format!(
                " [of which session p50 {:.1}, p95 {:.1} ms; 3D scene p50 {:.1}, p95 {:.1} ms]",
                self.session.percentile(50.0),
                self.session.percentile(95.0),
                self.scene.percentile(50.0),
                self.scene.percentile(95.0)
            );
        }
        if !self.cpu.is_empty() {
            line += &format!(
                " (eframe frame CPU incl. tessellation and UI paint: p50 {:.1} ms, p95 {:.1} ms)",
                self.cpu.percentile(50.0),
                self.cpu.percentile(95.0)
            );
        }
        if let Some(r) = resident_mb() {
            line += &format!(", rss {r:.0} MB");
            if self.peak_mb > 0.0 {
                line += &format!(" (highest at the minute lines {:.0} MB)", self.peak_mb);
            }
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_within_a_bin() {
        let mut s = FrameStats::default();
        for i in 1..=100 {
            s.push(i as f64, None);
        }
        assert!((s.work_percentile(50.0) - 51.0).abs() <= 0.1);
        assert!((s.work_percentile(95.0) - 95.0).abs() <= 0.1);
        assert!(s.report().starts_with("100 frames, "));
        let mut h = Histogram::default();
        assert!(h.percentile(50.0).is_nan());
        h.add(f64::NAN);
        h.add(1e9);
        assert_eq!(h.len(), 2);
        assert!(h.percentile(100.0) > 1999.0);
    }

    #[test]
    fn the_report_says_where_the_work_went() {
        let mut s = FrameStats::default();
        assert!(!s.report().contains("of which"));
        for i in 0..100 {
            s.push(10.0, None);
            s.push_phases(if i < 90 { 2.0 } else { 9.0 }, 8.0);
        }
        let line = s.report();
        assert!(
            line.contains("[of which session p50 2.0, p95 9.0 ms; 3D scene p50 8.0, p95 8.0 ms]"),
            "{line}"
        );
    }

    #[test]
    fn the_interval_line_covers_the_frames_since_the_last() {
        let mut s = FrameStats::default();
        for _ in 0..10 {
            s.push(4.0, None);
        }
        assert!(
            s.interval_report_every(Duration::from_secs(3600), 0.0)
                .is_none()
        );
        let line = s
            .interval_report_every(Duration::ZERO, 7200.0)
            .expect("due");
        assert!(
            line.contains("session 2.00 h") && line.contains("10 frames"),
            "{line}"
        );
        assert!(line.contains("p95 4.0 ms"), "{line}");
        s.push(8.0, None);
        let line = s
            .interval_report_every(Duration::ZERO, 7200.0)
            .expect("due");
        assert!(
            line.contains(" 1 frames") && line.contains("p50 8.0 ms"),
            "{line}"
        );
        assert_eq!(s.frames(), 11);
    }
}
