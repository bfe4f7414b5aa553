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
//! - tone-mapped RMSE: RMSE of the display values in [0, 1] (exposure, ACES-fitted
//!   curve and sRGB encoding, as the PNG preview shows them, unquantised): the error a
//!   viewer sees, which a few very bright HDR pixels cannot dominate;
//! - FLIP mean of the LDR-FLIP map of the tone-mapped images ([`super::tonemap`]).
//!
//! With an [`EdgeMask`] ([`Comparison::split`]) the per-pixel errors are also
//! summarised separately over edge and interior pixels.

use super::regions::EdgeMask;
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
    /// RMSE of the tone-mapped display values (see the module docs).
    pub tonemapped_rmse: f64,
    /// Mean LDR-FLIP error in [0, 1].
    pub flip_mean: f64,
    /// Largest absolute difference of any colour sample.
    pub max_abs_error: f64,
    /// RMSE of the alpha channel, when both images have one.
    pub alpha_rmse: Option<f64>,
    /// NaN or infinite samples (in either image) that were read as 0.
    pub nonfinite_samples: usize,
    /// The same errors over edge and interior pixels, when a mask was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regions: Option<RegionSplit>,
}

/// Errors over one region of the image.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RegionMetrics {
    /// Pixels in the region.
    pub pixels: usize,
    /// RMSE of the linear values over the region.
    pub rmse: f64,
    /// RMSE of the tone-mapped values over the region.
    pub tonemapped_rmse: f64,
    /// Mean FLIP over the region.
    pub flip_mean: f64,
}

/// Errors split by an [`EdgeMask`].
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RegionSplit {
    /// Over edge pixels.
    pub edge: RegionMetrics,
    /// Over all other pixels.
    pub interior: RegionMetrics,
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
    /// Per-pixel mean squared tone-mapped colour error, row-major.
    pub tonemapped_sq_map: Vec<f64>,
}

impl Comparison {
    /// The errors over `mask`'s edge and interior pixels.
    pub fn split(&self, mask: &EdgeMask) -> Result<RegionSplit, MetricsError> {
        let m = &self.metrics;
        if mask.width != m.width || mask.height != m.height {
            return Err(MetricsError::SizeMismatch {
                a: m.reference.clone(),
                aw: m.width,
                ah: m.height,
                b: "the edge mask".into(),
                bw: mask.width,
                bh: mask.height,
            });
        }
        let region = |want: bool| {
            let mut r =
                RegionMetrics { pixels: 0, rmse: 0.0, tonemapped_rmse: 0.0, flip_mean: 0.0 };
            for (i, &e) in mask.edge.iter().enumerate() {
                if e == want {
                    r.pixels += 1;
                    r.rmse += f64::from(self.abs_map[i]).powi(2);
                    r.tonemapped_rmse += self.tonemapped_sq_map[i];
                    r.flip_mean += f64::from(self.flip_map[i]);
                }
            }
            let n = r.pixels.max(1) as f64;
            r.rmse = (r.rmse / n).sqrt();
            r.tonemapped_rmse = (r.tonemapped_rmse / n).sqrt();
            r.flip_mean /= n;
            r
        };
        Ok(RegionSplit { edge: region(true), interior: region(false) })
    }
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
    let mut tonemapped_sq_map = Vec::with_capacity(reference.pixels.len());
    let mut sum_tm = 0.0f64;
    for (r, t) in reference.pixels.iter().zip(&test.pixels) {
        let (rd, td) =
            (tonemap::display_rgb(r, options.exposure), tonemap::display_rgb(t, options.exposure));
        let tm_sq = (0..3).map(|c| f64::from(td[c] - rd[c]).powi(2)).sum::<f64>() / 3.0;
        sum_tm += tm_sq;
        tonemapped_sq_map.push(tm_sq);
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
        tonemapped_rmse: (sum_tm / reference.pixels.len() as f64).sqrt(),
        flip_mean,
        max_abs_error: max_abs,
        alpha_rmse: (reference.has_alpha && test.has_alpha)
            .then(|| (sum_alpha / reference.pixels.len() as f64).sqrt()),
        nonfinite_samples: reference.nonfinite_samples + test.nonfinite_samples,
        regions: None,
    };
    Ok(Comparison { metrics, flip_map, abs_map, tonemapped_sq_map })
}
