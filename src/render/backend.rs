//! Choosing and building the intersection backend.

use super::RenderError;
use crate::accel::brute::BruteForce;
use crate::accel::Accel;
use crate::scene::Scene;

/// An intersection backend selectable on the command line (`--backend`, parsed by
/// [`clap::ValueEnum`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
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
}

/// Builds `backend` over the scene's meshes and instances (two-level when the scene
/// is instanced, flat otherwise).
pub fn build_accel(scene: &Scene, backend: Backend) -> Result<Box<dyn Accel>, RenderError> {
    scene.with_instanced(|s| match backend {
        Backend::Brute => Ok(Box::new(BruteForce::build_instanced(s)?) as Box<dyn Accel>),
        Backend::Bvh => Ok(crate::accel::bvh::build_scene(s)?),
        #[cfg(feature = "embree")]
        Backend::Embree => {
            Ok(Box::new(crate::accel::embree_backend::EmbreeAccel::build_instanced(s)?) as _)
        }
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(RenderError::Unavailable(backend.name())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn command_line_names_are_the_names() {
        for &b in Backend::value_variants() {
            let v = b.to_possible_value().expect("no variant is skipped");
            assert_eq!(v.get_name(), b.name());
            assert_eq!(Backend::from_str(&b.name().to_uppercase(), true), Ok(b));
        }
        assert!(Backend::from_str("optix", true).is_err());
    }
}
