//! Tracing a tile's bundles: the shared-corner grid (the fast way) and five rays per
//! pixel (the reference).
//!
//! A `w x h` tile has `(w+1) x (h+1)` distinct corner rays and `w x h` centre rays.
//! The shared-corner mode traces each once, laid out in 4x4 blocks of neighbouring
//! rays so each group of 16 given to [`Accel::intersect_packets`] is one coherent
//! packet (Embree: a COHERENT `RTCRayHit16`); blocks cut by the tile edge are padded
//! with [`Ray::INACTIVE`]. Bundles are then assembled from the grid: 2 rays per pixel
//! plus the tile's edge instead of 5. Because a corner ray is a pure function of its
//! raster position (see [`super::Camera::ray`]) and backends' results do not depend on
//! the packet width, both modes give bit-identical hits and therefore images.

use super::{Camera, RayBundle};
use crate::accel::{Accel, MAX_PACKET};
use crate::ray::{Hit, Ray};
use glam::Vec2;

/// A half-open rectangle of pixels `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelRect {
    /// The whole `width x height` image.
    pub fn full(width: u32, height: u32) -> Self {
        Self { x0: 0, y0: 0, x1: width, y1: height }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Number of pixels.
    pub fn area(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    /// Splits the rectangle into tiles of at most `size x size`, row by row.
    pub fn tiles(&self, size: u32) -> Vec<PixelRect> {
        let size = size.max(1);
        let mut out = Vec::new();
        let mut y = self.y0;
        while y < self.y1 {
            let mut x = self.x0;
            while x < self.x1 {
                out.push(PixelRect {
                    x0: x,
                    y0: y,
                    x1: (x + size).min(self.x1),
                    y1: (y + size).min(self.y1),
                });
                x += size;
            }
            y += size;
        }
        out
    }
}

/// How a tile's bundles are traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TraceMode {
    /// Corner grid traced once, 16-ray packets of 4x4 neighbouring rays.
    #[default]
    SharedCorners,
    /// Five rays per pixel, one 5-ray group per pixel.
    PerPixel,
}

/// The traced rays and hits of one tile, from which pixel bundles are read.
pub struct TracedTile {
    rect: PixelRect,
    storage: Storage,
    rays_traced: u64,
}

enum Storage {
    Grid {
        corner_rays: Vec<Ray>,
        corner_hits: Vec<Option<Hit>>,
        center_rays: Vec<Ray>,
        center_hits: Vec<Option<Hit>>,
    },
    PerPixel {
        rays: Vec<Ray>,
        hits: Vec<Option<Hit>>,
    },
}

/// Slot of grid point `(i, j)` in a 4x4-block layout with `blocks_x` blocks per row
/// (public so the benchmark lays out its shared-corner rays exactly like the renderer).
pub fn block_slot(i: u32, j: u32, blocks_x: u32) -> usize {
    (((j / 4) * blocks_x + i / 4) * 16 + (j % 4) * 4 + i % 4) as usize
}

/// Traces an `nx x ny` grid of rays (`ray(i, j)`) in 4x4 blocks; returns rays and hits
/// in block layout.
fn trace_blocks(
    accel: &dyn Accel,
    nx: u32,
    ny: u32,
    ray: impl Fn(u32, u32) -> Ray,
) -> (Vec<Ray>, Vec<Option<Hit>>) {
    let blocks_x = nx.div_ceil(4);
    let slots = (blocks_x * ny.div_ceil(4) * 16) as usize;
    let mut rays = vec![Ray::INACTIVE; slots];
    for j in 0..ny {
        for i in 0..nx {
            rays[block_slot(i, j, blocks_x)] = ray(i, j);
        }
    }
    let mut hits = vec![None; slots];
    accel.intersect_packets(&rays, &mut hits, MAX_PACKET);
    (rays, hits)
}

