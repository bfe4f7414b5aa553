//! The comparison metrics.
//!
//! All pixel metrics are over the colour channels R, G, B of the linear HDR values,
//! averaged over pixels and channels, as is usual in rendering papers:
//!
//! - MSE = mean (t - r)^2, RMSE = sqrt(MSE);
//! - PSNR = 10 log10(peak^2 / MSE) dB with peak = 1 (display white; HDR values above
//!   it are errors like any other), infinite for identical images;
//! - relative MSE = mean (t - r)^2 / (r^2 + 0.01) (Rousselle, Knaus and Zwicker 2011,
//!   "Adaptive sampling and reconstruction using greedy error minimization"):
//!   error relative to the reference's brightness, with 0.01 keeping black pixels finite;
//! - FLIP mean of the LDR-FLIP map of the tone-mapped images ([`super::tonemap`]).

use super::{flip, tonemap, LinearImage, MetricsError};
use serde::Serialize;

/// The epsilon of relative MSE's denominator (Rousselle et al. 2011).
pub const REL_MSE_EPSILON: f64 = 0.01;

/// How images are compared.
#[derive(Clone, Copy, Debug)]
pub struct CompareOptions {
    /// Exposure in stops applied before tone mapping for FLIP (0: values as stored).
    pub exposure: f32,
    /// FLIP's viewing condition.
    pub pixels_per_degree: f32,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self { exposure: 0.0, pixels_per_degree: flip::DEFAULT_PIXELS_PER_DEGREE }
    }
}

/// The numbers `satrender diff` prints.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ImageMetrics {
    /// The reference image's name.
    pub reference: String,
    /// The test image's name.
    pub test: String,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Mean squared error over R, G, B.
    pub mse: f64,
    /// Root mean squared error.
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB for peak 1; infinite (JSON `null`) when identical.
    pub psnr_db: f64,
    /// Relative MSE (see the module docs).
    pub rel_mse: f64,
    /// Mean LDR-FLIP error in [0, 1].
    pub flip_mean: f64,
    /// Largest absolute difference of any colour sample.
    pub max_abs_error: f64,
    /// RMSE of the alpha channel, when both images have one.
    pub alpha_rmse: Option<f64>,
    /// NaN or infinite samples (in either image) that were read as 0.
    pub nonfinite_samples: usize,
}

/// Metrics plus the per-pixel maps a heat map is drawn from.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The summary numbers.
    pub metrics: ImageMetrics,
    /// Per-pixel LDR-FLIP error in [0, 1], row-major.
    pub flip_map: Vec<f32>,
    /// Per-pixel RMS colour error sqrt(mean_c (t - r)^2), row-major.
    pub abs_map: Vec<f32>,
}

/// Compares `test` against `reference`.
pub fn compare(
    reference: &LinearImage,
    test: &LinearImage,
    options: &CompareOptions,
) -> Result<Comparison, MetricsError> {
    if reference.width != test.width || reference.height != test.height {
        return Err(MetricsError::SizeMismatch {
            a: reference.name.clone(),
            aw: reference.width,
            ah: reference.height,
            b: test.name.clone(),
            bw: test.width,
            bh: test.height,
        });
    }
    if reference.pixels.is_empty() {
        return Err(MetricsError::Empty(reference.name.clone()));
    }

    let mut sum_sq = 0.0f64;
    let mut sum_rel = 0.0f64;
    let mut sum_alpha = 0.0f64;
    let mut max_abs = 0.0f64;
    let mut abs_map = Vec::with_capacity(reference.pixels.len());
    for (r, t) in reference.pixels.iter().zip(&test.pixels) {
        let mut pixel_sq = 0.0f64;
        for c in 0..3 {
            let (rv, tv) = (f64::from(r[c]), f64::from(t[c]));
            let d = tv - rv;
            pixel_sq += d * d;
            sum_rel += d * d / (rv * rv + REL_MSE_EPSILON);
            max_abs = max_abs.max(d.abs());
        }
        sum_sq += pixel_sq;
        abs_map.push((pixel_sq / 3.0).sqrt() as f32);
        let da = f64::from(t[3]) - f64::from(r[3]);
        sum_alpha += da * da;
    }
    let samples = (reference.pixels.len() * 3) as f64;
    let mse = sum_sq / samples;
    let psnr_db = if mse > 0.0 { -10.0 * mse.log10() } else { f64::INFINITY };

    let flip_map = flip::flip_map(
        &tonemap::tonemap_rgb8(reference, options.exposure),
        &tonemap::tonemap_rgb8(test, options.exposure),
        reference.width,
        reference.height,
        options.pixels_per_degree,
    )?;
    let flip_mean = flip_map.iter().map(|&v| f64::from(v)).sum::<f64>() / flip_map.len() as f64;

    let metrics = ImageMetrics {
        reference: reference.name.clone(),
        test: test.name.clone(),
        width: reference.width,
        height: reference.height,
        mse,
        rmse: mse.sqrt(),
        psnr_db,
        rel_mse: sum_rel / samples,
        flip_mean,
        max_abs_error: max_abs,
        alpha_rmse: (reference.has_alpha && test.has_alpha)
            .then(|| (sum_alpha / reference.pixels.len() as f64).sqrt()),
        nonfinite_samples: reference.nonfinite_samples + test.nonfinite_samples,
    };
    Ok(Comparison { metrics, flip_map, abs_map })
}
