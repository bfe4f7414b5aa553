//! Ray orders: a frame's primary bundles laid out per tile, ready to trace.
//!
//! The image is cut into square tiles (the unit of parallel work, as in the
//! renderer). Each tile holds its rays in one of three orders, split into segments
//! that a [`super::Strategy`] traces at its widths, plus for every pixel the indices
//! of its five bundle rays (centre, then corners in raster order), so results can be
//! compared pixel by pixel whatever the order.

use crate::camera::grid::block_slot;
use crate::camera::Camera;
use crate::ray::Ray;
use glam::Vec2;
use std::ops::Range;

/// Side of a square block of the shared-corner grid (4x4 = 16 rays, Embree's widest packet).
pub const BLOCK: usize = 4;

/// How a tile's rays are ordered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayOrder {
    /// Pixel by pixel (row-major), each pixel's five bundle rays together.
    Bundles,
    /// All pixels' four corner rays (4 per pixel), then all centre rays.
    CornersThenCentres,
    /// The tile's `(w+1) x (h+1)` distinct corner rays, then its `w x h` centre rays,
    /// each in 4x4 blocks padded to whole blocks: the renderer's shared-corner grid
    /// ([`crate::camera::grid`]).
    SharedGrid,
}

/// What a segment of a tile's rays is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentKind {
    /// Whole bundles, five rays each.
    Bundles,
    /// Corner rays, four per pixel.
    Corners,
    /// Centre rays, one per pixel.
    Centres,
    /// The shared-corner grid.
    Grid,
}

/// A run of consecutive rays traced at one width.
#[derive(Clone, Debug)]
pub struct Segment {
    /// What the rays are.
    pub kind: SegmentKind,
    /// Where they are in [`TileRays::rays`].
    pub range: Range<usize>,
}

/// One tile's rays in one order.
#[derive(Clone, Debug)]
pub struct TileRays {
    /// Top-left pixel.
    pub origin: (u32, u32),
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// The rays, in order (the shared grid pads blocks with [`Ray::INACTIVE`]).
    pub rays: Vec<Ray>,
    /// Rays that are not padding.
    pub active: usize,
    /// Segments covering `rays`.
    pub segments: Vec<Segment>,
    /// Per pixel (row-major within the tile), indices of its centre and four corner rays.
    pub slots: Vec<[u32; 5]>,
}

/// A frame's rays in one order, tile by tile.
#[derive(Clone, Debug)]
pub struct FrameRays {
    /// The order.
    pub order: RayOrder,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Tiles in row-major tile order.
    pub tiles: Vec<TileRays>,
}

impl FrameRays {
    /// Lays out every pixel's bundle from `camera` in `order`, in tiles of `tile` pixels.
    pub fn new(camera: &Camera, width: u32, height: u32, tile: u32, order: RayOrder) -> Self {
        let tile = tile.max(1);
        let mut tiles = Vec::new();
        for y0 in (0..height).step_by(tile as usize) {
            for x0 in (0..width).step_by(tile as usize) {
                let size = (tile.min(width - x0), tile.min(height - y0));
                tiles.push(TileRays::new(camera, (x0, y0), size, order));
            }
        }
        Self { order, width, height, tiles }
    }

    /// Pixels (= bundles) in the frame.
    pub fn bundles(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Rays actually traced for one frame, padding excluded (fewer than 5 per bundle
    /// for the shared grid).
    pub fn rays(&self) -> usize {
        self.tiles.iter().map(|t| t.active).sum()
    }
}

impl TileRays {
    /// Lays out the tile at `origin` of `size` pixels.
    pub fn new(camera: &Camera, origin: (u32, u32), size: (u32, u32), order: RayOrder) -> Self {
        let (w, h) = (size.0 as usize, size.1 as usize);
        let n = w * h;
        let pixel = |i: usize| (origin.0 + (i % w) as u32, origin.1 + (i / w) as u32);
        let mut rays = Vec::new();
        let mut slots = Vec::with_capacity(n);
        let mut active = 5 * n;
        let segments = match order {
            RayOrder::Bundles => {
                for i in 0..n {
                    let (x, y) = pixel(i);
                    rays.extend(camera.bundle(x, y));
                    let b = 5 * i as u32;
                    slots.push([b, b + 1, b + 2, b + 3, b + 4]);
                }
                vec![Segment { kind: SegmentKind::Bundles, range: 0..rays.len() }]
            }
            RayOrder::CornersThenCentres => {
                let mut centres = Vec::with_capacity(n);
                for i in 0..n {
                    let (x, y) = pixel(i);
                    let [c, rest @ ..] = camera.bundle(x, y);
                    rays.extend(rest);
                    centres.push(c);
                    let b = 4 * i as u32;
                    slots.push([(4 * n + i) as u32, b, b + 1, b + 2, b + 3]);
                }
                rays.extend(centres);
                vec![
                    Segment { kind: SegmentKind::Corners, range: 0..4 * n },
                    Segment { kind: SegmentKind::Centres, range: 4 * n..5 * n },
                ]
            }
            RayOrder::SharedGrid => {
                // The renderer's layout (`camera::grid`): corners, then centres, each
                // in 4x4 blocks padded with inactive rays to whole blocks.
                let (cw, ch) = (w as u32 + 1, h as u32 + 1);
                let (cbx, pbx) = (cw.div_ceil(BLOCK as u32), (w as u32).div_ceil(BLOCK as u32));
                let corner_slots = (cbx * ch.div_ceil(BLOCK as u32)) as usize * BLOCK * BLOCK;
                let centre_slots =
                    (pbx * (h as u32).div_ceil(BLOCK as u32)) as usize * BLOCK * BLOCK;
                rays = vec![Ray::INACTIVE; corner_slots + centre_slots];
                let at = |i: u32, j: u32| Vec2::new((origin.0 + i) as f32, (origin.1 + j) as f32);
                for j in 0..ch {
                    for i in 0..cw {
                        rays[block_slot(i, j, cbx)] = camera.ray(at(i, j));
                    }
                }
                for j in 0..h as u32 {
                    for i in 0..w as u32 {
                        rays[corner_slots + block_slot(i, j, pbx)] =
                            camera.ray(at(i, j) + Vec2::splat(0.5));
                    }
                }
                let c = |i: u32, j: u32| block_slot(i, j, cbx) as u32;
                for j in 0..h as u32 {
                    for i in 0..w as u32 {
                        let centre = (corner_slots + block_slot(i, j, pbx)) as u32;
                        slots.push([centre, c(i, j), c(i + 1, j), c(i + 1, j + 1), c(i, j + 1)]);
                    }
                }
                active = (cw * ch) as usize + n;
                vec![Segment { kind: SegmentKind::Grid, range: 0..rays.len() }]
            }
        };
        Self { origin, size, rays, active, segments, slots }
    }
}
