//! FLIP error maps through NVIDIA's reference implementation (the `nv-flip` crate).

use super::MetricsError;

/// The viewing condition FLIP assumes by default: a 0.7 m wide 4K monitor seen from
/// 0.7 m, about 67 pixels per degree (Andersson et al. 2020, the FLIP paper).
pub const DEFAULT_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// Per-pixel LDR-FLIP error in [0, 1] of `test` against `reference`, both tightly
/// packed sRGB8 images of `width x height`.
pub fn flip_map(
    reference: &[u8],
    test: &[u8],
    width: usize,
    height: usize,
    pixels_per_degree: f32,
) -> Result<Vec<f32>, MetricsError> {
    let n = width * height * 3;
    let (w, h) = match (u32::try_from(width), u32::try_from(height)) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 && reference.len() == n && test.len() == n => (w, h),
        _ => {
            return Err(MetricsError::Empty(format!(
                "FLIP input of {width}x{height} ({} and {} bytes)",
                reference.len(),
                test.len()
            )))
        }
    };
    let reference = nv_flip::FlipImageRgb8::with_data(w, h, reference);
    let test = nv_flip::FlipImageRgb8::with_data(w, h, test);
    Ok(nv_flip::flip(reference, test, pixels_per_degree).to_vec())
}
