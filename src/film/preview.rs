//! PNG preview: exposure, a filmic tone map, sRGB encoding.
//!
//! Tone map: the ACES fit by Stephen Hill (the `ACESFitted` of his BakingLab
//! `ACES.hlsl`, MIT licence, 2016): linear sRGB -> ACES AP1-ish input matrix (which
//! also holds the RRT's saturation), the rational fit of the RRT + ODT curve
//! `(x (x + 0.0245786) - 0.000090537) / (x (0.983729 x + 0.432_951) + 0.238081)`,
//! and the output matrix back to linear sRGB, then the sRGB OETF (IEC 61966-2-1).

use super::{write_atomically, Film, FilmError};
use glam::{Mat3, Vec3};
use std::path::Path;

/// Hill's ACES input matrix (rows as in the HLSL source; glam is column-major).
fn aces_input() -> Mat3 {
    Mat3::from_cols_array(&[
        0.59719, 0.35458, 0.04823, 0.07600, 0.90834, 0.01566, 0.02840, 0.13383, 0.83777,
    ])
    .transpose()
}

/// Hill's ACES output matrix.
fn aces_output() -> Mat3 {
    Mat3::from_cols_array(&[
        1.60475, -0.53108, -0.07367, -0.10208, 1.10813, -0.00605, -0.00327, -0.07276, 1.07602,
    ])
    .transpose()
}

fn rrt_odt_fit(v: Vec3) -> Vec3 {
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.432_951) + 0.238081;
    a / b
}

/// ACES-fitted filmic tone map of linear scene-referred RGB to linear display RGB in `[0, 1]`.
pub fn aces_fitted(rgb: Vec3) -> Vec3 {
    let rgb = if rgb.is_finite() { rgb.max(Vec3::ZERO) } else { Vec3::ZERO };
    (aces_output() * rrt_odt_fit(aces_input() * rgb)).clamp(Vec3::ZERO, Vec3::ONE)
}

/// sRGB OETF of a linear value in `[0, 1]`.
pub fn srgb_encode(x: f32) -> f32 {
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// One display pixel from linear radiance at `exposure` stops.
pub fn display_pixel(rgb: Vec3, exposure: f32) -> [u8; 3] {
    let m = aces_fitted(rgb * exposure.exp2());
    [m.x, m.y, m.z].map(|c| (srgb_encode(c) * 255.0 + 0.5).clamp(0.0, 255.0) as u8)
}

/// Writes the film's window as an 8-bit sRGB PNG (temporary file + rename).
pub fn write_png(film: &Film, path: &Path, exposure: f32) -> Result<(), FilmError> {
    let (w, h) = (film.window.width(), film.window.height());
    let mut buf = Vec::with_capacity((w * h * 3) as usize);
    for p in film.pixels() {
        buf.extend_from_slice(&display_pixel(p.rgba.truncate(), exposure));
    }
    let encode_err = |e: String| FilmError::Encode { path: path.display().to_string(), message: e };
    let img =
        image::RgbImage::from_raw(w, h, buf).ok_or_else(|| encode_err("bad image size".into()))?;
    write_atomically(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png).map_err(|e| encode_err(e.to_string()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_map_is_monotone_and_bounded() {
        let mut last = -1.0;
        for i in 0..100 {
            let v = aces_fitted(Vec3::splat(i as f32 * 0.2)).x;
            assert!(v >= last && v <= 1.0);
            last = v;
        }
        assert!(aces_fitted(Vec3::ZERO).x < 1e-3);
        // Mid grey lands in the lower-middle of the display range.
        let g = aces_fitted(Vec3::splat(0.18)).x;
        assert!(g > 0.08 && g < 0.2, "{g}");
        assert_eq!(display_pixel(Vec3::splat(f32::NAN), 0.0), [0, 0, 0]);
        assert_eq!(display_pixel(Vec3::splat(1e9), 0.0), [255, 255, 255]);
    }
}
