//! HDR to display-referred 8-bit sRGB, the input FLIP expects.
//!
//! LDR-FLIP (Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating
//! Images", section 3) compares sRGB-encoded images. Renders are linear HDR, so both
//! images are mapped the same way first: scale by `2^exposure`, clamp to [0, 1], encode
//! with the sRGB transfer function (IEC 61966-2-1). A clamp, not a curve, so that
//! values in [0, 1] (the bulk of a well-exposed render) are compared unchanged.

use super::LinearImage;

/// The sRGB opto-electronic transfer function (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// One linear value to an 8-bit sRGB code, after exposure and clamping.
pub fn to_srgb8(linear: f32, scale: f32) -> u8 {
    let v = (linear * scale).clamp(0.0, 1.0);
    // `clamp` keeps NaN; LinearImage has already replaced non-finite samples.
    (srgb_encode(v) * 255.0 + 0.5) as u8
}

/// Tightly packed RGB8 rows of `image` (alpha dropped: EXR colour is premultiplied,
/// so the colour channels already show the image over black).
pub fn tonemap_rgb8(image: &LinearImage, exposure: f32) -> Vec<u8> {
    let scale = exposure.exp2();
    image.pixels.iter().flat_map(|p| [p[0], p[1], p[2]].map(|c| to_srgb8(c, scale))).collect()
}
