//! The intersection backends the benchmark compares, and which strategies each runs.

use super::Strategy;
use crate::accel::brute::BruteForce;
use crate::accel::bvh::Bvh;
#[cfg(feature = "embree")]
use crate::accel::embree_backend::EmbreeAccel;
use crate::accel::{Accel, AccelError, AccelStats, TriangleMesh};
use std::time::Instant;

/// A backend the benchmark can build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BackendKind {
    /// Debian's Embree (feature `embree`), default options (robust, coherent packets).
    #[cfg(feature = "embree")]
    Embree,
    /// The pure-Rust BVH.
    Bvh,
    /// Brute force: every triangle for every ray (tests and tiny scenes only).
    Brute,
}

impl BackendKind {
    /// Name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            #[cfg(feature = "embree")]
            BackendKind::Embree => "embree",
            BackendKind::Bvh => "bvh",
            BackendKind::Brute => "brute",
        }
    }

    /// Parses a name given on the command line.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::all().iter().copied().find(|b| b.name() == name)
    }

    /// Every backend compiled into this build.
    pub fn all() -> &'static [BackendKind] {
        &[
            #[cfg(feature = "embree")]
            BackendKind::Embree,
            BackendKind::Bvh,
            BackendKind::Brute,
        ]
    }

    /// The backends `satrender bench` runs by default (all but brute force).
    pub fn defaults() -> Vec<BackendKind> {
        Self::all().iter().copied().filter(|&b| b != BackendKind::Brute).collect()
    }

    /// The strategies measured on this backend.
    pub fn strategies(self) -> &'static [Strategy] {
        match self {
            #[cfg(feature = "embree")]
            BackendKind::Embree => &[
                Strategy::Single,
                Strategy::FourPlusOne,
                Strategy::Packet8,
                Strategy::Packet16x3,
                Strategy::SharedCorners,
            ],
            BackendKind::Bvh | BackendKind::Brute => {
                &[Strategy::Single, Strategy::Bundle, Strategy::SharedCorners]
            }
        }
    }

    /// Builds the backend over `meshes`, timing the build.
    pub fn build(self, meshes: &[TriangleMesh<'_>]) -> Result<BuiltAccel, AccelError> {
        let start = Instant::now();
        let accel: Box<dyn Accel> = match self {
            #[cfg(feature = "embree")]
            BackendKind::Embree => Box::new(EmbreeAccel::build(meshes)?),
            BackendKind::Bvh => Box::new(Bvh::build(meshes)?),
            BackendKind::Brute => Box::new(BruteForce::build(meshes)?),
        };
        let build_seconds = start.elapsed().as_secs_f64();
        let stats = accel.stats();
        Ok(BuiltAccel {
            name: self.name(),
            strategies: self.strategies(),
            accel,
            build_seconds,
            stats,
        })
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
}
