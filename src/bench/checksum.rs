//! Per-pixel bundle results and the hit checksum that must agree across strategies.
//!
//! Results are gathered back into pixel order (five rays per pixel: centre, then the
//! corners in raster order) whatever order a strategy traced them in, so strategies
//! are compared ray by ray. A ray's result is which triangle it hit (geometry and
//! primitive id) or a miss; `t` and barycentrics are left out of the checksum so that
//! it does not depend on last-bit differences between SIMD widths.
//!
//! Strategies of one backend must agree exactly, but for Embree's single-ray and packet
//! kernels, which may split an edge tie differently (as rarely as two backends do). Two
//! different backends may
//! disagree on a few rays: a ray through an edge or vertex shared by two triangles
//! may report either, and a ray grazing a silhouette edge may hit in one watertight
//! test and miss in another. [`EDGE_TIE_TOLERANCE`] bounds how many.

use super::engine::TileHits;
use super::layout::FrameRays;
use crate::ray::Hit;

/// Largest fraction of rays on which two different backends may disagree (edge and
/// vertex ties); more is reported as an error.
pub const EDGE_TIE_TOLERANCE: f64 = 1e-4;

/// [`EDGE_TIE_TOLERANCE`] for scenes traced through instances: each backend maps rays
/// into object space with its own rounding (Embree inverts the instance matrix itself),
/// which moves a far instance's hit by ~1e-4 of a triangle, so rays near an edge pick the
/// neighbouring triangle of the same instance more often. Measured on the bench's
/// 10,000-instance field: 64 of 230,400 centre rays (2.8e-4), all on the same instance
/// one triangle over, `t` equal to 1e-6 relative.
pub const INSTANCED_TIE_TOLERANCE: f64 = 1e-3;

/// Key of a miss.
pub const MISS: u64 = u64::MAX;

/// A ray's result as one number: `inst_id << 32 | prim_id` (the instance names the mesh;
/// `inst_id == geom_id` in a flat scene), or [`MISS`].
pub fn ray_key(hit: &Option<Hit>) -> u64 {
    match hit {
        Some(h) => (u64::from(h.inst_id) << 32) | u64::from(h.prim_id),
        None => MISS,
    }
}

/// A frame's results in pixel order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BundleResults {
    /// Image width in pixels.
    pub width: u32,
    /// Five keys per pixel, row-major pixels.
    pub keys: Vec<u64>,
}

/// Where and how much two frames' results differ.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Disagreement {
    /// Rays whose results differ.
    pub rays: usize,
    /// Rays compared.
    pub total: usize,
    /// First pixel with a differing ray.
    pub first_pixel: Option<(u32, u32)>,
}

impl BundleResults {
    /// Gathers the results of `frame` (traced into `hits`, one vector per tile) into
    /// pixel order.
    pub fn gather(frame: &FrameRays, hits: &[TileHits]) -> Self {
        let w = frame.width as usize;
        let mut keys = vec![MISS; frame.bundles() * 5];
        for (tile, hits) in frame.tiles.iter().zip(hits) {
            let tw = tile.size.0 as usize;
            for (p, slots) in tile.slots.iter().enumerate() {
                let x = tile.origin.0 as usize + p % tw;
                let y = tile.origin.1 as usize + p / tw;
                let base = 5 * (y * w + x);
                for (k, &s) in slots.iter().enumerate() {
                    keys[base + k] = ray_key(&hits.get(s as usize));
                }
            }
        }
        Self { width: frame.width, keys }
    }

    /// 64-bit FNV-1a hash of the keys (Fowler, Noll, Vo), in pixel order.
    pub fn checksum(&self) -> u64 {
        const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        self.keys
            .iter()
            .flat_map(|k| k.to_le_bytes())
            .fold(OFFSET, |h, b| (h ^ u64::from(b)).wrapping_mul(PRIME))
    }

    /// Fraction of bundle rays (5 per pixel) that hit something.
    pub fn hit_fraction(&self) -> f64 {
        if self.keys.is_empty() {
            return 0.0;
        }
        self.keys.iter().filter(|&&k| k != MISS).count() as f64 / self.keys.len() as f64
    }

    /// How `other` differs from `self`, ray by ray.
    pub fn disagreement(&self, other: &BundleResults) -> Disagreement {
        let mut rays = 0;
        let mut first = None;
        let total = self.keys.len().max(other.keys.len());
        for i in 0..total {
            if self.keys.get(i) != other.keys.get(i) {
                rays += 1;
                if first.is_none() && self.width > 0 {
                    let p = i / 5;
                    let w = self.width as usize;
                    first = Some(((p % w) as u32, (p / w) as u32));
                }
            }
        }
        Disagreement { rays, total, first_pixel: first }
    }
}
