//! The layered BRDF of a shading point: the glTF base (appendix B, with
//! `KHR_materials_ior` / `_specular`), under `KHR_materials_sheen`, under
//! `KHR_materials_clearcoat` — the order both extensions prescribe ("If clearcoat is
//! active at the same time, clearcoat is layered on top of sheen").
//!
//! `f = mix(f_sheen + f_base * s, f_coat (Nc.L / N.L), clearcoat * clearcoat_fresnel)`
//! above the surface; below it (`KHR_materials_transmission`) the base's BTDF scaled
//! by what the layers let through.
//! with `s` the sheen's albedo scaling ([`super::sheen`]) and the coat's terms from
//! [`super::clearcoat`]. Its importance sampling and density are in
//! [`super::bsdf_sample`]; both read the same lobes, so eval, sampling and pdf agree.

use super::albedo::specular_terms;
use super::brdf::MetalRoughBrdf;
use super::clearcoat::ClearcoatLobe;
use super::material::SurfaceParams;
use super::sheen::SheenLobe;
use glam::Vec3;

impl MetalRoughBrdf {
    /// The BRDF of a shading point with every layer its material has; `coat_normal` is
    /// the unit clear-coat normal `Nc` on the viewer's side (unused without a coat).
    pub fn for_point(p: &SurfaceParams, coat_normal: Vec3) -> Self {
        Self::for_surface(p).with_layers(p, coat_normal)
    }

    /// This base with the sheen and clear-coat layers of `p` on top.
    pub fn with_layers(mut self, p: &SurfaceParams, coat_normal: Vec3) -> Self {
        self.sheen = SheenLobe::new(p.sheen_color, p.sheen_roughness);
        self.clearcoat = ClearcoatLobe::new(p.clearcoat, p.clearcoat_roughness, coat_normal);
        self
    }

    /// `f(l, v)` for unit shading normal `n`, unit direction to the viewer `v` and to
    /// the light `l`: zero when either is below the surface. Callers multiply by
    /// `N.L`; the coat's own cosine `Nc.L` is folded in (module docs).
    pub fn eval(&self, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
        if self.transmission.is_some() && n.dot(l) < 0.0 {
            return self.eval_transmitted(n, v, l);
        }
        let mut f = self.eval_base(n, v, l);
        if self.sheen.is_none() && self.clearcoat.is_none() {
            return f;
        }
        let (n_v, n_l) = (n.dot(v), n.dot(l));
        if n_v <= 0.0 || n_l <= 0.0 {
            return Vec3::ZERO;
        }
        if let Some(s) = &self.sheen {
            let n_h = n.dot((v + l).normalize_or_zero()).max(0.0);
            f = f * s.base_scaling(n_v, n_l) + s.eval(n_v, n_l, n_h);
        }
        if let Some(c) = &self.clearcoat {
            let w = c.blend(v);
            let coat = c.eval(v, l) * (c.normal.dot(l).max(0.0) / n_l);
            f = f * (1.0 - w) + Vec3::splat(w * coat);
        }
        f
    }

    /// The BTDF below the surface under the layers: the transmitted light crosses
    /// the sheen and the coat, which pass the share they do not reflect — the sheen's
    /// view-dependent albedo scaling `1 - max3(sheenColor) E(N.V)` and the coat's
    /// `1 - clearcoat * clearcoat_fresnel(V.Nc)` (the same factors that scale the base's
    /// reflection and emission under them).
    fn eval_transmitted(&self, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
        self.eval_transmission(n, v, l) * self.layers_pass(n, v)
    }

    /// The share of transmitted light the sheen and coat let through towards `v`.
    pub(crate) fn layers_pass(&self, n: Vec3, v: Vec3) -> f32 {
        let mut k = 1.0;
        if let Some(s) = &self.sheen {
            k *= s.view_scaling(n.dot(v));
        }
        if let Some(c) = &self.clearcoat {
            k *= 1.0 - c.blend(v);
        }
        k
    }

    /// Directional albedo under uniform white light, layers included, for the
    /// constant-sky ambient term: the base's [`MetalRoughBrdf::ambient_albedo`] scaled
    /// by the sheen's `1 - max3(sheenColor) E(N.V)` (the simplified form the sheen
    /// extension gives for indirect light) plus the sheen's albedo, then mixed with the
    /// coat's tabulated albedo (`F0 = F90 = 1`: the coat's Fresnel is the mix weight)
    /// by `clearcoat * clearcoat_fresnel`.
    pub fn ambient(&self, n: Vec3, v: Vec3) -> Vec3 {
        let n_v = n.dot(v);
        let mut e = self.ambient_albedo(n_v);
        if let Some(s) = &self.sheen {
            e = e * s.view_scaling(n_v) + s.albedo(n_v);
        }
        if let Some(c) = &self.clearcoat {
            let w = c.blend(v);
            let [a, b, _, _] = specular_terms(c.normal.dot(v), c.roughness);
            e = e * (1.0 - w) + Vec3::splat(w * (a + b));
        }
        e
    }
}

