//! The glTF metallic-roughness BRDF (glTF 2.0 specification, appendix B).
//!
//! `f = f_diffuse + f_specular` with
//! - `c_diff = lerp(baseColor, black, metallic)`, `F0 = lerp(0.04, baseColor, metallic)`,
//!   `alpha = roughness^2` (B.2, B.3.5),
//! - Schlick Fresnel `F = F0 + (1 - F0) (1 - |V.H|)^5` (B.3.3),
//! - `f_diffuse = (1 - F) c_diff / pi` (B.3.5, the fresnel_mix of the metal/dielectric
//!   blend folded into one expression),
//! - `f_specular = F D V` with the Trowbridge-Reitz (GGX) distribution
//!   `D = alpha^2 / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2)` and the height-correlated Smith
//!   joint visibility `V = 1 / ((|N.L| + sqrt(alpha^2 + (1 - alpha^2)(N.L)^2))
//!   (|N.V| + sqrt(alpha^2 + (1 - alpha^2)(N.V)^2)))` (B.3.2), which already contains
//!   the `1 / (4 |N.L| |N.V|)` of the microfacet model.
//!
//! The specification's `fresnel_mix` weights the diffuse part by `1 - F(V.H)`, which is
//! not energy-conserving: a white rough dielectric (roughness 0.5) reflects 1.054 of the
//! light at 75 degrees from the normal and 1.116 at grazing angles, because light the
//! specular lobe reflects is reflected by the diffuse part too. Here the diffuse part is
//! further scaled by `k(N.V) = min(1, (1 - E_spec(N.V)) / D(N.V))`, with `E_spec` the
//! specular lobe's directional albedo and `D` that of `(1 - F) / pi` (both tabulated by
//! [`super::albedo`]): the base then reflects `E_spec + c_diff min(D, 1 - E_spec) <= 1`
//! (the albedo scaling of Kelemen and Szirmay-Kalos 2001, "A microfacet based coupled
//! specular-matte BRDF model with importance sampling", which KHR_materials_sheen uses
//! for its layer). `k = 1` wherever the specification's BRDF conserves energy (for
//! roughness 0.5, from normal incidence to about 50 degrees), so there it is exactly the
//! specification's.
//!
//! The sheen and clear-coat layers of `KHR_materials_sheen` / `_clearcoat` ride on the
//! same value ([`super::layers`] composes them); without them it is exactly this BRDF.

use super::albedo::specular_terms;
use super::clearcoat::ClearcoatLobe;
use super::sheen::SheenLobe;
use super::transmission::TransmissionLobe;
use glam::Vec3;
use std::f32::consts::PI;

/// Smallest `alpha` used: a perfect mirror lit by a punctual light would need a delta
/// distribution, so roughness 0 is evaluated as this (finite) very sharp lobe.
pub(crate) const MIN_ALPHA: f32 = 1e-3;

/// The BRDF of one shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetalRoughBrdf {
    /// Diffuse colour `c_diff`.
    pub c_diff: Vec3,
    /// Specular reflectance at normal incidence `F0`.
    pub f0: Vec3,
    /// Specular reflectance at grazing incidence `F90` (1 except under
    /// `KHR_materials_specular`, whose strength scales the dielectric Fresnel term).
    pub f90: Vec3,
    /// Perceptual roughness (clamped to `[0, 1]`).
    pub roughness: f32,
    /// `alpha = roughness^2`, at least `MIN_ALPHA`.
    pub alpha: f32,
    /// Whether the specular lobe exists: false only for [`MetalRoughBrdf::lambertian`].
    pub specular: bool,
    /// `KHR_materials_sheen` layer over the base, if any.
    pub sheen: Option<SheenLobe>,
    /// `KHR_materials_clearcoat` layer over everything, if any.
    pub clearcoat: Option<ClearcoatLobe>,
    /// `KHR_materials_transmission` lobe of the base ([`super::transmission`]), if any
    /// (its diffuse share is then already taken out of `c_diff`).
    pub transmission: Option<TransmissionLobe>,
}

