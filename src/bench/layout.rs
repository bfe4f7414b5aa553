//! Ray orders: a frame's primary bundles laid out per tile, ready to trace.
//!
//! The image is cut into square tiles (the unit of parallel work, as in the
//! renderer). Each tile holds its rays in one of three orders, split into segments
//! that a [`super::Strategy`] traces at its widths, plus for every pixel the indices
//! of its five bundle rays (centre, then corners in raster order), so results can be
//! compared pixel by pixel whatever the order.

use super::Camera;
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
    /// each in 4x4 blocks: the renderer's shared-corner grid.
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
    /// The rays, in order.
    pub rays: Vec<Ray>,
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

    /// Rays actually traced for one frame (fewer than 5 per bundle for the shared grid).
    pub fn rays(&self) -> usize {
        self.tiles.iter().map(|t| t.rays.len()).sum()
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
                let corner_order = blocked(w + 1, h + 1);
                let centre_order = blocked(w, h);
                let mut corner_index = vec![0u32; (w + 1) * (h + 1)];
                for (k, &(i, j)) in corner_order.iter().enumerate() {
                    corner_index[j * (w + 1) + i] = k as u32;
                    let p =
                        Vec2::new((origin.0 as usize + i) as f32, (origin.1 as usize + j) as f32);
                    rays.push(camera.ray(p));
                }
                let mut centre_index = vec![0u32; n];
                for (k, &(i, j)) in centre_order.iter().enumerate() {
                    centre_index[j * w + i] = (corner_order.len() + k) as u32;
                    let p = Vec2::new(
                        (origin.0 as usize + i) as f32 + 0.5,
                        (origin.1 as usize + j) as f32 + 0.5,
                    );
                    rays.push(camera.ray(p));
                }
                let c = |i: usize, j: usize| corner_index[j * (w + 1) + i];
                for j in 0..h {
                    for i in 0..w {
                        slots.push([
                            centre_index[j * w + i],
                            c(i, j),
                            c(i + 1, j),
                            c(i + 1, j + 1),
                            c(i, j + 1),
                        ]);
                    }
                }
                vec![Segment { kind: SegmentKind::Grid, range: 0..rays.len() }]
            }
        };
        Self { origin, size, rays, segments, slots }
    }
}

/// Cells of a `w x h` grid in 4x4 blocks (row-major blocks, row-major inside a
/// block), then the cells no full block covers, row-major: every group of 16 is a
/// compact block or a run along a row or column.
pub fn blocked(w: usize, h: usize) -> Vec<(usize, usize)> {
    let (bw, bh) = (w / BLOCK * BLOCK, h / BLOCK * BLOCK);
    let mut cells = Vec::with_capacity(w * h);
    for by in (0..bh).step_by(BLOCK) {
        for bx in (0..bw).step_by(BLOCK) {
            for j in by..by + BLOCK {
                for i in bx..bx + BLOCK {
                    cells.push((i, j));
                }
            }
        }
    }
    for j in 0..h {
        for i in 0..w {
            if i >= bw || j >= bh {
                cells.push((i, j));
            }
        }
    }
    cells
}
