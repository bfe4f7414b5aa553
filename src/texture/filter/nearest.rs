//! Point sampling: the texel under the footprint's centre (glTF NEAREST).

use super::{Filter, TexelFootprint};
use crate::texture::level::TexelLevel;
use crate::texture::wrap::floor_index;
use crate::texture::WrapMode;

/// The texel containing the centre; the footprint's extent is ignored.
pub struct NearestFilter {
    level: TexelLevel,
    wrap: (WrapMode, WrapMode),
}

impl NearestFilter {
    /// Wraps `level` with the sampler's modes.
    pub fn new(level: TexelLevel, wrap_s: WrapMode, wrap_t: WrapMode) -> Self {
        Self { level, wrap: (wrap_s, wrap_t) }
    }
}

impl Filter for NearestFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        let (i, j) = (floor_index(fp.center.x), floor_index(fp.center.y));
        self.level.fetch(i, j, self.wrap.0, self.wrap.1)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.level.bytes() as f64 / (f64::from(self.level.width()) * f64::from(self.level.height()))
    }
}
