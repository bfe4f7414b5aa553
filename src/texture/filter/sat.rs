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
//! `N = round(sigma_major / max(sigma_minor, 1))` pieces (halves down: each piece at most
//! 1.5 times as long as wide, [`super::slices::PIECE_ANISOTROPY`]) along its major axis, at most
//! [`MAX_SLICES`] ([`super::slices`]; the multi-probe idea of Feline, McCormack et al.
//! 1999); each piece gets the same one-box rule (its bounding box shrunk to its area,
//! widened to a texel, centred on its centroid) and weighs its share of the footprint's
//! area. Every box is one O(1) table query, so a lookup costs at most `MAX_SLICES`
//! queries whatever the footprint's size. With `N = 1` the result is the single box
//! exactly; a footprint that fills its bounding box (an axis-aligned rectangle) always
//! takes the single box, which is then exact.

use super::slices::{slice_count, slice_quad_into, Jacobian, Slice, MAX_SLICES};
use super::{Filter, TexelFootprint};
use crate::texture::sat::{ResolvedBox, SummedAreaTable};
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
/// or a footprint filling its bounding box). The Jacobian's Gram matrix is computed
/// once for all of these decisions.
fn slicing(fp: &TexelFootprint, min_side: f64, max_boxes: usize) -> Option<(DVec2, usize, f64)> {
    if max_boxes <= 1 {
        return None;
    }
    let (dx, dy) = fp.axes();
    let jacobian = Jacobian::new(dx, dy);
    if jacobian.surely_one_slice(min_side) {
        return None;
    }
    let (major, minor) = jacobian.singular_values();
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
    let dir = jacobian.major_direction();
    // Beyond the slice limit the anisotropy is clamped as pbrt-v4's EWA clamps it: the
    // minor axis is widened (each piece's box grows by the factor, up to the piece's
    // bounding box), trading aliasing for blur.
    let widen = (major / minor.max(min_side) / n as f64).max(1.0);
    dir.is_finite().then_some((dir, n, widen))
}

/// The weighted boxes one lookup averages over: at most [`MAX_SLICES`], weights
/// summing to one. Filled in place ([`BoxSet::fill`]), so a lookup returns no large
/// array by value, and reusable for every texture of the same size
/// ([`LookupCache`]): the boxes depend only on the texel-space footprint.
#[derive(Clone, Debug)]
pub struct BoxSet {
    boxes: [TexelBox; MAX_SLICES],
    weights: [f64; MAX_SLICES],
    len: usize,
    /// The boxes resolved for a table size and wrap modes (the same for every texture
    /// of that size), and for which.
    resolved: [ResolvedBox; MAX_SLICES],
    resolved_for: Option<(u32, u32, WrapMode, WrapMode)>,
    /// Scratch for the slicer.
    slices: [Slice; MAX_SLICES],
}

impl Default for BoxSet {
    fn default() -> Self {
        let empty = TexelBox { min: DVec2::ZERO, max: DVec2::ZERO };
        Self {
            boxes: [empty; MAX_SLICES],
            weights: [0.0; MAX_SLICES],
            len: 0,
            resolved: [ResolvedBox::EMPTY; MAX_SLICES],
            resolved_for: None,
            slices: [Slice::EMPTY; MAX_SLICES],
        }
    }
}

