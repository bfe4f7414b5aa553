//! Light transport: the direct and path-tracing integrators.
//!
//! Both start from a shaded surface point (the primary hit, whose textures the caller
//! filtered over the pixel bundle's footprint) and return the light it reflects
//! towards the viewer. `direct` gathers light that arrives straight from emitters:
//! punctual lights (deterministic shadow rays), the environment and emissive triangles
//! (each sampled, combined with BSDF sampling by MIS). `path` continues the BSDF
//! samples through the scene ([`path`]): next-event estimation at every vertex, MIS
//! with the power heuristic throughout, Russian roulette, and ray-cone footprints
//! ([`cone`]) so textures seen after the first bounce are SAT-filtered too.
//!
//! Pieces: [`emitters`] (area lights by power), [`surface`] (a hit turned into a
//! shading point with its cone footprint), [`regularize`] (no lobe after a bounce
//! narrower than the path so far: caustic fireflies traded for a small bias),
//! [`path`] (the estimator, step by step), [`batch`] (paths advanced together, their
//! rays traced in sorted packets).

// The estimator's parts: renderer internals (hidden from the docs).
#[doc(hidden)]
pub mod batch;
#[doc(hidden)]
pub mod cone;
#[doc(hidden)]
pub mod emitters;
#[doc(hidden)]
pub mod path;
#[doc(hidden)]
pub mod regularize;
#[doc(hidden)]
pub mod surface;

#[cfg(test)]
mod batch_tests;
#[cfg(test)]
mod render_tests;
#[cfg(test)]
mod transmission_tests;

pub use emitters::Emitters;
// The renderer's handles on the estimator (hidden from the docs).
#[doc(hidden)]
pub use batch::{PathBatch, PathRequest, DEFAULT_PATH_BATCH};
#[doc(hidden)]
pub use cone::RayCone;
#[doc(hidden)]
pub use path::{PathCounters, Tracer};
#[doc(hidden)]
pub use surface::ShadingPoint;

/// Which estimator lights a surface (`--integrator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum IntegratorKind {
    /// Light arriving directly from lights, environment and emitters.
    #[default]
    Direct,
    /// Full path tracing up to a maximum depth.
    Path,
}

/// Default `--max-depth`.
pub const DEFAULT_MAX_DEPTH: u32 = 8;