impl TracedTile {
    /// Traces the tile `rect` of `camera`'s image with `accel`.
    pub fn trace(camera: &Camera, accel: &dyn Accel, rect: PixelRect, mode: TraceMode) -> Self {
        let (w, h) = (rect.width(), rect.height());
        match mode {
            TraceMode::SharedCorners => {
                let (corner_rays, corner_hits) = trace_blocks(accel, w + 1, h + 1, |i, j| {
                    camera.ray(Vec2::new((rect.x0 + i) as f32, (rect.y0 + j) as f32))
                });
                let (center_rays, center_hits) = trace_blocks(accel, w, h, |i, j| {
                    camera.ray(Vec2::new((rect.x0 + i) as f32 + 0.5, (rect.y0 + j) as f32 + 0.5))
                });
                let rays_traced = (w as u64 + 1) * (h as u64 + 1) + rect.area();
                Self {
                    rect,
                    storage: Storage::Grid { corner_rays, corner_hits, center_rays, center_hits },
                    rays_traced,
                }
            }
            TraceMode::PerPixel => {
                let mut rays = Vec::with_capacity(rect.area() as usize * 5);
                for y in rect.y0..rect.y1 {
                    for x in rect.x0..rect.x1 {
                        rays.extend_from_slice(&camera.bundle(x, y));
                    }
                }
                let mut hits = vec![None; rays.len()];
                accel.intersect_packets(&rays, &mut hits, 5);
                Self {
                    rect,
                    storage: Storage::PerPixel { rays, hits },
                    rays_traced: rect.area() * 5,
                }
            }
        }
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
        let (i, j) = (x - self.rect.x0, y - self.rect.y0);
        match &self.storage {
            Storage::Grid { corner_rays, corner_hits, center_rays, center_hits } => {
                let cbx = (self.rect.width() + 1).div_ceil(4);
                let pbx = self.rect.width().div_ceil(4);
                let slots = [
                    block_slot(i, j, cbx),
                    block_slot(i + 1, j, cbx),
                    block_slot(i + 1, j + 1, cbx),
                    block_slot(i, j + 1, cbx),
                ];
                let c = block_slot(i, j, pbx);
                (
                    [
                        center_rays[c],
                        corner_rays[slots[0]],
                        corner_rays[slots[1]],
                        corner_rays[slots[2]],
                        corner_rays[slots[3]],
                    ],
                    [
                        center_hits[c],
                        corner_hits[slots[0]],
                        corner_hits[slots[1]],
                        corner_hits[slots[2]],
                        corner_hits[slots[3]],
                    ],
                )
            }
            Storage::PerPixel { rays, hits } => {
                let k = ((j * self.rect.width() + i) * 5) as usize;
                let mut r = [Ray::INACTIVE; 5];
                let mut hh = [None; 5];
                r.copy_from_slice(&rays[k..k + 5]);
                hh.copy_from_slice(&hits[k..k + 5]);
                (r, hh)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::brute::BruteForce;
    use crate::accel::TriangleMesh;
    use crate::camera::CameraModel;
    use glam::{Mat4, Vec3};

    #[test]
    fn tiles_cover_the_rect_once() {
        let r = PixelRect { x0: 3, y0: 2, x1: 40, y1: 21 };
        let tiles = r.tiles(16);
        assert_eq!(tiles.iter().map(PixelRect::area).sum::<u64>(), r.area());
        assert_eq!(tiles[0], PixelRect { x0: 3, y0: 2, x1: 19, y1: 18 });
        assert_eq!(*tiles.last().unwrap(), PixelRect { x0: 35, y0: 18, x1: 40, y1: 21 });
    }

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
        let cam = Camera::new(
            CameraModel::Perspective { tan_half_fov_y: 0.6 },
            Mat4::IDENTITY,
            23,
            13,
            0.0,
            f32::INFINITY,
        );
        let rect = PixelRect { x0: 4, y0: 1, x1: 23, y1: 12 };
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