impl MetalRoughBrdf {
    /// The BRDF for a linear base colour, metalness and perceptual roughness.
    pub fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        let metallic = clamp01(metallic);
        let roughness = clamp01(roughness);
        let base = base_color.max(Vec3::ZERO);
        Self {
            c_diff: base.lerp(Vec3::ZERO, metallic),
            f0: Vec3::splat(0.04).lerp(base, metallic),
            f90: Vec3::ONE,
            roughness,
            alpha: (roughness * roughness).max(MIN_ALPHA),
            specular: true,
            sheen: None,
            clearcoat: None,
            transmission: None,
        }
    }

    /// A pure Lambertian reflector `f = albedo / pi` (no specular lobe, no Fresnel):
    /// not a glTF material, the reference case of the white furnace test.
    pub fn lambertian(albedo: Vec3) -> Self {
        Self {
            c_diff: albedo.max(Vec3::ZERO),
            f0: Vec3::ZERO,
            f90: Vec3::ONE,
            roughness: 1.0,
            alpha: 1.0,
            specular: false,
            sheen: None,
            clearcoat: None,
            transmission: None,
        }
    }

    /// The base layer's `f(l, v)` (appendix B) for unit normal `n`, unit direction to
    /// the viewer `v` and to the light `l` (zero when either is below the surface);
    /// [`MetalRoughBrdf::eval`] adds the layers.
    pub fn eval_base(&self, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
        let n_l = n.dot(l);
        let n_v = n.dot(v);
        if n_l <= 0.0 || n_v <= 0.0 {
            return Vec3::ZERO;
        }
        if !self.specular {
            return self.c_diff / PI;
        }
        let h = (l + v).normalize_or_zero();
        if h == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let n_h = n.dot(h).max(0.0);
        let f = self.schlick(v.dot(h).abs());
        let diffuse = (Vec3::ONE - f) * self.c_diff * self.diffuse_energy(n_v);
        diffuse / PI + f * ggx_dv(self.alpha, n_h, n_l, n_v)
    }

    /// The specular lobe's directional albedo `E_spec` and that of the
    /// specification's diffuse weight `(1 - F) / pi`, `D`, at view cosine `n_v`.
    fn lobe_albedos(&self, n_v: f32) -> (Vec3, Vec3) {
        let [a, b, d0, d1] = specular_terms(n_v, self.roughness);
        (self.f0 * a + self.f90 * b, Vec3::ONE - self.f0 * d0 - self.f90 * d1)
    }

    /// The diffuse part's energy scale `k(N.V) = min(1, (1 - E_spec) / D)` per channel
    /// (module documentation): 1 without a specular lobe or a diffuse colour.
    pub fn diffuse_energy(&self, n_v: f32) -> Vec3 {
        if !self.specular || self.c_diff == Vec3::ZERO {
            return Vec3::ONE;
        }
        let (e_spec, d) = self.lobe_albedos(n_v);
        let keep = (Vec3::ONE - e_spec).max(Vec3::ZERO);
        Vec3::select(d.cmpgt(keep), keep / d, Vec3::ONE)
    }

    /// Directional albedo under uniform white light, `E_spec + c_diff min(D, 1 -
    /// E_spec)`, from the tabulated quadrature of this very BRDF. The base layer only;
    /// [`MetalRoughBrdf::ambient`] adds the layers for the constant-sky ambient term.
    pub fn ambient_albedo(&self, n_dot_v: f32) -> Vec3 {
        if !self.specular {
            return self.c_diff;
        }
        let (e_spec, d) = self.lobe_albedos(n_dot_v);
        e_spec + self.c_diff * d.min((Vec3::ONE - e_spec).max(Vec3::ZERO))
    }
}