/// `coated_emission = emission (1 - clearcoat * clearcoat_fresnel)`
/// (KHR_materials_clearcoat, "Emission": the coat lies above the emission): the emitted
/// radiance of `p` seen from unit direction `v`, with `coat_normal` its coat's normal.
pub fn coated_emission(p: &SurfaceParams, coat_normal: Vec3, v: Vec3) -> Vec3 {
    match ClearcoatLobe::new(p.clearcoat, p.clearcoat_roughness, coat_normal) {
        Some(c) => p.emissive * (1.0 - c.blend(v)),
        None => p.emissive,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    fn params() -> SurfaceParams {
        SurfaceParams::test_surface(Vec4::new(0.5, 0.02, 0.01, 1.0), 0.0, 0.44)
    }

    #[test]
    fn the_coat_darkens_emission_by_its_fresnel() {
        let p = SurfaceParams { emissive: Vec3::new(2.0, 1.0, 0.0), clearcoat: 0.5, ..params() };
        // Head-on: 1 - 0.5 x 0.04; at grazing: 1 - 0.5 x 1.
        let head_on = coated_emission(&p, Vec3::Z, Vec3::Z);
        assert!((head_on - p.emissive * 0.98).abs().max_element() < 1e-6, "{head_on}");
        let grazing = coated_emission(&p, Vec3::Z, Vec3::X);
        assert!((grazing - p.emissive * 0.5).abs().max_element() < 1e-6, "{grazing}");
        assert_eq!(
            coated_emission(&SurfaceParams { emissive: p.emissive, ..params() }, Vec3::Z, Vec3::X),
            p.emissive
        );
    }

    #[test]
    fn without_layers_it_is_the_base_brdf() {
        let b = MetalRoughBrdf::for_point(&params(), Vec3::Z);
        assert!(b.sheen.is_none() && b.clearcoat.is_none());
        let (v, l) = (Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.3, 0.2, 0.9).normalize());
        assert_eq!(b.eval(Vec3::Z, v, l), b.eval_base(Vec3::Z, v, l));
        assert_eq!(b.ambient(Vec3::Z, v), b.ambient_albedo(0.8));
    }

    #[test]
    fn a_full_coat_adds_four_percent_of_its_lobe_head_on() {
        // Spec: f = f_base (1 - 0.04) + 0.04 f_coat at V = Nc (clearcoat 1, ior 1.5).
        let p = SurfaceParams { clearcoat: 1.0, clearcoat_roughness: 0.03, ..params() };
        let coated = MetalRoughBrdf::for_point(&p, Vec3::Z);
        let base = MetalRoughBrdf::for_point(&params(), Vec3::Z);
        let v = Vec3::Z;
        for l in [Vec3::Z, Vec3::new(0.5, 0.0, 0.866).normalize()] {
            let coat = coated.clearcoat.unwrap().eval(v, l);
            let want = base.eval(Vec3::Z, v, l) * 0.96 + Vec3::splat(0.04 * coat);
            let got = coated.eval(Vec3::Z, v, l);
            assert!((got - want).abs().max_element() <= 1e-5 * want.max_element(), "{got} {want}");
        }
        // Mirror direction: the sharp coat dominates the base's broad highlight.
        assert!(coated.eval(Vec3::Z, v, v).x > 10.0 * base.eval(Vec3::Z, v, v).x);
        // Ambient: base albedo x 0.96 + 0.04 x the coat's albedo (<= 1).
        let amb = coated.ambient(Vec3::Z, v);
        let base_amb = base.ambient(Vec3::Z, v);
        assert!((amb - base_amb * 0.96).min_element() > 0.0);
        assert!((amb - base_amb * 0.96).max_element() <= 0.04 + 1e-6);
    }

    /// `integral of f (N.L)` over the hemisphere for view cosine `n_v` (midpoint rule).
    fn albedo(b: &MetalRoughBrdf, n_v: f32) -> f64 {
        let v = Vec3::new((1.0 - n_v * n_v).sqrt(), 0.0, n_v);
        crate::shading::hemisphere_integral(160, |l| f64::from(b.eval(Vec3::Z, v, l).x * l.z))
    }

    #[test]
    fn layers_add_no_energy_to_a_white_furnace() {
        // A white rough dielectric, then with a white sheen, then also a full coat:
        // each layering step is albedo-scaled or a convex mix, so the integral of
        // f (N.L) stays at most the larger of 1 and what the base alone reflects (the
        // glTF base itself is not exactly energy conserving: its diffuse is weighted by
        // 1 - F(V.H), not by 1 - E_spec).
        let white = SurfaceParams { base_color: Vec4::ONE, roughness: 0.5, ..params() };
        let sheen = SurfaceParams { sheen_color: Vec3::ONE, sheen_roughness: 0.5, ..white };
        let coat = SurfaceParams { clearcoat: 1.0, clearcoat_roughness: 0.2, ..sheen };
        for n_v in [0.3f32, 0.7, 1.0] {
            let e: Vec<f64> = [white, sheen, coat]
                .iter()
                .map(|p| albedo(&MetalRoughBrdf::for_point(p, Vec3::Z), n_v))
                .collect();
            eprintln!("white furnace n.v {n_v}: base, +sheen, +coat = {e:?}");
            let bound = e[0].max(1.0) + 2e-3;
            assert!(e[1] <= bound && e[2] <= bound && e[2] > 0.8, "n.v {n_v}: {e:?}");
        }
    }
}
