//! `KHR_materials_pbrSpecularGlossiness` converted to metallic-roughness, as the
//! Khronos sample "convert-between-workflows" (linked from the extension's README)
//! does it: metalness solved from the perceived brightness of diffuse and specular,
//! base colour blended from the diffuse and specular estimates by `metallic^2`,
//! roughness `1 - glossiness`. Done per shading point on the filtered texture values.

use glam::Vec3;

/// F0 of a dielectric in the metallic-roughness model.
const DIELECTRIC_SPECULAR: f32 = 0.04;
const EPSILON: f32 = 1e-6;

/// Perceived brightness `sqrt(0.299 r^2 + 0.587 g^2 + 0.114 b^2)`.
fn perceived_brightness(c: Vec3) -> f32 {
    (0.299 * c.x * c.x + 0.587 * c.y * c.y + 0.114 * c.z * c.z).sqrt()
}

/// The metalness whose dielectric/metal mix reproduces `diffuse` and `specular`
/// brightness: the positive root of `a m^2 + b m + c = 0`.
fn solve_metallic(diffuse: f32, specular: f32, one_minus_specular_strength: f32) -> f32 {
    if specular < DIELECTRIC_SPECULAR {
        return 0.0;
    }
    let a = DIELECTRIC_SPECULAR;
    let b = diffuse * one_minus_specular_strength / (1.0 - DIELECTRIC_SPECULAR) + specular
        - 2.0 * DIELECTRIC_SPECULAR;
    let c = DIELECTRIC_SPECULAR - specular;
    let d = (b * b - 4.0 * a * c).max(0.0);
    ((-b + d.sqrt()) / (2.0 * a)).clamp(0.0, 1.0)
}

/// `(base colour, metallic, roughness)` for linear `diffuse` and `specular` colours
/// and `glossiness`.
pub fn to_metallic_roughness(diffuse: Vec3, specular: Vec3, glossiness: f32) -> (Vec3, f32, f32) {
    let one_minus = 1.0 - specular.max_element();
    let metallic =
        solve_metallic(perceived_brightness(diffuse), perceived_brightness(specular), one_minus);
    let from_diffuse =
        diffuse * (one_minus / (1.0 - DIELECTRIC_SPECULAR) / (1.0 - metallic).max(EPSILON));
    let from_specular =
        (specular - Vec3::splat(DIELECTRIC_SPECULAR * (1.0 - metallic))) / metallic.max(EPSILON);
    let base = from_diffuse.lerp(from_specular, metallic * metallic).clamp(Vec3::ZERO, Vec3::ONE);
    (base, metallic, (1.0 - glossiness).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plain_dielectric_stays_a_dielectric() {
        // specular 0.04 is exactly the metallic-roughness dielectric: metallic 0 and
        // base colour diffuse * 0.96 / 0.96.
        let (base, m, r) =
            to_metallic_roughness(Vec3::new(0.5, 0.25, 0.1), Vec3::splat(0.04), 0.75);
        assert!(m.abs() < 1e-6, "{m}");
        assert!((base - Vec3::new(0.5, 0.25, 0.1)).abs().max_element() < 1e-6, "{base}");
        assert!((r - 0.25).abs() < 1e-7);
    }

    #[test]
    fn a_black_diffuse_bright_specular_is_a_metal_of_that_colour() {
        // diffuse 0, specular s: b = s - 0.08, c = 0.04 - s, root m = 1 exactly
        // (0.04 + s - 0.08 + 0.04 - s = 0), base = specular.
        let gold = Vec3::new(1.0, 0.77, 0.33);
        let (base, m, _) = to_metallic_roughness(Vec3::ZERO, gold, 1.0);
        assert!((m - 1.0).abs() < 1e-5, "{m}");
        assert!((base - gold).abs().max_element() < 1e-4, "{base}");
    }

    #[test]
    fn below_dielectric_specular_is_not_metal() {
        let (_, m, _) = to_metallic_roughness(Vec3::ONE, Vec3::splat(0.01), 0.0);
        assert_eq!(m, 0.0);
    }
}
