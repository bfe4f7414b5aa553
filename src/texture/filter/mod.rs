//! The filters that turn one pixel footprint into a texture value. All share the
//! [`Filter`] interface and read the same [`TexelFootprint`], so comparisons between
//! them differ only in the filter.

mod bilinear;
mod ewa;
mod kind;
mod mipmap;
mod nearest;
mod sat;
pub mod slices;

pub use bilinear::{bilinear, BilinearFilter};
pub use ewa::EwaFilter;
pub use mipmap::TrilinearFilter;
pub use nearest::NearestFilter;
pub use sat::{texel_box, texel_boxes, BoxSet, LookupCache, SatFilter, TexelBox};
pub use slices::MAX_SLICES;

use crate::footprint::UvFootprint;
use glam::DVec2;

/// A footprint in level-0 texel space (`uv * (W, H)`; texel `(i, j)` covers
/// `[i, i+1) x [j, j+1)`), in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexelFootprint {
    /// The centre ray's position.
    pub center: DVec2,
    /// Pixel corners in raster order (x,y), (x+1,y), (x+1,y+1), (x,y+1).
    pub corners: [DVec2; 4],
}

impl TexelFootprint {
    /// Scales a UV footprint to a `width x height` texture. A non-finite centre is taken
    /// as the origin and non-finite corners as the centre, so filters never see NaN.
    pub fn from_uv(fp: &UvFootprint, width: u32, height: u32) -> Self {
        let size = DVec2::new(f64::from(width.max(1)), f64::from(height.max(1)));
        let c = fp.center.as_dvec2();
        let center = if c.is_finite() { c * size } else { DVec2::ZERO };
        let corners = fp.corners.map(|k| {
            let k = k.as_dvec2();
            if k.is_finite() {
                k * size
            } else {
                center
            }
        });
        Self { center, corners }
    }

    /// A footprint of one point.
    pub fn point(center: DVec2) -> Self {
        Self { center, corners: [center; 4] }
    }

    /// The screen-space derivatives of the texel position: the change across one pixel
    /// along raster x and along raster y, averaged over the quad's opposite edges.
    pub fn axes(&self) -> (DVec2, DVec2) {
        let c = &self.corners;
        let dx = 0.5 * ((c[1] - c[0]) + (c[2] - c[3]));
        let dy = 0.5 * ((c[3] - c[0]) + (c[2] - c[1]));
        (dx, dy)
    }

    /// Area of the corner quadrilateral in texels (shoelace formula).
    pub fn area(&self) -> f64 {
        let c = &self.corners;
        let mut a = 0.0;
        for i in 0..4 {
            let (p, q) = (c[i], c[(i + 1) % 4]);
            a += p.x * q.y - q.x * p.y;
        }
        0.5 * a.abs()
    }

    /// Axis-aligned bounds of the corners (min, max).
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let mut lo = self.corners[0];
        let mut hi = lo;
        for k in &self.corners[1..] {
            lo = lo.min(*k);
            hi = hi.max(*k);
        }
        (lo, hi)
    }
}

/// A texture filter prepared for one image and sampler.
pub trait Filter: Send + Sync {
    /// The filtered value of the image's channels over `fp` (normalised linear values,
    /// channels beyond the image's count are 0).
    fn filter(&self, fp: &TexelFootprint) -> [f32; 4];

    /// [`Filter::filter`], reusing what `cache` kept from the previous lookup where the
    /// filter can (the SAT filter's boxes); the same value as `filter`.
    fn filter_cached(&self, fp: &TexelFootprint, cache: &mut LookupCache) -> [f32; 4] {
        let _ = cache;
        self.filter(fp)
    }

    /// Bytes of the filter's data structures per level-0 texel.
    fn bytes_per_texel(&self) -> f64;
}

/// Linear interpolation of two texel values.
fn lerp4(a: [f32; 4], b: [f32; 4], t: f32) -> [f32; 4] {
    std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
}
