//! A mip-map pyramid for any image size.
//!
//! Level convention: level 0 is the full-resolution image; level `l` is
//! `max(1, W >> l) x max(1, H >> l)`, down to 1 x 1 (`1 + floor(log2(max(W, H)))`
//! levels). Each texel of level `l` is the exact area average of the level-0 texels
//! under it, computed with a summed-area table, so odd and non-power-of-two sizes need
//! no resampling to a power of two and every level keeps the image's mean exactly.

use super::level::TexelLevel;
use super::sat::SummedAreaTable;
use super::{TexelImage, WrapMode};
use rayon::prelude::*;

/// The levels of a pyramid, finest first.
#[derive(Clone, Debug)]
pub struct MipChain {
    levels: Vec<TexelLevel>,
}

impl MipChain {
    /// Builds all levels of `image`.
    pub fn new(image: &TexelImage) -> Self {
        let base = TexelLevel::from_image(image);
        let (w, h, c) = (base.width(), base.height(), base.channels());
        let mut levels = vec![base];
        if w > 1 || h > 1 {
            let sat = SummedAreaTable::new(image);
            let mut l = 1;
            loop {
                let (lw, lh) = ((w >> l).max(1), (h >> l).max(1));
                let (sx, sy) = (f64::from(w) / f64::from(lw), f64::from(h) / f64::from(lh));
                let mut data = vec![0.0f32; lw as usize * lh as usize * c];
                data.par_chunks_mut(lw as usize * c).enumerate().for_each(|(j, row)| {
                    let (y0, y1) = (j as f64 * sy, (j + 1) as f64 * sy);
                    for i in 0..lw as usize {
                        let (x0, x1) = (i as f64 * sx, (i + 1) as f64 * sx);
                        let clamp = WrapMode::ClampToEdge;
                        let v = sat.box_average(x0, y0, x1, y1, clamp, clamp);
                        for ch in 0..c {
                            row[i * c + ch] = v[ch] as f32;
                        }
                    }
                });
                levels.push(TexelLevel::from_raw(lw, lh, c, data));
                if lw == 1 && lh == 1 {
                    break;
                }
                l += 1;
            }
        }
        Self { levels }
    }

    /// Number of levels (at least 1).
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// Never empty: level 0 always exists.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Level `l`, clamped to the coarsest level.
    pub fn level(&self, l: usize) -> &TexelLevel {
        &self.levels[l.min(self.levels.len() - 1)]
    }

    /// Bytes of all levels per level-0 texel.
    pub fn bytes_per_texel(&self) -> f64 {
        let total: usize = self.levels.iter().map(TexelLevel::bytes).sum();
        let base = &self.levels[0];
        total as f64 / (f64::from(base.width()) * f64::from(base.height()))
    }
}
