//! The default filter: a summed-area-table box average over a box derived from the
//! footprint (design notes, "Summed-area tables", last bullets).
//!
//! The box is the footprint's texel-space bounding box shrunk to the footprint's area
//! with its aspect ratio kept, centred on the centre ray's position. Each side is then
//! widened to at least one texel: a one-texel box average of the piecewise-constant
//! texture *is* bilinear interpolation between texel centres, so under magnification
//! (box under a texel on both axes) the result is exactly bilinear filtering, and the
//! change from magnification to minification is continuous.

use super::{Filter, TexelFootprint};
use crate::texture::sat::SummedAreaTable;
use crate::texture::WrapMode;
use glam::DVec2;

/// An axis-aligned box in texel space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexelBox {
    /// Lower corner.
    pub min: DVec2,
    /// Upper corner.
    pub max: DVec2,
}

impl TexelBox {
    /// Side lengths.
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }
}

/// The box the SAT filter averages over for `fp` (before the one-texel minimum when
/// `min_side` is 0; the filter uses `min_side = 1`).
pub fn texel_box(fp: &TexelFootprint, min_side: f64) -> TexelBox {
    let (lo, hi) = fp.bounds();
    let bb = hi - lo;
    let bb_area = bb.x * bb.y;
    let area = fp.area();
    // Shrink factor per side so the box area equals the footprint area (never grow:
    // a quad's area never exceeds its bounding box's).
    let s = if bb_area > 0.0 && area.is_finite() {
        (area / bb_area).clamp(0.0, 1.0).sqrt()
    } else {
        0.0
    };
    let size = (bb * s).max(DVec2::splat(min_side));
    let half = 0.5 * size;
    TexelBox { min: fp.center - half, max: fp.center + half }
}

/// Box filtering with a [`SummedAreaTable`].
pub struct SatFilter {
    sat: SummedAreaTable,
    wrap: (WrapMode, WrapMode),
}

impl SatFilter {
    /// Wraps `sat` with the sampler's modes.
    pub fn new(sat: SummedAreaTable, wrap_s: WrapMode, wrap_t: WrapMode) -> Self {
        Self { sat, wrap: (wrap_s, wrap_t) }
    }

    /// The table.
    pub fn table(&self) -> &SummedAreaTable {
        &self.sat
    }
}

impl Filter for SatFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        let b = texel_box(fp, 1.0);
        let v = self.sat.box_average(b.min.x, b.min.y, b.max.x, b.max.y, self.wrap.0, self.wrap.1);
        v.map(|x| x as f32)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.sat.bytes_per_texel()
    }
}
