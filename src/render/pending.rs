//! Samples whose radiance waits for their paths.
//!
//! Shading a camera bundle ([`super::shade`]) composites its layers front to back:
//! `rgb = sum_k w_k c_k` with `w_k` the layer's coverage times what the layers in front
//! let through, then the background. With a tracer, a layer's colour is its emission
//! plus the light a path finds from it, and that path is traced later, with the rest of
//! the tile's paths ([`crate::integrator::batch`]). So shading records the terms
//! `(w_k, c_k, path)` and [`PendingSamples::value`] sums them once the batch has run, in
//! the same order and with the same arithmetic as compositing on the spot.

use super::shade::SampleValue;
use crate::film::VisibleSurface;
use crate::integrator::{PathBatch, PathCounters, PathRequest, Tracer};
use glam::Vec3;

/// No path behind a term.
const NO_PATH: u32 = u32::MAX;

/// One layer's share of a sample: `weight (color + path result)`.
#[derive(Clone, Copy, Debug)]
struct Term {
    weight: f32,
    color: Vec3,
    path: u32,
}

/// A shaded sample whose colour is summed once the paths are traced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendingSample {
    /// Accumulated opacity (final).
    pub alpha: f32,
    /// The first visible surface (final).
    pub surface: Option<VisibleSurface>,
    first: u32,
    len: u32,
}

/// The terms and paths of the samples of a tile (one per render worker, reused).
#[derive(Default)]
pub struct PendingSamples {
    terms: Vec<Term>,
    paths: PathBatch,
    /// Terms of the sample being shaded start here.
    open: usize,
    /// Whether the sample being shaded has queued a path (later ones continue its
    /// sample sequence).
    chained: bool,
}

impl PendingSamples {
    /// Forgets every sample and path.
    pub fn clear(&mut self) {
        self.terms.clear();
        self.paths.clear();
        self.open = 0;
        self.chained = false;
    }

    /// Begins a sample.
    pub fn begin(&mut self) {
        self.open = self.terms.len();
        self.chained = false;
    }

    /// Adds `weight * color` to the sample being shaded.
    pub fn add(&mut self, weight: f32, color: Vec3) {
        self.terms.push(Term { weight, color, path: NO_PATH });
    }

    /// Adds `weight * (color + L)`, `L` the light the path `request` finds; its
    /// sampler is used only by the sample's first path (later ones continue it).
    pub fn add_path(&mut self, weight: f32, color: Vec3, mut request: PathRequest) {
        if self.chained {
            request.sampler = None;
        }
        self.chained = true;
        let path = self.paths.push(request) as u32;
        self.terms.push(Term { weight, color, path });
    }

    /// Ends the sample being shaded with its final opacity and first surface.
    pub fn finish(&mut self, alpha: f32, surface: Option<VisibleSurface>) -> PendingSample {
        let first = self.open as u32;
        PendingSample { alpha, surface, first, len: (self.terms.len() - self.open) as u32 }
    }

    /// Paths queued.
    pub fn paths(&self) -> usize {
        self.paths.len()
    }

    /// Traces every queued path with `tracer`.
    pub fn run(&mut self, tracer: &Tracer<'_>) -> PathCounters {
        self.paths.run(tracer)
    }

    /// The value of `s` (after [`Self::run`]).
    pub fn value(&self, s: &PendingSample) -> SampleValue {
        let mut rgb = Vec3::ZERO;
        let (a, b) = (s.first as usize, (s.first + s.len) as usize);
        for t in self.terms.get(a..b).unwrap_or(&[]) {
            let color = if t.path == NO_PATH {
                t.color
            } else {
                t.color + self.paths.result(t.path as usize)
            };
            rgb += t.weight * color;
        }
        SampleValue { rgb, alpha: s.alpha, surface: s.surface }
    }
}
