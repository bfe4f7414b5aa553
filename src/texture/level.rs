//! One image level as normalised `f32` texels, with wrapped texel fetches: the storage
//! the point-sampling, bilinear, mip-map and EWA filters read.

use super::wrap::wrap_index;
use super::{TexelImage, Texels, WrapMode};

/// A `width x height` level with `channels` interleaved `f32` values per texel.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelLevel {
    width: u32,
    height: u32,
    channels: usize,
    data: Vec<f32>,
}

impl TexelLevel {
    /// Converts a decoded image to normalised `f32` (`x / 255`, `x / 65535`); missing
    /// texels of a short buffer read as 0, non-finite floats as 0.
    pub fn from_image(image: &TexelImage) -> Self {
        let width = image.width.max(1);
        let height = image.height.max(1);
        let channels = usize::from(image.channels.clamp(1, 4));
        let n = width as usize * height as usize * channels;
        let data = match &image.texels {
            Texels::U8(d) => {
                (0..n).map(|k| d.get(k).map_or(0.0, |&v| f32::from(v) / 255.0)).collect()
            }
            Texels::U16(d) => {
                (0..n).map(|k| d.get(k).map_or(0.0, |&v| f32::from(v) / 65535.0)).collect()
            }
            Texels::F32(d) => {
                (0..n).map(|k| d.get(k).copied().filter(|v| v.is_finite()).unwrap_or(0.0)).collect()
            }
        };
        Self { width, height, channels, data }
    }

    /// A level from raw values; `data` must hold `width * height * channels` values
    /// (missing ones read as 0).
    pub fn from_raw(width: u32, height: u32, channels: usize, data: Vec<f32>) -> Self {
        Self { width: width.max(1), height: height.max(1), channels: channels.clamp(1, 4), data }
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Channels per texel.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Bytes of texel storage.
    pub fn bytes(&self) -> usize {
        self.data.len() * std::mem::size_of::<f32>()
    }

    /// Texel `(i, j)` after wrapping each index; unused channels are 0.
    pub fn fetch(&self, i: i64, j: i64, wrap_s: WrapMode, wrap_t: WrapMode) -> [f32; 4] {
        let x = wrap_index(i, self.width, wrap_s) as usize;
        let y = wrap_index(j, self.height, wrap_t) as usize;
        let base = (y * self.width as usize + x) * self.channels;
        let mut out = [0.0; 4];
        if let Some(t) = self.data.get(base..base + self.channels) {
            out[..self.channels].copy_from_slice(t);
        }
        out
    }
}
