//! Raster regions: half-open pixel rectangles and their tiling.
//!
//! Raster space is the camera's (see [`crate::camera`]): pixel `(x, y)` covers
//! `[x, x+1) x [y, y+1)`, `y` grows downwards. A [`PixelRect`] is the vocabulary that
//! the film (its data window), the renderer (its tiles and crop) and the benchmark
//! share; like [`crate::ray`] it is a leaf module that imports nothing of the crate, so
//! none of those layers has to reach into another to name a region of pixels.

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

    /// Whether pixel `(x, y)` is inside.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_rect_once() {
        let r = PixelRect { x0: 3, y0: 2, x1: 40, y1: 21 };
        let tiles = r.tiles(16);
        assert_eq!(tiles.iter().map(PixelRect::area).sum::<u64>(), r.area());
        assert_eq!(tiles[0], PixelRect { x0: 3, y0: 2, x1: 19, y1: 18 });
        assert_eq!(*tiles.last().unwrap(), PixelRect { x0: 35, y0: 18, x1: 40, y1: 21 });
        assert!(r.contains(3, 2) && !r.contains(40, 2) && !r.contains(3, 21));
    }
}
