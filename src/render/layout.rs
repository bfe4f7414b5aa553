//! Where a tile's primary rays go in memory: the one ray layout that the renderer
//! traces ([`super::trace`]) and `satrender bench` times ([`crate::bench::layout`]).
//!
//! A `w x h` tile has `(w+1) x (h+1)` distinct corner rays and `w x h` centre rays.
//! The shared-corner layout ([`SharedGrid`]) stores the corners, then the centres,
//! each in 4x4 blocks of neighbouring rays ([`block_slot`]), so each group of 16
//! handed to [`crate::accel::Accel::intersect_packets`] is one coherent packet
//! (Embree: a COHERENT `RTCRayHit16`); blocks cut by the tile edge are padded with
//! [`Ray::INACTIVE`]. The per-pixel layout ([`per_pixel_rays`]) stores each pixel's
//! five bundle rays together (the reference). A pixel's bundle is then read back
//! through its five slots.

use crate::camera::Camera;
use crate::raster::PixelRect;
use crate::ray::{Ray, RayBlock, BLOCK_LANES};
use glam::Vec2;

/// Side of a square block of the shared-corner grid (4x4 = 16 rays, Embree's widest packet).
pub const BLOCK: u32 = 4;

const _: () = assert!((BLOCK * BLOCK) as usize == BLOCK_LANES);

/// Slot of grid point `(i, j)` in a 4x4-block layout with `blocks_x` blocks per row.
pub fn block_slot(i: u32, j: u32, blocks_x: u32) -> usize {
    (((j / BLOCK) * blocks_x + i / BLOCK) * BLOCK * BLOCK + (j % BLOCK) * BLOCK + i % BLOCK)
        as usize
}

/// Slots (padding included) of an `nx x ny` grid in 4x4-block layout.
pub fn block_slots(nx: u32, ny: u32) -> usize {
    (nx.div_ceil(BLOCK) * ny.div_ceil(BLOCK) * BLOCK * BLOCK) as usize
}

/// The shared-corner layout of one tile: corner grid then centre grid, 4x4 blocks each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SharedGrid {
    rect: PixelRect,
    corner_blocks_x: u32,
    centre_blocks_x: u32,
    corner_slots: usize,
    centre_slots: usize,
}

impl SharedGrid {
    /// The layout of tile `rect`.
    pub fn new(rect: PixelRect) -> Self {
        let (w, h) = (rect.width(), rect.height());
        Self {
            rect,
            corner_blocks_x: (w + 1).div_ceil(BLOCK),
            centre_blocks_x: w.div_ceil(BLOCK),
            corner_slots: block_slots(w + 1, h + 1),
            centre_slots: block_slots(w, h),
        }
    }

    /// Slots of the layout, padding included (a multiple of 16).
    pub fn slots(&self) -> usize {
        self.corner_slots + self.centre_slots
    }

    /// Rays that are not padding: `(w+1)(h+1) + w h`.
    pub fn active(&self) -> u64 {
        (self.rect.width() as u64 + 1) * (self.rect.height() as u64 + 1) + self.rect.area()
    }

    /// The tile's rays in layout order as 16-ray blocks (slot `k` is lane `k % 16` of
    /// block `k / 16`; padding = [`Ray::INACTIVE`]), written straight into
    /// structure-of-arrays form. Each ray is [`Camera::ray`] at its raster point, so a
    /// corner shared with a neighbouring tile is the bit-identical ray.
    pub fn blocks(&self, camera: &Camera) -> Vec<RayBlock> {
        let r = self.rect;
        let mut blocks = vec![RayBlock::INACTIVE; self.slots() / BLOCK_LANES];
        let mut put =
            |slot: usize, ray: Ray| blocks[slot / BLOCK_LANES].set(slot % BLOCK_LANES, &ray);
        let at = |i: u32, j: u32| Vec2::new((r.x0 + i) as f32, (r.y0 + j) as f32);
        for j in 0..=r.height() {
            for i in 0..=r.width() {
                put(block_slot(i, j, self.corner_blocks_x), camera.ray(at(i, j)));
            }
        }
        for j in 0..r.height() {
            for i in 0..r.width() {
                put(
                    self.corner_slots + block_slot(i, j, self.centre_blocks_x),
                    camera.ray(at(i, j) + Vec2::splat(0.5)),
                );
            }
        }
        blocks
    }

    /// The tile's rays in layout order, one `Ray` per slot ([`Self::blocks`] unpacked).
    pub fn rays(&self, camera: &Camera) -> Vec<Ray> {
        self.blocks(camera).iter().flat_map(|b| (0..BLOCK_LANES).map(|l| b.get(l))).collect()
    }

    /// Slots of pixel `(x, y)`'s bundle (absolute coordinates inside the tile):
    /// centre, then corners in [`crate::camera::BUNDLE_OFFSETS`] order.
    pub fn bundle_slots(&self, x: u32, y: u32) -> [usize; 5] {
        let (i, j) = (x - self.rect.x0, y - self.rect.y0);
        let c = |i, j| block_slot(i, j, self.corner_blocks_x);
        [
            self.corner_slots + block_slot(i, j, self.centre_blocks_x),
            c(i, j),
            c(i + 1, j),
            c(i + 1, j + 1),
            c(i, j + 1),
        ]
    }
}

/// Five rays per pixel, pixel by pixel in row order ([`Camera::bundle`] each).
pub fn per_pixel_rays(camera: &Camera, rect: PixelRect) -> Vec<Ray> {
    let mut rays = Vec::with_capacity(rect.area() as usize * 5);
    for y in rect.y0..rect.y1 {
        for x in rect.x0..rect.x1 {
            rays.extend_from_slice(&camera.bundle(x, y));
        }
    }
    rays
}

/// Slots of pixel `(x, y)`'s bundle in [`per_pixel_rays`]' layout of `rect`.
pub fn per_pixel_slots(rect: PixelRect, x: u32, y: u32) -> [usize; 5] {
    let b = (((y - rect.y0) * rect.width() + (x - rect.x0)) * 5) as usize;
    [b, b + 1, b + 2, b + 3, b + 4]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::camera::CameraModel;
    use glam::Mat4;

    /// A 23x13 perspective camera and a tile of it cut by the image's right edge.
    pub(crate) fn camera_and_tile() -> (Camera, PixelRect) {
        let cam = Camera::new(
            CameraModel::Perspective { tan_half_fov_y: 0.6 },
            Mat4::IDENTITY,
            23,
            13,
            0.0,
            f32::INFINITY,
        );
        (cam, PixelRect { x0: 4, y0: 1, x1: 23, y1: 12 })
    }

    #[test]
    fn shared_grid_holds_every_bundle_ray_once() {
        let (cam, rect) = camera_and_tile();
        let grid = SharedGrid::new(rect);
        let rays = grid.rays(&cam);
        assert_eq!(rays.len() % 16, 0);
        let pp = per_pixel_rays(&cam, rect);
        let mut used = vec![false; rays.len()];
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let s = grid.bundle_slots(x, y);
                assert_eq!(s.map(|k| rays[k]), cam.bundle(x, y));
                s.iter().for_each(|&k| used[k] = true);
                let p = per_pixel_slots(rect, x, y);
                assert_eq!(p.map(|k| pp[k]), cam.bundle(x, y));
            }
        }
        assert_eq!(used.iter().filter(|u| **u).count() as u64, grid.active());
        assert_eq!(grid.active(), 20 * 12 + 19 * 11);
        let padding = rays.iter().zip(&used).filter(|(r, u)| !**u && **r != Ray::INACTIVE);
        assert_eq!(padding.count(), 0);
    }
}
