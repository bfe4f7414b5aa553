//! Sample generation and combination for Monte Carlo integration.
//!
//! [`sobol`] gives each pixel its own Owen-scrambled Sobol' sequence (deterministic
//! for a seed and the pixel's coordinates, so tiles, thread counts and crops cannot
//! change a pixel); [`power_heuristic`] weights multiple importance sampling.

pub mod sobol;

pub use sobol::PixelSampler;

/// Veach's power heuristic with exponent 2 (Veach 1997, section 9.2.4): the weight of
/// a sample drawn from strategy `f` (density `pdf_f`, `nf` samples) when strategy `g`
/// (density `pdf_g`, `ng` samples) could have drawn it too. Weights of all
/// strategies sum to one; 0 when both densities are 0.
pub fn power_heuristic(nf: f32, pdf_f: f32, ng: f32, pdf_g: f32) -> f32 {
    let f = nf * pdf_f;
    let g = ng * pdf_g;
    if f.is_infinite() {
        return 1.0;
    }
    let (f2, g2) = (f * f, g * g);
    if f2 + g2 <= 0.0 || !(f2 + g2).is_finite() {
        return if f > g { 1.0 } else { 0.0 };
    }
    f2 / (f2 + g2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_heuristic_weights_sum_to_one() {
        for (a, b) in [(1.0, 3.0), (0.5, 0.5), (7.0, 0.0), (1e-20, 1e-22)] {
            let s = power_heuristic(1.0, a, 1.0, b) + power_heuristic(1.0, b, 1.0, a);
            assert!((s - 1.0).abs() < 1e-6, "{a} {b}: {s}");
        }
        assert_eq!(power_heuristic(1.0, 1.0, 1.0, 3.0), 0.1);
        assert_eq!(power_heuristic(1.0, 0.0, 1.0, 0.0), 0.0);
        assert_eq!(power_heuristic(1.0, f32::INFINITY, 1.0, 2.0), 1.0);
    }
}
