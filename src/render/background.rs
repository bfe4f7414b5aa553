//! What a camera ray that hits nothing sees, and the alpha it writes.
//!
//! EXR colour is premultiplied by alpha (OpenEXR's "Interpreting OpenEXR Deep Pixels"
//! and technical introduction: `over` is `A + (1 - A.alpha) B` on premultiplied
//! values). A background that is part of the picture (the sky colour, black) is
//! therefore opaque, `A = 1`; one meant to be replaced in compositing is absent:
//! `RGB = 0, A = 0`, so surfaces keep their coverage as alpha (fractional at
//! antialiased silhouettes) and composite over a plate without adding anything.

use crate::shading::Lighting;
use glam::Vec3;

/// The background behind all surfaces (`--background`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Background {
    /// The scene's sky radiance ([`Lighting::background`]: the default rig's sky, black
    /// for files with their own lights), opaque.
    #[default]
    #[value(help = "The sky colour (the default rig's sky; black for files with lights), opaque")]
    Sky,
    /// Black, opaque.
    Black,
    /// Nothing: `RGB = 0, A = 0`.
    Transparent,
    /// The environment map (`--env`), averaged over the pixel's footprint on it,
    /// opaque; the sky radiance when no map is loaded.
    Env,
}

impl Background {
    /// Premultiplied radiance and alpha seen by a ray that hits nothing.
    pub fn seen(self, lighting: &Lighting) -> (Vec3, f32) {
        match self {
            Background::Sky | Background::Env => (lighting.background, 1.0),
            Background::Black => (Vec3::ZERO, 1.0),
            Background::Transparent => (Vec3::ZERO, 0.0),
        }
    }
}
