//! Ray orders: a frame's primary bundles laid out per tile, ready to trace.
//!
//! The image is cut into square tiles (the unit of parallel work, as in the
//! renderer). Each tile holds its rays in one of three orders, split into segments
//! that a [`super::Strategy`] traces at its widths, plus for every pixel the indices
//! of its five bundle rays (centre, then corners in raster order), so results can be
//! compared pixel by pixel whatever the order. The renderer's two orders (bundles and
//! the shared grid) come from the renderer's own layout, [`crate::render::layout`],
//! so the benchmark times exactly what the renderer traces.

use crate::camera::Camera;
use crate::raster::PixelRect;
use crate::ray::{Ray, RayBlock, BLOCK_LANES};
use crate::render::layout::{per_pixel_rays, per_pixel_slots, SharedGrid};
use std::ops::Range;

/// How a tile's rays are ordered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayOrder {
    /// Pixel by pixel (row-major), each pixel's five bundle rays together.
    Bundles,
    /// All pixels' four corner rays (4 per pixel), then all centre rays.
    CornersThenCentres,
    /// The tile's `(w+1) x (h+1)` distinct corner rays, then its `w x h` centre rays,
    /// each in 4x4 blocks padded to whole blocks: the renderer's shared-corner grid
    /// ([`SharedGrid`]).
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
    /// The shared grid's rays as 16-lane blocks (`rays[k]` is lane `k % 16` of block
    /// `k / 16`), for [`crate::accel::Accel::intersect_blocks`]; empty for other orders.
    pub blocks: Vec<RayBlock>,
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
        let tiles = PixelRect::full(width, height)
            .tiles(tile)
            .into_iter()
            .map(|rect| TileRays::new(camera, rect, order))
            .collect();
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
    /// Lays out the tile `rect`.
    pub fn new(camera: &Camera, rect: PixelRect, order: RayOrder) -> Self {
        let pixels =
            || (rect.y0..rect.y1).flat_map(move |y| (rect.x0..rect.x1).map(move |x| (x, y)));
        let to_u32 = |s: [usize; 5]| s.map(|k| k as u32);
        let n = rect.area() as usize;
        let mut blocks = Vec::new();
        let (rays, slots, active, segments) = match order {
            RayOrder::Bundles => {
                let rays = per_pixel_rays(camera, rect);
                let slots = pixels().map(|(x, y)| to_u32(per_pixel_slots(rect, x, y))).collect();
                let seg = Segment { kind: SegmentKind::Bundles, range: 0..rays.len() };
                (rays, slots, 5 * n, vec![seg])
            }
            RayOrder::CornersThenCentres => {
                let mut rays = Vec::with_capacity(5 * n);
                let mut centres = Vec::with_capacity(n);
                let mut slots = Vec::with_capacity(n);
                for (i, (x, y)) in pixels().enumerate() {
                    let [c, rest @ ..] = camera.bundle(x, y);
                    rays.extend(rest);
                    centres.push(c);
                    let b = 4 * i as u32;
                    slots.push([(4 * n + i) as u32, b, b + 1, b + 2, b + 3]);
                }
                rays.extend(centres);
                let segs = vec![
                    Segment { kind: SegmentKind::Corners, range: 0..4 * n },
                    Segment { kind: SegmentKind::Centres, range: 4 * n..5 * n },
                ];
                (rays, slots, 5 * n, segs)
            }
            RayOrder::SharedGrid => {
                let grid = SharedGrid::new(rect);
                blocks = grid.blocks(camera);
                let rays: Vec<Ray> =
                    blocks.iter().flat_map(|b| (0..BLOCK_LANES).map(|l| b.get(l))).collect();
                let slots = pixels().map(|(x, y)| to_u32(grid.bundle_slots(x, y))).collect();
                let seg = Segment { kind: SegmentKind::Grid, range: 0..rays.len() };
                (rays, slots, grid.active() as usize, vec![seg])
            }
        };
        Self {
            origin: (rect.x0, rect.y0),
            size: (rect.width(), rect.height()),
            rays,
            blocks,
            active,
            segments,
            slots,
        }
    }
}
