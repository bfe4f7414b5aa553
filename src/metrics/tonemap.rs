//! HDR to display-referred 8-bit sRGB, the input FLIP expects.
//!
//! LDR-FLIP (Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating
//! Images") compares sRGB-encoded images. Renders are linear HDR, so both
//! images are mapped exactly as the PNG preview maps them
//! ([`crate::film::preview::display_pixel`]: exposure, ACES-fitted tone curve, sRGB
//! OETF): FLIP then scores the difference a user sees in the previews.

use super::LinearImage;
use crate::film::preview::{aces_fitted, display_pixel, srgb_encode};
use glam::Vec3;

/// Tightly packed RGB8 rows of `image` at `exposure` stops (alpha dropped: EXR colour
/// is premultiplied, so the colour channels already show the image over black).
pub fn tonemap_rgb8(image: &LinearImage, exposure: f32) -> Vec<u8> {
    image.pixels.iter().flat_map(|p| display_pixel(Vec3::new(p[0], p[1], p[2]), exposure)).collect()
}

/// The display value in `[0, 1]` of a linear pixel at `exposure` stops: the preview's
/// mapping ([`display_pixel`]) before quantisation to 8 bits.
pub fn display_rgb(p: &[f32; 4], exposure: f32) -> [f32; 3] {
    let m = aces_fitted(Vec3::new(p[0], p[1], p[2]) * exposure.exp2());
    [m.x, m.y, m.z].map(srgb_encode)
}