/// `D V` of the specification's specular lobe (B.3.2): the GGX distribution times the
/// height-correlated Smith visibility, for `alpha` and the cosines `N.H`, `N.L`, `N.V`.
pub(crate) fn ggx_dv(alpha: f32, n_h: f32, n_l: f32, n_v: f32) -> f32 {
    let a2 = alpha * alpha;
    let d_den = n_h * n_h * (a2 - 1.0) + 1.0;
    let d = a2 / (PI * d_den * d_den);
    d * smith_visibility(alpha, n_l, n_v)
}

/// The height-correlated Smith joint visibility `V` of the specular lobe (B.3.2), which
/// contains the microfacet model's `1 / (4 |N.L| |N.V|)`.
pub(crate) fn smith_visibility(alpha: f32, n_l: f32, n_v: f32) -> f32 {
    let a2 = alpha * alpha;
    1.0 / ((n_l + (a2 + (1.0 - a2) * n_l * n_l).sqrt())
        * (n_v + (a2 + (1.0 - a2) * n_v * n_v).sqrt()))
}

fn clamp01(x: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rough_dielectric_is_nearly_lambertian() {
        let b = MetalRoughBrdf::new(Vec3::splat(0.5), 0.0, 1.0);
        let n = Vec3::Z;
        let f = b.eval(n, Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        // Diffuse part (1-F) 0.5/pi ~ 0.153 plus a small broad specular.
        assert!(f.x > 0.15 && f.x < 0.18, "{f}");
    }

    #[test]
    fn white_furnace_energy_is_at_most_one() {
        // Integrate f cos over the hemisphere for a rough white metal: <= 1.
        let b = MetalRoughBrdf::new(Vec3::ONE, 1.0, 0.5);
        let v = Vec3::new(0.5, 0.0, 0.866).normalize();
        let e =
            crate::shading::hemisphere_integral(256, |l| f64::from(b.eval(Vec3::Z, v, l).x * l.z))
                as f32;
        assert!(e > 0.8 && e <= 1.0, "{e}");
        // The tabulated albedo is the same integral.
        let table = b.ambient_albedo(v.z).x;
        assert!((table - e).abs() < 0.01, "{table} vs {e}");
    }

    #[test]
    fn white_dielectric_never_reflects_more_than_it_receives() {
        // The specification's fresnel_mix alone reaches 1.05-1.12 at these angles
        // (roughness 0.5); the albedo-scaled diffuse part keeps every angle <= 1, and
        // near normal incidence, where the specification conserves energy, the BRDF is
        // the specification's. (Lobes broad enough for the midpoint quadrature at
        // grazing angles; sharper ones are covered by the table's own tests.)
        for r in [0.5f32, 0.75, 1.0] {
            let b = MetalRoughBrdf::new(Vec3::ONE, 0.0, r);
            for deg in [0.0f32, 30.0, 60.0, 75.0, 85.0, 89.0] {
                let (s, c) = deg.to_radians().sin_cos();
                let v = Vec3::new(s, 0.0, c);
                let e = crate::shading::hemisphere_integral(192, |l| {
                    f64::from(b.eval(Vec3::Z, v, l).x * l.z)
                });
                assert!(e <= 1.0 + 4e-3, "roughness {r}, {deg} deg: {e}");
                if deg <= 30.0 {
                    assert_eq!(b.diffuse_energy(c), Vec3::ONE, "{r} {deg}");
                }
                let table = f64::from(b.ambient_albedo(c).x);
                assert!((table - e).abs() < 0.02, "roughness {r}, {deg} deg: {table} vs {e}");
            }
        }
    }

    #[test]
    fn below_horizon_is_black_and_mirror_is_finite() {
        let b = MetalRoughBrdf::new(Vec3::ONE, 1.0, 0.0);
        assert_eq!(b.eval(Vec3::Z, Vec3::Z, -Vec3::Z), Vec3::ZERO);
        assert!(b.eval(Vec3::Z, Vec3::Z, Vec3::Z).is_finite());
    }
}
