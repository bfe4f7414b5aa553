//! Where a render's time goes: stage timers for `satrender bench`'s render rows.
//!
//! Off by default ([`super::Renderer::set_profiling`]); when on, the renderer reads the
//! clock at stage boundaries: per tile around tracing and the film copy, per shaded
//! surface before the footprints, after them, after the material evaluation (texture
//! filtering) and after lighting, per pixel around its edge tests, and per refinement
//! level around the lattice's rays and tests. About six clock reads per pixel (tens
//! of ns each), so a profiled render is a little slower than an unprofiled one; the
//! bench reports throughput from unprofiled runs and the breakdown from a profiled
//! one. What no stage covers (bundle reads, the shaded hit's surface interpolation,
//! background, sampling, the per-pixel sample combination) is the rest of the wall
//! time.

use std::time::Instant;

/// Nanoseconds spent per stage, summed over threads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StageTimes {
    /// Tracing the primary bundles (`TracedTile::trace`).
    pub trace_ns: u64,
    /// UV footprints from the bundles.
    pub footprint_ns: u64,
    /// Material evaluation: every texture lookup (the filter) plus the glTF parameter
    /// assembly around it.
    pub filter_ns: u64,
    /// Lighting: BRDF, lights, shadow rays, sampled light.
    pub shade_ns: u64,
    /// Copying finished tiles into the film (under its lock).
    pub film_ns: u64,
    /// Adaptive antialiasing's own work: the edge tests of every pixel (with their
    /// light-mask shadow probes), describing and testing the refinement lattice, and
    /// grouping refined pixels' points by surface. The lattice's rays count as
    /// tracing, the shading of the groups as footprint, filter and shade.
    pub detect_ns: u64,
}

impl StageTimes {
    /// Adds `other`'s times.
    pub fn add(&mut self, other: &StageTimes) {
        self.trace_ns += other.trace_ns;
        self.footprint_ns += other.footprint_ns;
        self.filter_ns += other.filter_ns;
        self.shade_ns += other.shade_ns;
        self.film_ns += other.film_ns;
        self.detect_ns += other.detect_ns;
    }

    /// Sum of the stages.
    pub fn total_ns(&self) -> u64 {
        self.trace_ns
            + self.footprint_ns
            + self.filter_ns
            + self.shade_ns
            + self.film_ns
            + self.detect_ns
    }
}

/// A clock read when profiling, `None` otherwise.
#[inline]
pub fn start(profile: bool) -> Option<Instant> {
    profile.then(Instant::now)
}

/// Adds the time since `since` to `acc` and returns the new stage's start (nothing
/// when not profiling).
#[inline]
pub fn lap(since: Option<Instant>, acc: &mut u64) -> Option<Instant> {
    since.map(|t| {
        let now = Instant::now();
        *acc += now.duration_since(t).as_nanos() as u64;
        now
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laps_accumulate_only_when_profiling() {
        let mut acc = 0;
        assert!(lap(start(false), &mut acc).is_none());
        assert_eq!(acc, 0);
        let t = start(true);
        std::thread::sleep(std::time::Duration::from_millis(2));
        assert!(lap(t, &mut acc).is_some());
        assert!(acc >= 2_000_000, "{acc}");
        let mut s = StageTimes { trace_ns: 1, filter_ns: 2, ..Default::default() };
        s.add(&StageTimes { shade_ns: 3, film_ns: 4, footprint_ns: 5, ..Default::default() });
        assert_eq!(s.total_ns(), 15);
    }
}