impl BoxSet {
    /// The boxes and their weights.
    pub fn iter(&self) -> impl Iterator<Item = (&TexelBox, f64)> + '_ {
        self.boxes[..self.len].iter().zip(self.weights[..self.len].iter().copied())
    }

    /// How many boxes.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none (only before the first [`BoxSet::fill`]).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The boxes of `fp` as [`texel_boxes`] describes them.
    pub fn fill(&mut self, fp: &TexelFootprint, min_side: f64, max_boxes: usize) {
        self.resolved_for = None;
        if let Some(s) = slicing(fp, min_side, max_boxes) {
            if self.fill_sliced(fp, s, min_side) {
                return;
            }
        }
        self.single(fp, min_side);
    }

    /// The one box of `fp`.
    fn single(&mut self, fp: &TexelFootprint, min_side: f64) {
        self.boxes[0] = texel_box(fp, min_side);
        self.weights[0] = 1.0;
        self.len = 1;
    }

    /// The weighted boxes of `fp` cut into `n` pieces along `dir`; false (and nothing
    /// usable) when the cut fails (no piece, or non-finite boxes).
    fn fill_sliced(
        &mut self,
        fp: &TexelFootprint,
        (dir, n, widen): (DVec2, usize, f64),
        min_side: f64,
    ) -> bool {
        let len = slice_quad_into(&fp.corners, dir, n, &mut self.slices);
        if len == 0 {
            return false;
        }
        let slices = &self.slices[..len];
        // The pieces sit where they lie relative to the quad's centroid, moved with the
        // single box's centre (the centre ray's position, which need not be the centroid).
        let centroid: DVec2 = slices.iter().map(|s| s.center * s.weight).sum();
        let shift = fp.center - centroid;
        let mut finite = true;
        for ((b, w), s) in self.boxes.iter_mut().zip(&mut self.weights).zip(slices) {
            let piece = TexelFootprint {
                center: s.center + shift,
                corners: [s.min, DVec2::new(s.max.x, s.min.y), s.max, DVec2::new(s.min.x, s.max.y)],
            };
            *b = shrunk_box(&piece, s.area * widen, min_side);
            *w = s.weight;
            finite &= b.min.is_finite() && b.max.is_finite() && w.is_finite();
        }
        self.len = len;
        finite
    }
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
    let mut set = BoxSet::default();
    set.fill(fp, min_side, max_boxes);
    let mut out = [(set.boxes[0], 0.0); MAX_SLICES];
    for (o, (b, w)) in out.iter_mut().zip(set.iter()) {
        *o = (*b, w);
    }
    (out, set.len)
}

/// One footprint's boxes kept for the next lookup: the textures of a material mostly
/// share a size and a UV set, so their texel-space footprints, and hence their boxes,
/// are the same, and slicing (the larger part of an anisotropic lookup) runs once per
/// shading point instead of once per texture. Results are identical with or without it.
#[derive(Clone, Debug, Default)]
pub struct LookupCache {
    key: Option<(TexelFootprint, usize)>,
    set: BoxSet,
    /// The last slope statistics computed: the normal map's own lookup and LEAN's read
    /// the same footprint ([`crate::texture::moments::SlopeMoments::stats`]).
    pub(crate) slopes: Option<(u64, TexelFootprint, crate::texture::moments::SlopeStats)>,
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

impl SatFilter {
    /// The weighted average of the table over `set`'s boxes, resolving them for this
    /// table's size and modes unless they already are.
    fn average(&self, set: &mut BoxSet) -> [f32; 4] {
        let (ws, wt) = self.wrap;
        let key = Some((self.sat.width(), self.sat.height(), ws, wt));
        if set.resolved_for != key {
            for (r, b) in set.resolved.iter_mut().zip(&set.boxes[..set.len]) {
                *r = self.sat.resolve([b.min.x, b.min.y, b.max.x, b.max.y], ws, wt);
            }
            set.resolved_for = key;
        }
        if set.len == 1 {
            return self.sat.resolved_average(&set.resolved[0]).map(|x| x as f32);
        }
        let mut sum = [0.0f64; 4];
        for (r, &w) in set.resolved[..set.len].iter().zip(&set.weights[..set.len]) {
            for (s, x) in sum.iter_mut().zip(self.sat.resolved_average(r)) {
                *s += w * x;
            }
        }
        sum.map(|x| x as f32)
    }
}

impl Filter for SatFilter {
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4] {
        let Some(s) = slicing(fp, 1.0, self.max_boxes) else {
            // One box: no box set to set up.
            let b = texel_box(fp, 1.0);
            let (ws, wt) = self.wrap;
            return self
                .sat
                .box_average(b.min.x, b.min.y, b.max.x, b.max.y, ws, wt)
                .map(|x| x as f32);
        };
        let mut set = BoxSet::default();
        if !set.fill_sliced(fp, s, 1.0) {
            set.single(fp, 1.0);
        }
        self.average(&mut set)
    }

    fn filter_cached(&self, fp: &TexelFootprint, cache: &mut LookupCache) -> [f32; 4] {
        let key = Some((*fp, self.max_boxes));
        if cache.key != key {
            cache.set.fill(fp, 1.0, self.max_boxes);
            cache.key = key;
        }
        self.average(&mut cache.set)
    }

    fn bytes_per_texel(&self) -> f64 {
        self.sat.bytes_per_texel()
    }
}
