//! Elliptically weighted averaging (Heckbert 1989) with pbrt-v4's parameters
//! (pbrt-v4 `MIPMap::Filter` / `MIPMap::EWA`, `MIPMapFilterOptions`): maximum
//! anisotropy 8, Gaussian weight `exp(-alpha r^2) - exp(-alpha)` with `alpha = 2` over
//! the unit ellipse (pbrt tabulates it in 128 entries; it is evaluated directly here),
//! and an ellipse widened by one texel in each direction (the `+ 1` in `A` and `C`).
//!
//! The ellipse axes are the footprint's screen-space derivatives. The level is chosen so
//! the minor axis spans about one texel: `lod = max(0, log2(minor axis in level-0
//! texels))` (pbrt's `Levels() - 1 + log2(length in st)`, identical for square
//! power-of-two images), blending the two neighbouring levels.

use super::{bilinear, lerp4, Filter, TexelFootprint};
use crate::texture::mip_chain::MipChain;
use crate::texture::WrapMode;
use glam::DVec2;

/// pbrt-v4's default `maxAnisotropy`.
pub const MAX_ANISOTROPY: f64 = 8.0;
/// pbrt-v4's Gaussian falloff for the EWA weight table.
pub const ALPHA: f64 = 2.0;
/// Upper bound on texels visited per level; beyond it (only for non-finite or absurd
/// ellipses) the filter falls back to bilinear rather than stalling a render.
const MAX_TEXELS: i64 = 1 << 16;

/// EWA filtering over a [`MipChain`].
pub struct EwaFilter {
    chain: MipChain,
    wrap: (WrapMode, WrapMode),
}

impl EwaFilter {
    /// Wraps `chain` with the sampler's modes.
    pub fn new(chain: MipChain, wrap_s: WrapMode, wrap_t: WrapMode) -> Self {
        Self { chain, wrap: (wrap_s, wrap_t) }
    }

    /// The EWA sum at one level; `st` and the axes in level-0 texel space.
    fn ewa(&self, l: usize, st: DVec2, d0: DVec2, d1: DVec2) -> [f32; 4] {
        let (ws, wt) = self.wrap;
        if l >= self.chain.len() {
            let top = self.chain.level(l);
            return top.fetch(0, 0, ws, wt);
        }
        let base = self.chain.level(0);
        let level = self.chain.level(l);
        let scale = DVec2::new(
            f64::from(level.width()) / f64::from(base.width()),
            f64::from(level.height()) / f64::from(base.height()),
        );
        // Texel centres at integer positions.
        let st = st * scale - DVec2::splat(0.5);
        let (d0, d1) = (d0 * scale, d1 * scale);
        // Implicit ellipse A s^2 + B s t + C t^2 < 1 (pbrt-v4 MIPMap::EWA).
        let mut a = d0.y * d0.y + d1.y * d1.y + 1.0;
        let mut b = -2.0 * (d0.x * d0.y + d1.x * d1.y);
        let mut c = d0.x * d0.x + d1.x * d1.x + 1.0;
        let inv_f = 1.0 / (a * c - b * b * 0.25);
        a *= inv_f;
        b *= inv_f;
        c *= inv_f;
        let det = 4.0 * a * c - b * b;
        let inv_det = 1.0 / det;
        let (u_sqrt, v_sqrt) = ((det * c).max(0.0).sqrt(), (a * det).max(0.0).sqrt());
        let s0 = (st.x - 2.0 * inv_det * u_sqrt).ceil();
        let s1 = (st.x + 2.0 * inv_det * u_sqrt).floor();
        let t0 = (st.y - 2.0 * inv_det * v_sqrt).ceil();
        let t1 = (st.y + 2.0 * inv_det * v_sqrt).floor();
        let fallback = || bilinear(level, st.x + 0.5, st.y + 0.5, ws, wt);
        if ![s0, s1, t0, t1].iter().all(|v| v.is_finite()) {
            return fallback();
        }
        let (s0, s1, t0, t1) = (s0 as i64, s1 as i64, t0 as i64, t1 as i64);
        if (s1 - s0 + 1).max(0) * (t1 - t0 + 1).max(0) > MAX_TEXELS {
            return fallback();
        }
        let edge = (-ALPHA).exp();
        let mut sum = [0.0f64; 4];
        let mut sum_w = 0.0;
        for it in t0..=t1 {
            let tt = it as f64 - st.y;
            for is in s0..=s1 {
                let ss = is as f64 - st.x;
                let r2 = a * ss * ss + b * ss * tt + c * tt * tt;
                if r2 < 1.0 {
                    let w = (-ALPHA * r2).exp() - edge;
                    let t = level.fetch(is, it, ws, wt);
                    for k in 0..4 {
                        sum[k] += w * f64::from(t[k]);
                    }
                    sum_w += w;
                }
            }
        }
        if sum_w > 0.0 {
            sum.map(|v| (v / sum_w) as f32)
        } else {
            fallback()
        }
    }
}

impl Filter for EwaFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        let (mut d0, mut d1) = fp.axes();
        if d0.length_squared() < d1.length_squared() {
            std::mem::swap(&mut d0, &mut d1);
        }
        let major = d0.length();
        let mut minor = d1.length();
        // Clamp the eccentricity (pbrt-v4): widen the minor axis.
        if minor * MAX_ANISOTROPY < major && minor > 0.0 {
            let s = major / (minor * MAX_ANISOTROPY);
            d1 *= s;
            minor *= s;
        }
        let (ws, wt) = self.wrap;
        if minor == 0.0 || !minor.is_finite() || !major.is_finite() {
            return bilinear(self.chain.level(0), fp.center.x, fp.center.y, ws, wt);
        }
        let lod = minor.log2().max(0.0);
        let l0 = lod.floor();
        let t = (lod - l0) as f32;
        let l0 = (l0 as usize).min(self.chain.len());
        lerp4(self.ewa(l0, fp.center, d0, d1), self.ewa(l0 + 1, fp.center, d0, d1), t)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.chain.bytes_per_texel()
    }
}
