//! Which backends the benchmark compares and which strategies each runs.
//!
//! Backends are the renderer's ([`crate::render::Backend`], built by
//! [`crate::render::build_accel`]), so the bench measures exactly what `render` uses.

use super::checksum::EDGE_TIE_TOLERANCE;
use super::Strategy;
use crate::accel::{Accel, AccelStats};
pub use crate::render::Backend;
use crate::render::{build_accel, RenderError};
use crate::scene::Scene;
use std::time::Instant;

/// Every backend compiled into this build, Embree (the reference) first.
pub fn compiled() -> Vec<Backend> {
    let mut all = Vec::new();
    if cfg!(feature = "embree") {
        all.push(Backend::Embree);
    }
    all.extend([Backend::Bvh, Backend::Brute]);
    all
}

/// The backends `satrender bench` runs by default: all but brute force.
pub fn defaults() -> Vec<Backend> {
    compiled().into_iter().filter(|&b| b != Backend::Brute).collect()
}

/// The strategies measured on `backend`.
pub fn strategies(backend: Backend) -> &'static [Strategy] {
    match backend {
        Backend::Embree => &[
            Strategy::Single,
            Strategy::FourPlusOne,
            Strategy::Packet8,
            Strategy::Packet16x3,
            Strategy::SharedCornersRays,
            Strategy::SharedCorners,
        ],
        Backend::Bvh | Backend::Brute => {
            &[Strategy::Single, Strategy::Bundle, Strategy::SharedCorners]
        }
    }
}

/// Largest fraction of rays on which `backend`'s strategies may disagree with its first
/// one. Embree's single-ray kernel (rtcIntersect1) and its packet kernels
/// (rtcIntersect4/8/16) are separate code that rounds differently, so a ray through an
/// edge shared by two triangles may report either (measured: DamagedHelmet 600x600, one
/// shared corner ray of 1.08 M, triangles 0x817 and 0x8f0). The BVH and brute force run
/// one test for every strategy and must agree exactly.
pub fn strategy_ties(backend: Backend) -> f64 {
    match backend {
        Backend::Embree => EDGE_TIE_TOLERANCE,
        Backend::Bvh | Backend::Brute => 0.0,
    }
}

/// Builds `backend` over `scene`, timing the build.
pub fn build(backend: Backend, scene: &Scene) -> Result<BuiltAccel, RenderError> {
    let start = Instant::now();
    let accel = build_accel(scene, backend)?;
    Ok(BuiltAccel::new(backend, accel, start))
}

/// Name of the raw-C Embree baseline's rows.
pub const EMBREE_C: &str = "embree-c";

/// Builds `backend` over `scene`; for Embree also the raw-C baseline over the same
/// Embree scene ([`EMBREE_C`], shared-corner blocks only), so that every run measures
/// the wrapper's overhead.
pub fn build_with_baseline(
    backend: Backend,
    scene: &Scene,
) -> Result<Vec<BuiltAccel>, RenderError> {
    // The raw-C baseline reads Embree's ids untranslated: flat scenes only.
    #[cfg(feature = "embree")]
    if backend == Backend::Embree
        && scene.with_instanced(|s| crate::accel::instance::is_flat(s.meshes, s.instances))
    {
        let start = Instant::now();
        let accel = crate::accel::embree_backend::EmbreeAccel::build(&scene.triangle_meshes())?;
        let c = accel.c_baseline();
        let wrapper = BuiltAccel::new(backend, Box::new(accel), start);
        let baseline = BuiltAccel {
            name: EMBREE_C,
            strategies: &[Strategy::SharedCorners],
            accel: Box::new(c),
            build_seconds: wrapper.build_seconds,
            stats: wrapper.stats.clone(),
            strategy_ties: 0.0,
        };
        return Ok(vec![wrapper, baseline]);
    }
    Ok(vec![build(backend, scene)?])
}

impl BuiltAccel {
    /// `backend`'s structure `accel`, whose build started at `start`, with its stats,
    /// strategies and their tie allowance.
    fn new(backend: Backend, accel: Box<dyn Accel>, start: Instant) -> Self {
        let build_seconds = start.elapsed().as_secs_f64();
        let stats = accel.stats();
        Self {
            name: backend.name(),
            strategies: strategies(backend),
            accel,
            build_seconds,
            stats,
            strategy_ties: strategy_ties(backend),
        }
    }
}

/// A built backend with its build facts: what the engine measures.
pub struct BuiltAccel {
    /// Backend name (`"embree"` rows are the reference of the ratio column).
    pub name: &'static str,
    /// The strategies to measure on it.
    pub strategies: &'static [Strategy],
    /// The structure.
    pub accel: Box<dyn Accel>,
    /// Wall-clock build time measured by the benchmark, in seconds.
    pub build_seconds: f64,
    /// What the backend reports about itself (memory, triangle count).
    pub stats: AccelStats,
    /// Largest fraction of rays on which this backend's strategies may disagree with
    /// its first one: 0 when every strategy runs the same intersection code.
    pub strategy_ties: f64,
}
