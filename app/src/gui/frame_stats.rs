//! Frame-time statistics of the running app (`fabco app --frame-stats`): wall-clock time
//! between frames over a measured window, printed as mean, median, 95th percentile and fps.

use std::time::Instant;

/// Collects frame intervals.
#[derive(Debug, Default)]
pub struct FrameStats {
    last: Option<Instant>,
    intervals_ms: Vec<f64>,
    /// What is measured ("feedback view auto-rotating at 1280x720").
    pub label: String,
}

impl FrameStats {
    /// Start a window called `label`.
    pub fn start(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            ..Self::default()
        }
    }

    /// Call once per frame.
    pub fn frame(&mut self) {
        let now = Instant::now();
        if let Some(l) = self.last {
            self.intervals_ms.push(now.duration_since(l).as_secs_f64() * 1e3);
        }
        self.last = Some(now);
    }

    /// Frames measured.
    pub fn len(&self) -> usize {
        self.intervals_ms.len()
    }

    /// True before two frames.
    pub fn is_empty(&self) -> bool {
        self.intervals_ms.is_empty()
    }

    /// "label: N frames, mean X ms (Y fps), median, p95".
    pub fn summary(&self) -> String {
        let mut v = self.intervals_ms.clone();
        if v.is_empty() {
            return format!("{}: no frames", self.label);
        }
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        format!(
            "{}: {} frames, mean {mean:.2} ms ({:.1} fps), median {:.2} ms, p95 {:.2} ms, max {:.2} ms",
            self.label,
            v.len(),
            1000.0 / mean,
            q(0.5),
            q(0.95),
            v[v.len() - 1]
        )
    }
}
