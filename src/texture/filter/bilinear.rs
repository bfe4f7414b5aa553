//! Bilinear interpolation between the four texel centres around the footprint's
//! centre (glTF LINEAR; OpenGL 4.6 §8.14.2): texel centres sit at `i + 0.5`.

use super::{lerp4, Filter, TexelFootprint};
use crate::texture::level::TexelLevel;
use crate::texture::wrap::floor_index;
use crate::texture::WrapMode;

/// Bilinear interpolation of `level` at `(x, y)` in that level's texel space.
pub fn bilinear(level: &TexelLevel, x: f64, y: f64, ws: WrapMode, wt: WrapMode) -> [f32; 4] {
    let (x, y) = (x - 0.5, y - 0.5);
    let (i, j) = (floor_index(x), floor_index(y));
    let fx = (x - i as f64).clamp(0.0, 1.0) as f32;
    let fy = (y - j as f64).clamp(0.0, 1.0) as f32;
    let top = lerp4(level.fetch(i, j, ws, wt), level.fetch(i + 1, j, ws, wt), fx);
    let bottom = lerp4(level.fetch(i, j + 1, ws, wt), level.fetch(i + 1, j + 1, ws, wt), fx);
    lerp4(top, bottom, fy)
}

/// Bilinear interpolation at the centre; the footprint's extent is ignored.
pub struct BilinearFilter {
    level: TexelLevel,
    wrap: (WrapMode, WrapMode),
}

impl BilinearFilter {
    /// Wraps `level` with the sampler's modes.
    pub fn new(level: TexelLevel, wrap_s: WrapMode, wrap_t: WrapMode) -> Self {
        Self { level, wrap: (wrap_s, wrap_t) }
    }
}

impl Filter for BilinearFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        bilinear(&self.level, fp.center.x, fp.center.y, self.wrap.0, self.wrap.1)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.level.bytes() as f64 / (f64::from(self.level.width()) * f64::from(self.level.height()))
    }
}
