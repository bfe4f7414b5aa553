//! Heat-map PNGs of per-pixel error, coloured with FLIP's magma colour map.

use super::{Comparison, MetricsError};
use std::path::Path;

/// Which per-pixel error a heat map shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HeatmapKind {
    /// The LDR-FLIP map, already in [0, 1] (black: no visible difference).
    Flip,
    /// RMS colour error, scaled so the largest error is the top of the colour map.
    Abs,
}

/// RGB8 pixels of the heat map of `comparison`.
pub fn heatmap_rgb8(comparison: &Comparison, kind: HeatmapKind) -> Vec<u8> {
    let values: Vec<f32> = match kind {
        HeatmapKind::Flip => comparison.flip_map.clone(),
        HeatmapKind::Abs => {
            let max = comparison.abs_map.iter().fold(0.0f32, |m, &v| m.max(v));
            let scale = if max > 0.0 { 1.0 / max } else { 0.0 };
            comparison.abs_map.iter().map(|&v| v * scale).collect()
        }
    };
    let lut = nv_flip::magma_lut().to_vec();
    let entries = lut.len() / 3;
    values
        .iter()
        .flat_map(|&v| {
            let i = ((v.clamp(0.0, 1.0) * (entries - 1) as f32).round() as usize).min(entries - 1);
            [lut[3 * i], lut[3 * i + 1], lut[3 * i + 2]]
        })
        .collect()
}

/// Writes the heat map of `comparison` as a PNG.
pub fn write_heatmap(
    comparison: &Comparison,
    kind: HeatmapKind,
    path: &Path,
) -> Result<(), MetricsError> {
    let err = |message: String| MetricsError::Write { file: path.to_path_buf(), message };
    let (w, h) = (comparison.metrics.width, comparison.metrics.height);
    let (w, h) = match (u32::try_from(w), u32::try_from(h)) {
        (Ok(w), Ok(h)) => (w, h),
        _ => return Err(err(format!("{w}x{h} is too large for PNG"))),
    };
    let img = image::RgbImage::from_raw(w, h, heatmap_rgb8(comparison, kind))
        .ok_or_else(|| err("pixel buffer does not match the image size".into()))?;
    img.save_with_format(path, image::ImageFormat::Png).map_err(|e| err(e.to_string()))
}
