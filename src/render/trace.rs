//! Tracing a tile's bundles: the shared-corner grid (the fast way) and five rays per
//! pixel (the reference), both laid out by [`super::layout`].
//!
//! The shared-corner mode traces each of a tile's `(w+1) x (h+1)` corners and `w x h`
//! centres once, in 16-ray packets of neighbouring rays; bundles are then assembled
//! from the grid: 2 rays per pixel plus the tile's edge instead of 5. Because a ray is
//! a pure function of its raster position (see [`Camera::ray`]) and backends' results
//! do not depend on the packet width, both modes give bit-identical hits and
//! therefore images.

use super::layout::{per_pixel_rays, per_pixel_slots, SharedGrid};
use crate::accel::{Accel, MAX_PACKET};
use crate::camera::{Camera, RayBundle};
use crate::raster::PixelRect;
use crate::ray::{Hit, Ray};

/// How a tile's bundles are traced (`--trace shared|per-pixel`; the same image either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TraceMode {
    /// Corner grid traced once, 16-ray packets of 4x4 neighbouring rays (fast).
    #[default]
    #[value(name = "shared")]
    SharedCorners,
    /// Five rays per pixel, one 5-ray group per pixel.
    PerPixel,
}

enum Layout {
    Grid(SharedGrid),
    PerPixel,
}

/// The traced rays and hits of one tile, from which pixel bundles are read.
pub struct TracedTile {
    rect: PixelRect,
    layout: Layout,
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
    rays_traced: u64,
}

impl TracedTile {
    /// Traces the tile `rect` of `camera`'s image with `accel`.
    pub fn trace(camera: &Camera, accel: &dyn Accel, rect: PixelRect, mode: TraceMode) -> Self {
        let (layout, rays, width, rays_traced) = match mode {
            TraceMode::SharedCorners => {
                let grid = SharedGrid::new(rect);
                (Layout::Grid(grid), grid.rays(camera), MAX_PACKET, grid.active())
            }
            TraceMode::PerPixel => {
                (Layout::PerPixel, per_pixel_rays(camera, rect), 5, rect.area() * 5)
            }
        };
        let mut hits = vec![None; rays.len()];
        accel.intersect_packets(&rays, &mut hits, width);
        Self { rect, layout, rays, hits, rays_traced }
    }

    /// The tile's rectangle.
    pub fn rect(&self) -> PixelRect {
        self.rect
    }

    /// Rays traced for the tile.
    pub fn rays_traced(&self) -> u64 {
        self.rays_traced
    }

    /// The bundle of pixel `(x, y)` (inside the tile) and its hits.
    pub fn bundle(&self, x: u32, y: u32) -> (RayBundle, [Option<Hit>; 5]) {
        let slots = match &self.layout {
            Layout::Grid(grid) => grid.bundle_slots(x, y),
            Layout::PerPixel => per_pixel_slots(self.rect, x, y),
        };
        (slots.map(|k| self.rays[k]), slots.map(|k| self.hits[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::brute::BruteForce;
    use crate::accel::TriangleMesh;
    use glam::Vec3;

    #[test]
    fn grid_and_per_pixel_bundles_agree() {
        // A tilted triangle fan that some rays miss.
        let pos = [
            Vec3::new(-1.0, -1.0, -3.0),
            Vec3::new(1.5, -0.8, -4.0),
            Vec3::new(0.2, 1.2, -2.5),
            Vec3::new(-1.4, 0.9, -3.5),
        ];
        let idx = [[0u32, 1, 2], [0, 2, 3]];
        let acc = BruteForce::build(&[TriangleMesh { positions: &pos, indices: &idx }]).unwrap();
        let (cam, rect) = crate::render::layout::tests::camera_and_tile();
        let a = TracedTile::trace(&cam, &acc, rect, TraceMode::SharedCorners);
        let b = TracedTile::trace(&cam, &acc, rect, TraceMode::PerPixel);
        let mut hits = 0;
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let (ra, ha) = a.bundle(x, y);
                let (rb, hb) = b.bundle(x, y);
                assert_eq!(ra, rb);
                assert_eq!(ra, cam.bundle(x, y));
                assert_eq!(ha, hb);
                hits += ha.iter().filter(|h| h.is_some()).count();
            }
        }
        assert!(hits > 100 && hits < 5 * rect.area() as usize, "{hits}");
        assert_eq!(a.rays_traced(), 20 * 12 + 19 * 11);
    }
}
