//! The benchmark engine behind `satrender bench` and the criterion benches.
//!
//! It traces the renderer's primary bundles (five rays per pixel) of a scene through
//! every backend and packet [`Strategy`], at several thread counts, and reports
//! bundles/s, rays/s, hit fraction, build time and memory, with a checksum of the
//! per-pixel results that must agree across strategies ([`checksum`]).
//!
//! - [`layout`]: the frame's rays per tile in each ray order;
//! - [`strategy`]: orders plus group widths;
//! - [`backend`]: which backends, which strategies each runs;
//! - [`engine`]: verify, then time round-robin;
//! - [`render`]: whole renders per filter with a stage breakdown;
//! - [`report`]: table and JSON; [`stats`]: medians;
//! - [`terrain`]: the generated large scene;
//! - [`instanced`]: the generated instanced scene (one mesh, 10,000 instances).

pub mod backend;
pub mod checksum;
pub mod engine;
pub mod instanced;
pub mod layout;
pub mod render;
pub mod report;
pub mod stats;
pub mod strategy;
pub mod terrain;

pub use backend::Backend;
pub use engine::{bench_scene, BenchConfig};
pub use strategy::Strategy;

use crate::render::RenderError;

/// Why a benchmark could not produce trustworthy numbers.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The settings make no sense.
    #[error("bench settings: {0}")]
    Config(String),
    /// A backend could not be built.
    #[error("{scene}: building {backend} failed: {source}")]
    Build {
        /// Scene name.
        scene: String,
        /// Backend name.
        backend: &'static str,
        /// The backend's error.
        source: RenderError,
    },
    /// Two strategies (or thread counts) of one backend traced different results.
    #[error("{scene}: {backend} {strategy} on {threads} thread(s) disagrees with {backend} {reference} on {rays} rays (first at pixel {first_pixel:?}): a backend bug, not a benchmark row")]
    ChecksumMismatch {
        /// Scene name.
        scene: String,
        /// Backend name.
        backend: &'static str,
        /// The strategy that disagreed.
        strategy: &'static str,
        /// Its thread count.
        threads: usize,
        /// The backend's first strategy, which it was compared with.
        reference: &'static str,
        /// Differing rays.
        rays: usize,
        /// First pixel with a differing ray.
        first_pixel: Option<(u32, u32)>,
    },
    /// Two backends disagree on more rays than edge ties explain.
    #[error("{scene}: {backend} and {reference} hit different triangles on {rays} of {total} rays (at most {allowed} edge ties allowed; first at pixel {first_pixel:?})")]
    BackendDisagreement {
        /// Scene name.
        scene: String,
        /// Backend checked.
        backend: &'static str,
        /// Reference backend.
        reference: &'static str,
        /// Differing rays.
        rays: usize,
        /// Rays compared.
        total: usize,
        /// Most differing rays accepted.
        allowed: usize,
        /// First pixel with a differing ray.
        first_pixel: Option<(u32, u32)>,
    },
}
