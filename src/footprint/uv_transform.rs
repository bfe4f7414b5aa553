//! `KHR_texture_transform` as an affine map of UV coordinates. It lives here, below the
//! scene module, because footprints are transformed by it ([`super::UvFootprint::transformed`]);
//! the scene re-exports it for materials.
//!
//! The extension (KHR_texture_transform README, "Overview") defines
//! `uv' = T * R * S * (u, v, 1)`: scale first, then rotation "counter-clockwise around
//! the origin", then offset. With UVs as images are displayed (u right, v down) that is
//! `u' = c u + s v`, `v' = -s u + c v` for `c = cos(rotation)`, `s = sin(rotation)`
//! (a quarter turn takes +u to -v), which is what three.js does and what the
//! TextureTransformTest sample's screenshot shows.

use glam::Vec2;

/// `KHR_texture_transform` as an affine map of UV: `uv' = matrix * uv + offset`
/// (spec: translation * rotation * scale, rotation counter-clockwise in UV).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// The 2x2 linear part, columns as in glam; footprints are transformed by it too.
    pub matrix: glam::Mat2,
    /// Translation.
    pub offset: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        Self { matrix: glam::Mat2::IDENTITY, offset: Vec2::ZERO }
    }
}

impl UvTransform {
    /// Builds the transform from the extension's offset, rotation (radians) and scale.
    pub fn from_offset_rotation_scale(offset: Vec2, rotation: f32, scale: Vec2) -> Self {
        let (s, c) = rotation.sin_cos();
        // KHR_texture_transform: rotation matrix [[c, s], [-s, c]] (row-major) applied
        // after scale and before translation.
        let rot = glam::Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c));
        Self { matrix: rot * glam::Mat2::from_diagonal(scale), offset }
    }

    /// Applies the transform to a UV point.
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        self.matrix * uv + self.offset
    }
}
