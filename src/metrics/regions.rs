//! Edge and interior pixels: where an image's error comes from.
//!
//! Antialiasing errors concentrate at geometric discontinuities (silhouettes,
//! occlusion boundaries, creases) while texture filtering errors live inside
//! surfaces, so `satrender diff --edges-from G.exr` splits every metric into the two.
//! The mask comes from a geometry render `G.exr` (any render with the `Z` AOV, and
//! `N` when present), never from the images being compared, so it is the same for
//! every test image:
//!
//! - **coverage**: a pixel is covered when its depth is finite (`Z` below
//!   [`crate::film::BACKGROUND_DEPTH`]); a covered pixel next to an uncovered one
//!   (8-neighbourhood) is an edge, and so is the uncovered one;
//! - **depth**: a planar surface has zero second difference of depth along any line
//!   of pixels (depth is an affine function of the pixel position up to perspective,
//!   whose second-order term is far below [`DEPTH_CURVATURE`] within a pixel), so
//!   `|z(-1) - 2 z(0) + z(+1)| > DEPTH_CURVATURE * z(0)` along a row, column or
//!   diagonal marks an occlusion boundary or a crease of the depth field;
//! - **normals** (if `N` is present): neighbours whose normals differ by more than
//!   [`NORMAL_EDGE_DEG`].
//!
//! Both pixels of every marked pair are edges, so the edge region is a band about two
//! pixels wide along each discontinuity: the pixels a one-sample-per-pixel render
//! can get wrong.

use super::MetricsError;
use crate::film::BACKGROUND_DEPTH;
use std::path::Path;

/// Relative second difference of depth that marks a discontinuity (5% of the depth
/// across two pixels: a smooth surface in any sensible view bends far less).
pub const DEPTH_CURVATURE: f32 = 0.05;

/// Angle between neighbouring normals that marks a crease.
pub const NORMAL_EDGE_DEG: f32 = 30.0;

/// Which pixels are edge pixels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EdgeMask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` flags, row-major; `true` for an edge pixel.
    pub edge: Vec<bool>,
}

impl EdgeMask {
    /// The mask of a depth image (`f32::MAX` or any non-finite or non-positive value
    /// is background) and, optionally, unit normals.
    pub fn from_geometry(
        width: usize,
        height: usize,
        depth: &[f32],
        normals: Option<&[[f32; 3]]>,
    ) -> Self {
        let n = width * height;
        assert_eq!(depth.len(), n, "depth must have width * height values");
        let covered =
            |i: usize| depth[i].is_finite() && depth[i] > 0.0 && depth[i] < BACKGROUND_DEPTH;
        let cos_edge = NORMAL_EDGE_DEG.to_radians().cos();
        let mut edge = vec![false; n];
        let at = |x: i64, y: i64| -> Option<usize> {
            ((0..width as i64).contains(&x) && (0..height as i64).contains(&y))
                .then(|| y as usize * width + x as usize)
        };
        // Half of the 8-neighbourhood: each pair is visited once.
        const STEPS: [(i64, i64); 4] = [(1, 0), (0, 1), (1, 1), (1, -1)];
        for y in 0..height as i64 {
            for x in 0..width as i64 {
                let Some(i) = at(x, y) else { continue };
                for (dx, dy) in STEPS {
                    let Some(j) = at(x + dx, y + dy) else { continue };
                    let mut split = covered(i) != covered(j);
                    if !split && covered(i) {
                        if let Some(nm) = normals {
                            let d = nm[i][0] * nm[j][0] + nm[i][1] * nm[j][1] + nm[i][2] * nm[j][2];
                            split = d < cos_edge;
                        }
                    }
                    if split {
                        edge[i] = true;
                        edge[j] = true;
                    }
                    // Second difference centred on j: i, j, k on one line.
                    let Some(k) = at(x + 2 * dx, y + 2 * dy) else { continue };
                    if covered(i) && covered(j) && covered(k) {
                        let second = depth[i] - 2.0 * depth[j] + depth[k];
                        if second.abs() > DEPTH_CURVATURE * depth[j] {
                            edge[i] = true;
                            edge[j] = true;
                            edge[k] = true;
                        }
                    }
                }
            }
        }
        Self { width, height, edge }
    }

    /// Reads the `Z` (and, if present, `N.X`, `N.Y`, `N.Z`) channels of `path`.
    pub fn read(path: &Path) -> Result<Self, MetricsError> {
        use super::exr_input::read_channels;
        let Some((width, height, mut z)) = read_channels(path, &["Z"], BACKGROUND_DEPTH)? else {
            return Err(MetricsError::MissingChannel {
                file: path.to_path_buf(),
                channel: "Z",
                found: "no layer with Z (render the mask with --aov Z)".into(),
            });
        };
        let normals = read_channels(path, &["N.X", "N.Y", "N.Z"], 0.0)?.map(|(_, _, c)| {
            (0..width * height).map(|i| [c[0][i], c[1][i], c[2][i]]).collect::<Vec<_>>()
        });
        Ok(Self::from_geometry(width, height, &z.remove(0), normals.as_deref()))
    }

    /// Number of edge pixels.
    pub fn edge_pixels(&self) -> usize {
        self.edge.iter().filter(|&&e| e).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tilted plane (depth affine in x and y) has no edges; a step in depth and a
    /// hole do, and only next to them.
    #[test]
    fn marks_steps_and_holes_but_not_slopes() {
        let (w, h) = (12, 10);
        let plane = |x: usize, y: usize| 5.0 + 0.3 * x as f32 + 0.1 * y as f32;
        let depth: Vec<f32> = (0..w * h).map(|i| plane(i % w, i / w)).collect();
        assert_eq!(EdgeMask::from_geometry(w, h, &depth, None).edge_pixels(), 0);

        let mut step = depth.clone();
        for y in 0..h {
            for x in 6..w {
                step[y * w + x] += 3.0;
            }
        }
        let m = EdgeMask::from_geometry(w, h, &step, None);
        for y in 0..h {
            for x in 0..w {
                let expect = (4..=7).contains(&x);
                if !expect {
                    assert!(!m.edge[y * w + x], "({x},{y}) is far from the step");
                }
            }
            // The two pixels on either side of the step are always marked.
            assert!(m.edge[y * w + 5] && m.edge[y * w + 6], "row {y}");
        }

        let mut hole = depth;
        hole[4 * w + 4] = BACKGROUND_DEPTH;
        let m = EdgeMask::from_geometry(w, h, &hole, None);
        assert_eq!(m.edge_pixels(), 9, "the hole and its 8 neighbours");
    }

    #[test]
    fn marks_creases_of_the_normal_field() {
        let (w, h) = (8, 4);
        let depth = vec![2.0; w * h];
        let normals: Vec<[f32; 3]> =
            (0..w * h).map(|i| if i % w < 4 { [0.0, 0.0, 1.0] } else { [0.0, 0.6, 0.8] }).collect();
        // 36.9 degrees between the halves: above the threshold.
        let m = EdgeMask::from_geometry(w, h, &depth, Some(&normals));
        for i in 0..w * h {
            assert_eq!(m.edge[i], i % w == 3 || i % w == 4, "pixel {i}");
        }
    }
}
