//! Choosing and building the intersection backend.

use super::RenderError;
use crate::accel::brute::BruteForce;
use crate::accel::bvh::Bvh;
use crate::accel::Accel;
use crate::scene::Scene;

/// An intersection backend selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// Debian's Embree (feature `embree`).
    Embree,
    /// The pure-Rust BVH.
    Bvh,
    /// Brute force over every triangle (tests and tiny scenes only).
    Brute,
}

impl Backend {
    /// Embree when compiled in, else the BVH.
    pub fn default_for_build() -> Self {
        if cfg!(feature = "embree") {
            Backend::Embree
        } else {
            Backend::Bvh
        }
    }

    /// Name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Embree => "embree",
            Backend::Bvh => "bvh",
            Backend::Brute => "brute",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "embree" => Some(Backend::Embree),
            "bvh" => Some(Backend::Bvh),
            "brute" => Some(Backend::Brute),
            _ => None,
        }
    }
}

/// Builds `backend` over the scene's meshes.
pub fn build_accel(scene: &Scene, backend: Backend) -> Result<Box<dyn Accel>, RenderError> {
    let meshes = scene.triangle_meshes();
    match backend {
        Backend::Brute => Ok(Box::new(BruteForce::build(&meshes)?)),
        Backend::Bvh => Ok(Box::new(Bvh::build(&meshes)?)),
        #[cfg(feature = "embree")]
        Backend::Embree => Ok(Box::new(crate::accel::embree_backend::EmbreeAccel::build(&meshes)?)),
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(RenderError::Unavailable(backend.name())),
    }
}
