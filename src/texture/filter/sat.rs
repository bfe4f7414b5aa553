//! The default filter: anisotropic summed-area-table filtering, a weighted sum of box
//! averages over boxes derived from the footprint (docs/algorithms.md, "SAT filtering
//! over a footprint").
//!
//! One box: the footprint's texel-space bounding box shrunk to the footprint's area with
//! its aspect ratio kept, centred on the centre ray's position ([`texel_box`]). Each side
//! is then widened to at least one texel: a one-texel box average of the
//! piecewise-constant texture *is* bilinear interpolation between texel centres, so under
//! magnification (box under a texel on both axes) the result is exactly bilinear
//! filtering, and the change from magnification to minification is continuous.
//!
//! One box is the wrong shape for a long footprint lying diagonally to the texture axes
//! (its bounding box is nearly square). Such a footprint is cut into
//! `N = ceil(sigma_major / max(sigma_minor, 1))` pieces along its major axis, at most
//! [`MAX_SLICES`] ([`super::slices`]; the multi-probe idea of Feline, McCormack et al.
//! 1999); each piece gets the same one-box rule (its bounding box shrunk to its area,
//! widened to a texel, centred on its centroid) and weighs its share of the footprint's
//! area. Every box is one O(1) table query, so a lookup costs at most `MAX_SLICES`
//! queries whatever the footprint's size. With `N = 1` the result is the single box
//! exactly; a footprint that fills its bounding box (an axis-aligned rectangle) always
//! takes the single box, which is then exact.

use super::slices::{
    principal_axes, singular_values, slice_count, slice_quad, surely_one_slice, MAX_SLICES,
};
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
    shrunk_box(fp, fp.area(), min_side)
}

