//! Importance sampling of the glTF metallic-roughness BRDF ([`MetalRoughBrdf`]).
//!
//! The BRDF is a diffuse lobe plus a GGX specular lobe. A direction is drawn from a
//! mixture: with probability `p_spec` the specular lobe by visible-normal sampling
//! (Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4),
//! listing 1: the half-vector `h` has density `D_v(h) = G1(v) max(0, v.h) D(h) / (n.v)`,
//! so the reflected `l = reflect(-v, h)` has `pdf = D_v(h) / (4 v.h) = G1(v) D(h) / (4 n.v)`),
//! otherwise the diffuse lobe by cosine-weighted hemisphere sampling (`pdf = n.l / pi`).
//! `p_spec` follows the two lobes' expected weights at normal `n` and view `v`:
//! `Y(F(n.v)) / (Y(F(n.v)) + Y(c_diff (1 - F(n.v))))` (Y: luminance), clamped to
//! `[0.1, 0.9]` when both lobes exist so neither is starved. The returned pdf is always
//! the full mixture density, so MIS against light sampling sees the true density;
//! the weight is `f(l, v) (n.l) / pdf` with the full BRDF.
//!
//! `G1(v) = 2 n.v / (n.v + sqrt(alpha^2 + (1 - alpha^2) (n.v)^2))` is Smith's masking for
//! GGX, the separable factor that matches the specification's height-correlated
//! visibility.
//!
//! Layers ([`super::layers`]): a `KHR_materials_clearcoat` coat is a third lobe, drawn
//! by the same visible-normal sampling about its own normal `Nc` with probability
//! `p_coat = w / (w + (1 - w) (Y(F) + Y(c_diff (1 - F))))`, `w = clearcoat *
//! clearcoat_fresnel(V.Nc)` (clamped to `[0.1, 0.9]`); the base lobes share the rest as
//! before. A `KHR_materials_sheen` layer is broad (its lobe spans the hemisphere), so it
//! is drawn by the cosine lobe, whose expected weight gains the sheen's albedo. Without
//! layers the mixture is exactly the base's.
//!
//! Transmission ([`super::transmission`]): the base's share first picks the
//! transmission lobe with probability `p_t = T / (T + Y(F) + Y(c_diff (1 - F)))`,
//! `T = Y(tint (1 - F(n.v)))` (clamped to `[0.1, 0.9]`, so it is drawn even where the
//! macro normal reflects totally), then specular or diffuse as above. Its density lives below the surface
//! (`n.l < 0`), the others' above, so `pdf(l)` is `(1 - p_c) p_t pdf_t(l)` below and the
//! reflection mixture times `1 - p_t` above. A refracting boundary (with
//! `KHR_materials_volume`) instead draws its reflection and refraction together: with
//! probability `p_g = (Y(F) + T) / (Y(F) + T + Y(c_diff (1 - F)))` one visible normal
//! `h`, then reflection with the odds `Y(F(v.h)) / (Y(F(v.h)) + Y(tint (1 - F(v.h))))`
//! of that microfacet, else refraction (`MetalRoughBrdf::sample_interface`); a lobe
//! probability fixed before `h` is known would weigh rare refractions past the macro
//! normal's critical angle up to tenfold. Materials without transmission skip all of
//! it.

use super::brdf::MetalRoughBrdf;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Luminance weights (Rec. 709).
const Y: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

/// One drawn direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// Unit direction towards the incoming light (away from the surface).
    pub l: Vec3,
    /// `f(l, v) (n.l) / pdf`.
    pub weight: Vec3,
    /// Mixture density of `l` per steradian.
    pub pdf: f32,
}

/// An orthonormal basis `(t, b, n)` around unit `n` (Duff et al. 2017, "Building an
/// Orthonormal Basis, Revisited", JCGT 6(1)).
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Smith's GGX masking `G1` for `cos = n.w`.
pub(crate) fn g1(alpha: f32, cos: f32) -> f32 {
    let a2 = alpha * alpha;
    2.0 * cos / (cos + (a2 + (1.0 - a2) * cos * cos).sqrt())
}

