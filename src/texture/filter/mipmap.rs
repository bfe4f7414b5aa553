//! Trilinear mip-mapping (OpenGL 4.6 §8.14, LINEAR_MIPMAP_LINEAR).
//!
//! Level convention (see [`MipChain`]): level 0 is full resolution, level `l` is
//! `max(1, W >> l) x max(1, H >> l)`. The level of detail is `lambda = log2(rho)` with
//! `rho = max(|d/dx|, |d/dy|)` the longer screen-space derivative of the footprint in
//! level-0 texels (OpenGL's scale factor); `lambda <= 0` is magnification (bilinear at
//! level 0), otherwise the bilinear values of levels `floor(lambda)` and
//! `floor(lambda) + 1` are blended, clamped to the coarsest level.

use super::{bilinear, lerp4, Filter, TexelFootprint};
use crate::texture::mip_chain::MipChain;
use crate::texture::WrapMode;

/// Trilinear filtering over a [`MipChain`].
pub struct TrilinearFilter {
    chain: MipChain,
    wrap: (WrapMode, WrapMode),
}

impl TrilinearFilter {
    /// Wraps `chain` with the sampler's modes.
    pub fn new(chain: MipChain, wrap_s: WrapMode, wrap_t: WrapMode) -> Self {
        Self { chain, wrap: (wrap_s, wrap_t) }
    }

    /// The level of detail for `fp` (may be negative or beyond the last level).
    pub fn lod(fp: &TexelFootprint) -> f64 {
        let (dx, dy) = fp.axes();
        let rho = dx.length().max(dy.length());
        if rho > 0.0 && rho.is_finite() {
            rho.log2()
        } else {
            f64::NEG_INFINITY
        }
    }

    fn at_level(&self, l: usize, fp: &TexelFootprint) -> [f32; 4] {
        let base = self.chain.level(0);
        let level = self.chain.level(l);
        let sx = f64::from(level.width()) / f64::from(base.width());
        let sy = f64::from(level.height()) / f64::from(base.height());
        bilinear(level, fp.center.x * sx, fp.center.y * sy, self.wrap.0, self.wrap.1)
    }
}

impl Filter for TrilinearFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        let last = (self.chain.len() - 1) as f64;
        let lambda = Self::lod(fp).clamp(0.0, last);
        let l0 = lambda.floor();
        let t = (lambda - l0) as f32;
        let l0 = l0 as usize;
        if t == 0.0 {
            return self.at_level(l0, fp);
        }
        lerp4(self.at_level(l0, fp), self.at_level(l0 + 1, fp), t)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.chain.bytes_per_texel()
    }
}
