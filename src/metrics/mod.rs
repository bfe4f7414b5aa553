//! Image comparison: how far a rendered image is from a reference.
//!
//! [`exr_input`] reads the beauty channels (`R,G,B[,A]`) of an OpenEXR file into a
//! [`LinearImage`]; [`compare()`] computes RMSE, PSNR and relative MSE on the linear HDR
//! values, tone-mapped RMSE and FLIP ([`flip`]) on tone-mapped ([`tonemap`]) copies;
//! [`regions`] splits them into edge and interior pixels; [`heatmap`] turns
//! the per-pixel error into a PNG. `satrender diff` and `scripts/quality-table.sh`
//! are built on this module.

pub mod compare;
pub mod exr_input;
pub mod flip;
pub mod heatmap;
pub mod regions;
pub mod tonemap;

pub use compare::{compare, Comparison, ImageMetrics, RegionMetrics, RegionSplit};
pub use exr_input::read_beauty;
pub use regions::EdgeMask;

use std::path::PathBuf;

/// Why two images could not be compared. Every message names the file(s).
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// The file does not exist.
    #[error("{0}: no such file")]
    NotFound(PathBuf),
    /// The file exists but is not a readable OpenEXR image.
    #[error("{file}: cannot read OpenEXR: {message}")]
    Read {
        /// The file.
        file: PathBuf,
        /// What the EXR reader said.
        message: String,
    },
    /// No layer of the file has the beauty channel.
    #[error(
        "{file}: no layer has a '{channel}' channel (beauty needs R, G and B; found: {found})"
    )]
    MissingChannel {
        /// The file.
        file: PathBuf,
        /// The missing channel name.
        channel: &'static str,
        /// The channel names that are there, for the message.
        found: String,
    },
    /// A channel's sample count does not match its layer's data window (subsampled
    /// channels are not supported).
    #[error("{file}: channel '{channel}' has {samples} samples for a {width}x{height} data window (subsampled channels are not supported)")]
    BadChannel {
        /// The file.
        file: PathBuf,
        /// The channel name.
        channel: String,
        /// Number of samples found.
        samples: usize,
        /// Data window width.
        width: usize,
        /// Data window height.
        height: usize,
    },
    /// The two images have different sizes.
    #[error("size mismatch: {a} is {aw}x{ah}, {b} is {bw}x{bh}")]
    SizeMismatch {
        /// First image's name.
        a: String,
        /// Its width.
        aw: usize,
        /// Its height.
        ah: usize,
        /// Second image's name.
        b: String,
        /// Its width.
        bw: usize,
        /// Its height.
        bh: usize,
    },
    /// An image has no pixels.
    #[error("{0}: image has no pixels")]
    Empty(String),
    /// The heat map could not be written.
    #[error("{file}: cannot write heat map: {message}")]
    Write {
        /// The file.
        file: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// A linear-light RGBA image, row-major from the top-left pixel of the display window.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    /// Where it came from, for messages.
    pub name: String,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` pixels; alpha is 1 when the file has no `A` channel.
    pub pixels: Vec<[f32; 4]>,
    /// Whether the file had an `A` channel.
    pub has_alpha: bool,
    /// Samples that were NaN or infinite and were replaced by 0 (reported, never hidden).
    pub nonfinite_samples: usize,
    /// Pixels of the image the file actually stores (its data window clipped to the
    /// display window); the others were filled with transparent black. Equal to
    /// `width * height` for a full frame, smaller for a `--crop` render.
    pub stored_pixels: usize,
}

impl LinearImage {
    /// An image of one colour, for tests and synthetic comparisons.
    pub fn constant(name: &str, width: usize, height: usize, rgba: [f32; 4]) -> Self {
        Self {
            name: name.to_string(),
            width,
            height,
            pixels: vec![rgba; width * height],
            has_alpha: true,
            nonfinite_samples: 0,
            stored_pixels: width * height,
        }
    }

    /// Builds an image from pixels, replacing non-finite samples by 0 and counting them.
    ///
    /// Returns `None` when `pixels.len() != width * height`.
    pub fn from_pixels(
        name: &str,
        width: usize,
        height: usize,
        mut pixels: Vec<[f32; 4]>,
        has_alpha: bool,
    ) -> Option<Self> {
        if width.checked_mul(height)? != pixels.len() {
            return None;
        }
        let mut nonfinite_samples = 0;
        for s in pixels.iter_mut().flat_map(|p| p.iter_mut()) {
            if !s.is_finite() {
                *s = 0.0;
                nonfinite_samples += 1;
            }
        }
        Some(Self {
            name: name.to_string(),
            width,
            height,
            pixels,
            has_alpha,
            nonfinite_samples,
            stored_pixels: width * height,
        })
    }
}