/// GGX distribution `D(h)` for `cos = n.h`.
pub(crate) fn ggx_d(alpha: f32, cos: f32) -> f32 {
    let a2 = alpha * alpha;
    let d = cos * cos * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Heitz 2018, listing 1 (isotropic): a visible normal for local view `v` (z up).
pub(crate) fn sample_vndf(v: Vec3, alpha: f32, r: Vec2) -> Vec3 {
    let vh = Vec3::new(alpha * v.x, alpha * v.y, v.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt() } else { Vec3::X };
    let t2 = vh.cross(t1);
    let rad = r.x.sqrt();
    let phi = 2.0 * PI * r.y;
    let p1 = rad * phi.cos();
    let mut p2 = rad * phi.sin();
    let s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize_or(Vec3::Z)
}

/// `pdf` of drawing `l` from the GGX visible-normal lobe of `alpha` about unit `n`.
pub(crate) fn ggx_pdf(alpha: f32, n: Vec3, v: Vec3, l: Vec3) -> f32 {
    let n_v = n.dot(v);
    let h = (v + l).normalize_or_zero();
    if n_v <= 0.0 || n.dot(l) <= 0.0 || h == Vec3::ZERO {
        return 0.0;
    }
    g1(alpha, n_v) * ggx_d(alpha, n.dot(h).max(0.0)) / (4.0 * n_v)
}

/// A visible normal (world space) of the GGX lobe of `alpha` about unit `n` for view `v`.
pub(crate) fn sample_vndf_world(alpha: f32, n: Vec3, v: Vec3, r: Vec2) -> Vec3 {
    let (t, b) = basis(n);
    let vl = Vec3::new(v.dot(t), v.dot(b), v.dot(n));
    let h = sample_vndf(vl, alpha, r);
    t * h.x + b * h.y + n * h.z
}

/// A reflection of `v` about a visible normal of the GGX lobe of `alpha` about `n`.
pub(crate) fn sample_ggx(alpha: f32, n: Vec3, v: Vec3, r: Vec2) -> Vec3 {
    let hw = sample_vndf_world(alpha, n, v, r);
    (2.0 * v.dot(hw) * hw - v).normalize_or_zero()
}

impl MetalRoughBrdf {
    /// Probability of choosing the base's specular lobe (given the base) for view
    /// cosine `n_v`.
    fn specular_probability(&self, n_v: f32) -> f32 {
        if !self.specular {
            return 0.0;
        }
        let (s, d) = self.base_weights(n_v);
        if d <= 0.0 {
            return 1.0;
        }
        if s <= 0.0 {
            return 0.0;
        }
        (s / (s + d)).clamp(0.1, 0.9)
    }

    /// Expected luminance weights of the base's specular and broad (diffuse + sheen)
    /// lobes at view cosine `n_v`.
    fn base_weights(&self, n_v: f32) -> (f32, f32) {
        let f = self.f0 + (self.f90 - self.f0) * (1.0 - n_v.clamp(0.0, 1.0)).powi(5);
        let (mut s, mut d) = (f.dot(Y), ((Vec3::ONE - f) * self.c_diff).dot(Y));
        if !self.specular {
            s = 0.0;
        }
        if let Some(sh) = &self.sheen {
            let k = sh.view_scaling(n_v);
            (s, d) = (s * k, d * k + sh.albedo(n_v).dot(Y));
        }
        (s, d)
    }

    /// The transmission lobe's expected luminance weight at view cosine `n_v`, under
    /// the sheen's albedo scaling.
    fn scaled_transmission_weight(&self, n_v: f32) -> f32 {
        let w = self.transmission_weight(n_v, Y);
        match &self.sheen {
            Some(sh) if w > 0.0 => w * sh.view_scaling(n_v),
            _ => w,
        }
    }

    /// Probability of choosing the transmission lobe (given the base) for view cosine
    /// `n_v`: its share of the base's expected weight, clamped to `[0.1, 0.9]` when
    /// the reflection lobes carry weight too (1 when they carry none).
    fn transmission_probability(&self, n_v: f32) -> f32 {
        if self.transmission.is_none() {
            return 0.0;
        }
        let tr = self.scaled_transmission_weight(n_v);
        let (s, d) = self.base_weights(n_v);
        if s + d <= 0.0 {
            return 1.0;
        }
        // Never 0 while the lobe exists: past the critical angle of the macro normal
        // (T = 0) tilted microfacets still refract.
        (tr / (tr + s + d)).clamp(0.1, 0.9)
    }

    /// Probability of choosing the clear coat's lobe for view `v`.
    fn coat_probability(&self, v: Vec3) -> f32 {
        let Some(c) = &self.clearcoat else { return 0.0 };
        if c.normal.dot(v) <= 0.0 {
            return 0.0;
        }
        let w = c.blend(v);
        let c_v = c.normal.dot(v);
        let (s, d) = self.base_weights(c_v);
        let base = (1.0 - w) * (s + d + self.scaled_transmission_weight(c_v));
        if base <= 0.0 {
            return 1.0;
        }
        (w / (w + base)).clamp(0.1, 0.9)
    }

    /// The mixture density of drawing `l` at normal `n`, view `v`.
    pub fn pdf(&self, n: Vec3, v: Vec3, l: Vec3) -> f32 {
        let (n_v, n_l) = (n.dot(v), n.dot(l));
        if n_v <= 0.0 {
            return 0.0;
        }
        if self.refracts() {
            return self.refracting_pdf(n, v, l);
        }
        if n_l <= 0.0 {
            // Below the surface only the transmission lobe draws (the coat reflects).
            if self.transmission.is_none() || n_l == 0.0 {
                return 0.0;
            }
            let pc = self.coat_probability(v);
            let pt = self.transmission_probability(n_v);
            return (1.0 - pc) * pt * self.transmission_pdf(n, v, l);
        }
        let ps = self.specular_probability(n_v);
        let mut base = ps * ggx_pdf(self.alpha, n, v, l) + (1.0 - ps) * n_l / PI;
        if self.transmission.is_some() {
            base *= 1.0 - self.transmission_probability(n_v);
        }
        match &self.clearcoat {
            None => base,
            Some(c) => {
                let pc = self.coat_probability(v);
                pc * ggx_pdf(c.alpha, c.normal, v, l) + (1.0 - pc) * base
            }
        }
    }

    /// Probability of drawing a refracting boundary's interface (reflection and
    /// refraction together) rather than its diffuse lobe, at view cosine `n_v`.
    fn interface_probability(&self, n_v: f32) -> f32 {
        let (s, d) = self.base_weights(n_v);
        let g = s + self.scaled_transmission_weight(n_v);
        if d <= 0.0 {
            return 1.0;
        }
        if g <= 0.0 {
            return 0.0;
        }
        (g / (g + d)).clamp(0.1, 0.9)
    }

    /// [`Self::pdf`] of a refracting boundary: coat, interface, diffuse.
    fn refracting_pdf(&self, n: Vec3, v: Vec3, l: Vec3) -> f32 {
        let (n_v, n_l) = (n.dot(v), n.dot(l));
        if n_l == 0.0 {
            return 0.0;
        }
        let pg = self.interface_probability(n_v);
        let mut base = pg * self.interface_pdf(Y, n, v, l);
        if n_l > 0.0 {
            base += (1.0 - pg) * n_l / PI;
        }
        match &self.clearcoat {
            None => base,
            Some(c) => {
                let pc = self.coat_probability(v);
                let coat = if n_l > 0.0 { pc * ggx_pdf(c.alpha, c.normal, v, l) } else { 0.0 };
                coat + (1.0 - pc) * base
            }
        }
    }

    /// Draws an incoming direction for unit normal `n` and view `v` from three uniform
    /// numbers (`lobe` picks the lobe, `r` the direction in it); `None` when the draw
    /// falls on the wrong side for its lobe (a reflection below the surface, a
    /// refraction above it or totally reflected): the sample then carries no light.
    /// Each lobe thus only ever draws on its own side, which is what [`Self::pdf`]
    /// counts (reflection above, transmission below), so the estimator stays unbiased.
    pub fn sample(&self, n: Vec3, v: Vec3, lobe: f32, r: Vec2) -> Option<BsdfSample> {
        let n_v = n.dot(v);
        if n_v <= 0.0 {
            return None;
        }
        let pc = self.coat_probability(v);
        let l = match &self.clearcoat {
            Some(c) if lobe < pc => sample_ggx(c.alpha, c.normal, v, r),
            _ => {
                // The base's lobes, with `lobe` rescaled to [0, 1) past the coat's share
                // and then past the transmission's.
                let mut lobe = if pc > 0.0 { (lobe - pc) / (1.0 - pc) } else { lobe };
                if self.refracts() {
                    let pg = self.interface_probability(n_v);
                    if lobe < pg {
                        let l = self.sample_interface(Y, n, v, lobe / pg, r)?;
                        return self.weighted(n, v, l, n.dot(l).abs());
                    }
                    lobe = 1.0;
                }
                let pt = self.transmission_probability(n_v);
                if lobe < pt {
                    let l = self.sample_transmission(n, v, r)?;
                    return self.weighted(n, v, l, -n.dot(l));
                } else {
                    if pt > 0.0 {
                        lobe = (lobe - pt) / (1.0 - pt);
                    }
                    if lobe < self.specular_probability(n_v) {
                        sample_ggx(self.alpha, n, v, r)
                    } else {
                        // Cosine-weighted (Malley's method: uniform disk projected up).
                        let (t, b) = basis(n);
                        let rad = r.x.sqrt();
                        let phi = 2.0 * PI * r.y;
                        let (x, y) = (rad * phi.cos(), rad * phi.sin());
                        t * x + b * y + n * (1.0 - r.x).max(0.0).sqrt()
                    }
                }
            }
        };
        let n_l = n.dot(l);
        if n_l <= 0.0 {
            return None;
        }
        self.weighted(n, v, l, n_l)
    }

    /// The sample `l` (`abs_n_l = |n.l|`) with its mixture density and weight.
    fn weighted(&self, n: Vec3, v: Vec3, l: Vec3, abs_n_l: f32) -> Option<BsdfSample> {
        let pdf = self.pdf(n, v, l);
        if pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        let weight = self.eval(n, v, l) * (abs_n_l / pdf);
        weight.is_finite().then_some(BsdfSample { l, weight, pdf })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stratified(k: u32, n: u32) -> Vec2 {
        Vec2::new((k as f32 + 0.5) / n as f32, k.reverse_bits() as f32 / 2f32.powi(32))
    }

    /// Mean sample weight over 2^16 stratified draws (each draw's pdf checked against
    /// [`MetalRoughBrdf::pdf`]): estimates the directional albedo.
    fn sample_mean(brdf: &MetalRoughBrdf, n: Vec3, v: Vec3) -> Vec3 {
        let k = 1 << 16;
        let mut est = Vec3::ZERO;
        for s in 0..k {
            let lobe = ((s as u64 * 2_654_435_761) % k as u64) as f32 / k as f32;
            if let Some(b) = brdf.sample(n, v, lobe, stratified(s, k)) {
                assert!((b.pdf - brdf.pdf(n, v, b.l)).abs() <= 1e-3 * b.pdf);
                est += b.weight;
            }
        }
        est / k as f32
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [Vec3::Z, -Vec3::Z, Vec3::new(0.3, -0.8, 0.1).normalize()] {
            let (t, b) = basis(n);
            assert!(t.dot(b).abs() < 1e-6 && t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6);
            assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn pdf_integrates_to_one_and_vndf_is_normalised() {
        let n = Vec3::Z;
        for (rough, metal) in [(0.3, 0.0), (0.7, 1.0), (1.0, 0.0)] {
            let brdf = MetalRoughBrdf::new(Vec3::new(0.8, 0.5, 0.2), metal, rough);
            let v = Vec3::new(0.6, 0.0, 0.8);
            let m = 400;
            let mut sum = 0.0;
            for i in 0..m {
                for j in 0..4 * m {
                    let ct = (i as f32 + 0.5) / m as f32;
                    let phi = (j as f32 + 0.5) / (4 * m) as f32 * 2.0 * PI;
                    let st = (1.0 - ct * ct).sqrt();
                    let l = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
                    sum += brdf.pdf(n, v, l) * (2.0 * PI / (4 * m * m) as f32);
                }
            }
            // Below 1 by the mass of specular reflections under the horizon (about
            // a fifth for a rough metal seen at 37 degrees), never above.
            assert!(sum > 0.75 && sum < 1.0 + 2e-3, "rough {rough}: {sum}");
            // The visible-normal density itself integrates to 1 over the half-vectors.
            let a = brdf.alpha;
            let mut vn = 0.0;
            for i in 0..m {
                for j in 0..4 * m {
                    // In theta (not cos theta): resolves the sharp lobes near the pole.
                    let th = (i as f32 + 0.5) / m as f32 * 0.5 * PI;
                    let phi = (j as f32 + 0.5) / (4 * m) as f32 * 2.0 * PI;
                    let (st, ct) = th.sin_cos();
                    let h = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
                    let d_v = g1(a, v.z) * v.dot(h).max(0.0) * ggx_d(a, ct) / v.z;
                    vn += d_v * st * (PI * PI / (4 * m * m) as f32);
                }
            }
            assert!((vn - 1.0).abs() < 5e-3, "rough {rough}: VNDF {vn}");
        }
    }

    #[test]
    fn sample_estimates_match_quadrature() {
        // E[weight] = integral of f cos (the directional albedo), by quadrature.
        let n = Vec3::Z;
        let v = Vec3::new(0.5, 0.0, 0.866).normalize();
        for (rough, metal) in [(0.25, 1.0), (0.6, 0.0), (0.9, 0.5)] {
            let brdf = MetalRoughBrdf::new(Vec3::new(0.9, 0.6, 0.3), metal, rough);
            let m = 512;
            let mut quad = Vec3::ZERO;
            for i in 0..m {
                for j in 0..m {
                    let ct = (i as f32 + 0.5) / m as f32;
                    let phi = (j as f32 + 0.5) / m as f32 * 2.0 * PI;
                    let st = (1.0 - ct * ct).sqrt();
                    let l = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
                    quad += brdf.eval(n, v, l) * ct;
                }
            }
            quad *= 2.0 * PI / (m * m) as f32;
            let est = sample_mean(&brdf, n, v);
            assert!((est - quad).abs().max_element() < 0.01, "rough {rough}: {est} vs {quad}");
        }
    }

    #[test]
    fn layered_samples_match_quadrature_and_their_pdf() {
        // Coat (own, tilted normal), sheen, both, and a coated metal: E[weight] = the
        // integral of f (N.L) by quadrature, the returned pdf is pdf(l), and the
        // mixture density integrates to at most 1.
        use crate::shading::clearcoat::ClearcoatLobe;
        use crate::shading::sheen::SheenLobe;
        let n = Vec3::Z;
        let v = Vec3::new(0.5, 0.0, 0.866).normalize();
        let tilted = Vec3::new(0.15, -0.1, 1.0).normalize();
        let base = MetalRoughBrdf::new(Vec3::new(0.5, 0.02, 0.01), 0.0, 0.44);
        let mut coated = base;
        coated.clearcoat = ClearcoatLobe::new(1.0, 0.1, tilted);
        let mut sheen = base;
        sheen.sheen = SheenLobe::new(Vec3::new(1.0, 0.3, 0.5), 0.6);
        let mut both = sheen;
        both.clearcoat = ClearcoatLobe::new(0.7, 0.3, n);
        let mut metal = MetalRoughBrdf::new(Vec3::new(0.9, 0.6, 0.3), 1.0, 0.6);
        metal.clearcoat = ClearcoatLobe::new(1.0, 0.05, tilted);
        for (name, brdf) in [("coat", coated), ("sheen", sheen), ("both", both), ("metal", metal)] {
            let m = 1024;
            let (mut quad, mut mass) = (Vec3::ZERO, 0.0f64);
            for i in 0..m {
                // In theta: resolves the sharp coat lobe near the pole.
                let th = (i as f32 + 0.5) / m as f32 * 0.5 * PI;
                let (st, ct) = th.sin_cos();
                for j in 0..m {
                    let phi = (j as f32 + 0.5) / m as f32 * 2.0 * PI;
                    let l = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
                    quad += brdf.eval(n, v, l) * (ct * st);
                    mass += f64::from(brdf.pdf(n, v, l) * st);
                }
            }
            let dw = PI * PI / (m * m) as f32;
            quad *= dw;
            let mass = mass * f64::from(dw);
            assert!(mass > 0.75 && mass < 1.0 + 2e-3, "{name}: pdf mass {mass}");
            let est = sample_mean(&brdf, n, v);
            assert!((est - quad).abs().max_element() < 0.01, "{name}: {est} vs {quad}");
        }
    }

    #[test]
    fn mirror_samples_reflect() {
        let brdf = MetalRoughBrdf::new(Vec3::ONE, 1.0, 0.0);
        let v = Vec3::new(0.6, 0.0, 0.8);
        let s = brdf.sample(Vec3::Z, v, 0.5, Vec2::new(0.3, 0.7)).unwrap();
        assert!((s.l - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-2, "{}", s.l);
        assert!(s.weight.max_element() <= 1.0 + 1e-3);
    }
}
