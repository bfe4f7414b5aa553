//! Resource limits of one render, checked before the film is allocated.
//!
//! The film stores about 60 bytes per pixel (beauty, AOVs, sample counts) and every
//! sample costs five rays, so a mistyped size or sample count would otherwise exhaust
//! memory or run for days instead of failing. [`Renderer::render`](super::Renderer::render)
//! checks [`RenderSettings::limits`](super::RenderSettings::limits) first; the CLI checks
//! the same struct early (before loading the scene) for a prompt error.

use super::refine::MAX_AA_DEPTH;
use super::{AaMode, RenderSettings};

/// Largest image size and effort a render accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderLimits {
    /// Largest image width or height in pixels.
    pub max_side: u32,
    /// Largest pixel count of the full image (width x height).
    pub max_pixels: u64,
    /// Largest samples per pixel.
    pub max_spp: u32,
    /// Largest number of bounces of the path integrator.
    pub max_bounces: u32,
}

impl Default for RenderLimits {
    /// 32768 per side, 2^26 pixels (a 4 GB film; 8K UHD is 2^25), 65536 spp, 64 bounces.
    fn default() -> Self {
        Self {
            max_side: 32768,
            max_pixels: crate::film::assemble::MAX_FRAME_PIXELS as u64,
            max_spp: 1 << 16,
            max_bounces: 64,
        }
    }
}

/// A render request outside its [`RenderLimits`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LimitError {
    /// The image is empty or larger than the limits.
    #[error(
        "a {width}x{height} image is not allowed (1 to {max_side} pixels per side and at most {max_pixels} pixels)"
    )]
    ImageSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// [`RenderLimits::max_side`].
        max_side: u32,
        /// [`RenderLimits::max_pixels`].
        max_pixels: u64,
    },
    /// No samples, or more than the limit.
    #[error("{spp} samples per pixel is not allowed (1 to {max})")]
    Samples {
        /// Requested samples per pixel.
        spp: u32,
        /// [`RenderLimits::max_spp`].
        max: u32,
    },
    /// More bounces than the limit (or none).
    #[error("a maximum path depth of {depth} is not allowed (1 to {max})")]
    Bounces {
        /// Requested [`RenderSettings::max_depth`].
        depth: u32,
        /// [`RenderLimits::max_bounces`].
        max: u32,
    },
    /// Adaptive antialiasing deeper than the refiner's lattice allows.
    #[error("an antialiasing depth of {depth} is not allowed (at most {max})")]
    AaDepth {
        /// Requested depth.
        depth: u32,
        /// [`MAX_AA_DEPTH`].
        max: u32,
    },
}

impl RenderLimits {
    /// Checks an image size.
    pub fn check_size(&self, width: u32, height: u32) -> Result<(), LimitError> {
        let pixels = u64::from(width) * u64::from(height);
        if width == 0
            || height == 0
            || width > self.max_side
            || height > self.max_side
            || pixels > self.max_pixels
        {
            return Err(LimitError::ImageSize {
                width,
                height,
                max_side: self.max_side,
                max_pixels: self.max_pixels,
            });
        }
        Ok(())
    }

    /// Checks a sample count.
    pub fn check_spp(&self, spp: u32) -> Result<(), LimitError> {
        if spp == 0 || spp > self.max_spp {
            return Err(LimitError::Samples { spp, max: self.max_spp });
        }
        Ok(())
    }

    /// Checks everything a render of a `width` x `height` image with `settings` asks for.
    pub fn check(
        &self,
        width: u32,
        height: u32,
        settings: &RenderSettings,
    ) -> Result<(), LimitError> {
        self.check_size(width, height)?;
        self.check_spp(settings.spp)?;
        if settings.max_depth == 0 || settings.max_depth > self.max_bounces {
            return Err(LimitError::Bounces { depth: settings.max_depth, max: self.max_bounces });
        }
        if let AaMode::Adaptive { depth } = settings.aa {
            if depth > MAX_AA_DEPTH {
                return Err(LimitError::AaDepth { depth, max: MAX_AA_DEPTH });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_at_and_past_each_limit() {
        let l = RenderLimits::default();
        assert_eq!(l.check_size(32768, 2048), Ok(()));
        assert_eq!(l.check_size(8192, 8192), Ok(()), "exactly 2^26 pixels");
        assert!(l.check_size(8192, 8193).is_err(), "one row past 2^26 pixels");
        assert!(l.check_size(32769, 1).is_err());
        assert!(l.check_size(1, 32769).is_err());
        assert!(l.check_size(0, 10).is_err());
        assert!(l.check_size(10, 0).is_err());
        // u32 x u32 does not overflow into an accepted size.
        assert!(l.check_size(u32::MAX, u32::MAX).is_err());
        let small = RenderLimits { max_side: 100, max_pixels: 5000, ..l };
        assert_eq!(small.check_size(100, 50), Ok(()));
        assert_eq!(
            small.check_size(100, 51),
            Err(LimitError::ImageSize { width: 100, height: 51, max_side: 100, max_pixels: 5000 })
        );
    }

    #[test]
    fn samples_bounces_and_aa_depth() {
        let l = RenderLimits::default();
        let ok = RenderSettings::default();
        assert_eq!(l.check(64, 64, &ok), Ok(()));
        let spp = |spp| RenderSettings { spp, ..RenderSettings::default() };
        assert_eq!(l.check(64, 64, &spp(1 << 16)), Ok(()));
        assert_eq!(l.check(64, 64, &spp(0)), Err(LimitError::Samples { spp: 0, max: 1 << 16 }));
        assert!(l.check(64, 64, &spp((1 << 16) + 1)).is_err());
        let bounces = |max_depth| RenderSettings { max_depth, ..RenderSettings::default() };
        assert_eq!(l.check(64, 64, &bounces(64)), Ok(()));
        assert_eq!(l.check(64, 64, &bounces(65)), Err(LimitError::Bounces { depth: 65, max: 64 }));
        assert!(l.check(64, 64, &bounces(0)).is_err());
        let aa = |depth| RenderSettings { aa: AaMode::Adaptive { depth }, ..ok.clone() };
        assert_eq!(l.check(64, 64, &aa(MAX_AA_DEPTH)), Ok(()));
        assert_eq!(
            l.check(64, 64, &aa(MAX_AA_DEPTH + 1)),
            Err(LimitError::AaDepth { depth: MAX_AA_DEPTH + 1, max: MAX_AA_DEPTH })
        );
    }
}
