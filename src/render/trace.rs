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
use crate::accel::Accel;
use crate::camera::{Camera, RayBundle};
use crate::raster::PixelRect;
use crate::ray::{Hit, HitBlock, Ray, RayBlock, BLOCK_LANES};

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

/// A tile's rays and hits as traced: structure-of-arrays blocks for the shared grid,
/// one `Ray`/`Option<Hit>` per slot for the per-pixel reference.
enum Storage {
    Grid { grid: SharedGrid, rays: Vec<RayBlock>, hits: Vec<HitBlock> },
    PerPixel { rays: Vec<Ray>, hits: Vec<Option<Hit>> },
}

/// The traced rays and hits of one tile, from which pixel bundles are read.
pub struct TracedTile {
    rect: PixelRect,
    storage: Storage,
    rays_traced: u64,
}

impl TracedTile {
    /// Traces the tile `rect` of `camera`'s image with `accel`.
    pub fn trace(camera: &Camera, accel: &dyn Accel, rect: PixelRect, mode: TraceMode) -> Self {
        let (storage, rays_traced) = match mode {
            TraceMode::SharedCorners => {
                // Rays generated straight into 16-lane blocks, traced and read back as
                // blocks: no per-ray conversion on Embree's side.
                let grid = SharedGrid::new(rect);
                let rays = grid.blocks(camera);
                let mut hits = vec![HitBlock::EMPTY; rays.len()];
                accel.intersect_blocks(&rays, &mut hits);
                (Storage::Grid { grid, rays, hits }, grid.active())
            }
            TraceMode::PerPixel => {
                let rays = per_pixel_rays(camera, rect);
                let mut hits = vec![None; rays.len()];
                accel.intersect_packets(&rays, &mut hits, 5);
                (Storage::PerPixel { rays, hits }, rect.area() * 5)
            }
        };
        Self { rect, storage, rays_traced }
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
        match &self.storage {
            Storage::Grid { grid, rays, hits } => {
                let slots = grid.bundle_slots(x, y);
                let (b, l) = (|k: usize| k / BLOCK_LANES, |k: usize| k % BLOCK_LANES);
                (slots.map(|k| rays[b(k)].get(l(k))), slots.map(|k| hits[b(k)].get(l(k))))
            }
            Storage::PerPixel { rays, hits } => {
                let slots = per_pixel_slots(self.rect, x, y);
                (slots.map(|k| rays[k]), slots.map(|k| hits[k]))
            }
        }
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