/// `fp`'s bounding box shrunk to `area` with its aspect kept, each side at least
/// `min_side`, centred on `fp.center`.
fn shrunk_box(fp: &TexelFootprint, area: f64, min_side: f64) -> TexelBox {
    let (lo, hi) = fp.bounds();
    let bb = hi - lo;
    let bb_area = bb.x * bb.y;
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

/// Whether `fp` needs several boxes, and if so along which unit direction, how many,
/// and by how much each piece's box is widened: `None` when one box suffices
/// (anisotropy at most 1 after widening the minor axis to `min_side`, `max_boxes = 1`,
/// or a footprint filling its bounding box).
fn slicing(fp: &TexelFootprint, min_side: f64, max_boxes: usize) -> Option<(DVec2, usize, f64)> {
    let (dx, dy) = fp.axes();
    if max_boxes <= 1 || surely_one_slice(dx, dy, min_side) {
        return None;
    }
    let (major, minor) = singular_values(dx, dy);
    let n = slice_count(major, minor, min_side, max_boxes.min(MAX_SLICES));
    if n == 1 {
        return None;
    }
    let (lo, hi) = fp.bounds();
    let bb = hi - lo;
    // A quad that fills its bounding box is that box: one box is exact.
    if fp.area() >= (1.0 - 1e-9) * bb.x * bb.y {
        return None;
    }
    let (dir, _, _) = principal_axes(dx, dy);
    // Beyond the slice limit the anisotropy is clamped as pbrt-v4's EWA clamps it: the
    // minor axis is widened (each piece's box grows by the factor, up to the piece's
    // bounding box), trading aliasing for blur.
    let widen = (major / minor.max(min_side) / n as f64).max(1.0);
    dir.is_finite().then_some((dir, n, widen))
}

/// The weighted boxes of `fp` cut into `n` pieces along `dir` (see [`texel_boxes`]);
/// `None` when the cut fails (no piece, or non-finite boxes).
fn sliced_boxes(
    fp: &TexelFootprint,
    (dir, n, widen): (DVec2, usize, f64),
    min_side: f64,
) -> Option<([(TexelBox, f64); MAX_SLICES], usize)> {
    let (slices, len) = slice_quad(&fp.corners, dir, n);
    if len == 0 {
        return None;
    }
    // The pieces sit where they lie relative to the quad's centroid, moved with the
    // single box's centre (the centre ray's position, which need not be the centroid).
    let centroid: DVec2 = slices[..len].iter().map(|s| s.center * s.weight).sum();
    let shift = fp.center - centroid;
    let empty = TexelBox { min: DVec2::ZERO, max: DVec2::ZERO };
    let mut out = [(empty, 0.0); MAX_SLICES];
    for (o, s) in out.iter_mut().zip(&slices[..len]) {
        let piece = TexelFootprint {
            center: s.center + shift,
            corners: [s.min, DVec2::new(s.max.x, s.min.y), s.max, DVec2::new(s.min.x, s.max.y)],
        };
        *o = (shrunk_box(&piece, s.area * widen, min_side), s.weight);
    }
    let finite =
        out[..len].iter().all(|(b, w)| b.min.is_finite() && b.max.is_finite() && w.is_finite());
    finite.then_some((out, len))
}

/// The weighted boxes the SAT filter averages over for `fp`, at most `max_boxes` of them
/// (clamped to `1..=`[`MAX_SLICES`]); `min_side` as in [`texel_box`]. The weights sum
/// to one. With `max_boxes = 1`, or when one box suffices (anisotropy at most 1 after
/// widening the minor axis to `min_side`, or a footprint filling its bounding box), this
/// is `[(texel_box(fp, min_side), 1.0)]`.
pub fn texel_boxes(
    fp: &TexelFootprint,
    min_side: f64,
    max_boxes: usize,
) -> ([(TexelBox, f64); MAX_SLICES], usize) {
    if let Some(sliced) =
        slicing(fp, min_side, max_boxes).and_then(|s| sliced_boxes(fp, s, min_side))
    {
        return sliced;
    }
    let single = texel_box(fp, min_side);
    let mut out = [(single, 0.0); MAX_SLICES];
    out[0].1 = 1.0;
    (out, 1)
}

/// Box filtering with a [`SummedAreaTable`]: anisotropic (several boxes along the major
/// axis of long footprints) by default.
pub struct SatFilter {
    sat: SummedAreaTable,
    wrap: (WrapMode, WrapMode),
    max_boxes: usize,
}

impl SatFilter {
    /// Wraps `sat` with the sampler's modes; anisotropic, up to [`MAX_SLICES`] boxes.
    pub fn new(sat: SummedAreaTable, wrap_s: WrapMode, wrap_t: WrapMode) -> Self {
        Self::with_max_boxes(sat, wrap_s, wrap_t, MAX_SLICES)
    }

    /// As [`SatFilter::new`] with at most `max_boxes` boxes per lookup (clamped to
    /// `1..=`[`MAX_SLICES`]). `max_boxes = 1` is the single-box SAT filter, kept for
    /// comparisons (benchmarks, tests).
    pub fn with_max_boxes(
        sat: SummedAreaTable,
        wrap_s: WrapMode,
        wrap_t: WrapMode,
        max_boxes: usize,
    ) -> Self {
        Self { sat, wrap: (wrap_s, wrap_t), max_boxes: max_boxes.clamp(1, MAX_SLICES) }
    }

    /// The table.
    pub fn table(&self) -> &SummedAreaTable {
        &self.sat
    }
}

impl Filter for SatFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        let (ws, wt) = self.wrap;
        let query = |b: &TexelBox| self.sat.box_average(b.min.x, b.min.y, b.max.x, b.max.y, ws, wt);
        let sliced = slicing(fp, 1.0, self.max_boxes).and_then(|s| sliced_boxes(fp, s, 1.0));
        let Some((boxes, len)) = sliced else {
            return query(&texel_box(fp, 1.0)).map(|x| x as f32);
        };
        let mut sum = [0.0f64; 4];
        for (b, w) in &boxes[..len] {
            for (s, x) in sum.iter_mut().zip(query(b)) {
                *s += w * x;
            }
        }
        sum.map(|x| x as f32)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.sat.bytes_per_texel()
    }
}
