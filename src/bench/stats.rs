//! Summaries of repeated timings.

/// Median, minimum and maximum of a set of timings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Median in seconds (mean of the middle two for an even count).
    pub median: f64,
    /// Fastest run.
    pub min: f64,
    /// Slowest run.
    pub max: f64,
    /// Number of runs.
    pub runs: usize,
}

impl Timing {
    /// Summarises `seconds`; `None` when empty or any value is not finite.
    pub fn from_runs(seconds: &[f64]) -> Option<Self> {
        if seconds.is_empty() || seconds.iter().any(|s| !s.is_finite()) {
            return None;
        }
        let mut s = seconds.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
        Some(Self { median, min: s[0], max: s[n - 1], runs: n })
    }

    /// `(max - min) / median`: how far apart the runs were, as a fraction of the median.
    pub fn spread(&self) -> f64 {
        if self.median > 0.0 {
            (self.max - self.min) / self.median
        } else {
            0.0
        }
    }
}
