//! The specular transmission lobe of `KHR_materials_transmission`, thin-walled or, with
//! `KHR_materials_volume`, refracting at the boundary of a volume.
//!
//! The extension's BSDF ("Implementation") is
//! `dielectric_brdf = fresnel_mix(ior, base = mix(diffuse_brdf(baseColor),
//! specular_btdf(alpha) * baseColor, transmission), layer = specular_brdf(alpha))`:
//! the diffuse lobe keeps `1 - transmission` of its weight (folded into `c_diff` when
//! the BSDF is built, [`MetalRoughBrdf::for_surface`]) and the light it gives up is
//! transmitted, tinted by the base colour and weighted by `1 - F`. Both lobes use the
//! material's GGX roughness. Metals transmit nothing (`mix(dielectric, metal,
//! metallic)`), so the lobe's colour is `transmission (1 - metallic) baseColor`.
//!
//! - **Thin-walled** (no volume): the surface is an infinitely thin sheet; the ray
//!   leaves on the far side in the direction it came, blurred by the microfacets. The
//!   BTDF is the specular BRDF of the direction `l` mirrored through the tangent plane,
//!   `l' = l - 2 (n.l) n`: `f_t(v, l) = tint (1 - F(v.h)) D V (l', v)` with
//!   `h = normalize(v + l')` — the construction of the Khronos sample viewer's
//!   punctual transmission ("mirror light below the surface", glTF-Sample-Viewer
//!   `getPunctualRadianceTransmission`). At roughness 0 it passes `v` straight through
//!   (`l = -v`), so a smooth slab shows what lies behind it times `(1 - F) baseColor`.
//! - **Refractive** (a volume boundary): Walter, Marschner, Li, Torrance 2007,
//!   "Microfacet Models for Refraction through Rough Surfaces" (EGSR), eq. 21 with the
//!   generalised half-vector `h = -normalize(eta_v v + eta_l l)` (eq. 16):
//!   `f_t = tint (1 - F(v.h)) D(h) G(v, l) eta^2 |v.h| |l.h| / (|n.v| |n.l|
//!   (v.h + eta l.h)^2)` with `eta = eta_l / eta_v` and `G` the height-correlated Smith
//!   term `1 / (1 + Lambda(v) + Lambda(l))` (Heitz 2014, "Understanding the
//!   Masking-Shadowing Function", eq. 99). In this form `integral f |n.l| dl =
//!   integral (1 - F) D G |v.h| / |n.v| dh <= 1` from either side, so no scattering
//!   gains energy. It carries radiance exactly between points of the same medium: the
//!   radiance form (PBRT v3's `TransportMode::Radiance`) differs by `1 / eta^2` per
//!   crossing, and those factors cancel on a path that enters and leaves — glTF
//!   cameras and lights are outside volumes (an emitter inside one would be seen
//!   `eta^2` too dark). Sampling draws a visible normal and refracts about it by
//!   Snell's law (Heitz 2018), so `pdf(l) = D_v(h) eta^2 |l.h| / (v.h + eta l.h)^2`
//!   (Walter eq. 17, the Jacobian `d omega_h / d omega_l`) and the weight is
//!   `tint (1 - F) G / G1(v)`. An ior of exactly 1 bends nothing at any roughness and
//!   is passed straight through like the thin case at the sharpest roughness.
//!
//! Fresnel is Schlick's with the cosine on the optically thinner side: from inside
//! (`eta < 1`) the transmitted angle's cosine, and `F = F90` past the critical angle
//! (total internal reflection) — so reflection and transmission of a smooth boundary
//! always share exactly `F` and `1 - F`.

use super::brdf::{ggx_dv, MetalRoughBrdf, MIN_ALPHA};
use super::bsdf_sample::{g1, ggx_d, ggx_pdf, sample_ggx, sample_vndf_world};
use glam::{Vec2, Vec3};

/// Distance of `eta` from 1 below which a boundary does not refract.
const MIN_REFRACTION: f32 = 1e-3;

/// The transmission lobe of a shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransmissionLobe {
    /// Colour weight `transmission (1 - metallic) baseColor`.
    pub tint: Vec3,
    /// `eta_l / eta_v`: the index of refraction on the far side of the surface over
    /// that on the viewer's side (1 when thin-walled).
    pub eta: f32,
    /// Whether the surface refracts (a volume boundary) rather than being thin-walled.
    pub refractive: bool,
    /// A volume boundary of ior 1: passes light straight through at any roughness.
    pub straight: bool,
}

impl TransmissionLobe {
    /// The lobe of a material with transmission `t` (clamped to `[0, 1]`), metalness
    /// `metallic` and linear `base` colour; `volume_ior` is the volume's index of
    /// refraction seen from outside (`None`: thin-walled). `None` when nothing is
    /// transmitted.
    pub fn new(t: f32, metallic: f32, base: Vec3, volume_ior: Option<f32>) -> Option<Self> {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let tint = base.max(Vec3::ZERO) * (t * (1.0 - metallic.clamp(0.0, 1.0)));
        if tint.max_element() <= 0.0 {
            return None;
        }
        // ior 0 is the extension's "infinitely large" index: F0 = 1 reflects all.
        let eta = volume_ior.filter(|i| i.is_finite() && *i >= 1.0).unwrap_or(1.0);
        let refractive = (eta - 1.0).abs() > MIN_REFRACTION;
        Some(Self { tint, eta, refractive, straight: volume_ior.is_some() && !refractive })
    }

    /// The same boundary seen from its other side (the viewer inside the volume).
    pub fn flipped(self) -> Self {
        Self { eta: 1.0 / self.eta, ..self }
    }

    /// The cosine Schlick's Fresnel is evaluated at for `cos_v = |v.h|`: `cos_v` from
    /// the thinner side, the transmitted cosine from the denser one, 0 (F = F90) past
    /// the critical angle.
    pub fn fresnel_cos(&self, cos_v: f32) -> f32 {
        if !self.refractive || self.eta >= 1.0 {
            return cos_v;
        }
        let sin2_t = (1.0 - cos_v * cos_v).max(0.0) / (self.eta * self.eta);
        if sin2_t >= 1.0 {
            0.0
        } else {
            (1.0 - sin2_t).sqrt()
        }
    }

    /// The refractive half-vector of `v`, `l` (on the side of `n`), if `l` can be a
    /// refraction of `v` about it (`v.h > 0 > l.h`).
    fn half_vector(&self, n: Vec3, v: Vec3, l: Vec3) -> Option<Vec3> {
        let mut h = -(v + l * self.eta);
        if h.dot(n) < 0.0 {
            h = -h;
        }
        let h = h.normalize_or_zero();
        (h != Vec3::ZERO && v.dot(h) > 0.0 && l.dot(h) < 0.0).then_some(h)
    }

    /// `l` mirrored through the tangent plane of `n` (the thin-walled construction).
    fn mirrored(n: Vec3, l: Vec3) -> Vec3 {
        l - n * (2.0 * n.dot(l))
    }
}

/// Smith's `Lambda` for GGX at `cos = |n.w|` (Heitz 2014, eq. 72).
/// Snell's law: the refraction of `-v` about the unit normal `h` (on `v`'s side) into a
/// medium of relative index `eta`; `None` under total internal reflection (PBRT v3,
/// `Refract`).
fn refract(v: Vec3, h: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = v.dot(h);
    let inv = 1.0 / eta;
    let sin2_t = inv * inv * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    Some((-v * inv + h * (inv * cos_i - (1.0 - sin2_t).sqrt())).normalize_or_zero())
}

fn lambda(alpha: f32, cos: f32) -> f32 {
    let c2 = (cos * cos).max(1e-12);
    let tan2 = (1.0 - c2) / c2;
    0.5 * ((1.0 + alpha * alpha * tan2).sqrt() - 1.0)
}

impl MetalRoughBrdf {
    /// The roughness of the thin-walled construction for lobe `t`.
    fn thin_alpha(&self, t: &TransmissionLobe) -> f32 {
        if t.straight {
            MIN_ALPHA
        } else {
            self.alpha
        }
    }

    /// Schlick's Fresnel at `|v.h| = cos` with this point's `F0` / `F90`, from the
    /// thinner side of a refracting boundary ([`TransmissionLobe::fresnel_cos`]).
    pub(crate) fn schlick(&self, cos: f32) -> Vec3 {
        let c = match &self.transmission {
            Some(t) => t.fresnel_cos(cos),
            None => cos,
        };
        self.f0 + (self.f90 - self.f0) * (1.0 - c.clamp(0.0, 1.0)).powi(5)
    }

    /// The base's BTDF `f_t(l, v)` for `l` below the surface (`n.l < 0`) and `v`
    /// above it; zero without transmission. Callers multiply by `|N.L|`.
    pub fn eval_transmission(&self, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
        let Some(t) = &self.transmission else { return Vec3::ZERO };
        let (n_v, n_l) = (n.dot(v), n.dot(l));
        if n_v <= 0.0 || n_l >= 0.0 {
            return Vec3::ZERO;
        }
        if !t.refractive {
            let lm = TransmissionLobe::mirrored(n, l);
            let h = (v + lm).normalize_or_zero();
            if h == Vec3::ZERO {
                return Vec3::ZERO;
            }
            let f = self.schlick(v.dot(h).abs());
            let a = self.thin_alpha(t);
            return t.tint * (Vec3::ONE - f) * ggx_dv(a, n.dot(h).max(0.0), -n_l, n_v);
        }
        let Some(h) = t.half_vector(n, v, l) else { return Vec3::ZERO };
        let (v_h, l_h) = (v.dot(h), l.dot(h));
        let f = self.schlick(v_h);
        let a = self.alpha;
        let g = 1.0 / (1.0 + lambda(a, n_v) + lambda(a, n_l));
        let denom = v_h + t.eta * l_h;
        let eta2 = t.eta * t.eta;
        let scale =
            ggx_d(a, n.dot(h)) * g * eta2 * v_h * l_h.abs() / (n_v * n_l.abs() * denom * denom);
        t.tint * (Vec3::ONE - f) * scale
    }

    /// Density of drawing `l` (`n.l < 0`) from the transmission lobe alone.
    pub(crate) fn transmission_pdf(&self, n: Vec3, v: Vec3, l: Vec3) -> f32 {
        let Some(t) = &self.transmission else { return 0.0 };
        let n_v = n.dot(v);
        if n_v <= 0.0 || n.dot(l) >= 0.0 {
            return 0.0;
        }
        if !t.refractive {
            return ggx_pdf(self.thin_alpha(t), n, v, TransmissionLobe::mirrored(n, l));
        }
        let Some(h) = t.half_vector(n, v, l) else { return 0.0 };
        let (v_h, l_h) = (v.dot(h), l.dot(h));
        let d_v = g1(self.alpha, n_v) * v_h * ggx_d(self.alpha, n.dot(h)) / n_v;
        let denom = v_h + t.eta * l_h;
        d_v * t.eta * t.eta * l_h.abs() / (denom * denom)
    }

    /// Draws a direction from the transmission lobe (`None` without one, or when the
    /// drawn microfacet reflects totally or the draw ends above the surface).
    pub(crate) fn sample_transmission(&self, n: Vec3, v: Vec3, r: Vec2) -> Option<Vec3> {
        let t = self.transmission.as_ref()?;
        let l = if t.refractive {
            let h = sample_vndf_world(self.alpha, n, v, r);
            refract(v, h, t.eta)?
        } else {
            TransmissionLobe::mirrored(n, sample_ggx(self.thin_alpha(t), n, v, r))
        };
        (n.dot(l) < 0.0).then_some(l)
    }

    /// Whether this point refracts (a volume boundary): its specular reflection and
    /// refraction are then drawn together, from one visible normal
    /// ([`Self::sample_interface`]).
    pub(crate) fn refracts(&self) -> bool {
        self.transmission.as_ref().is_some_and(|t| t.refractive)
    }

    /// Probability that a draw at microfacet cosine `|v.h|` reflects rather than
    /// refracts: the luminance share of `F` in `F + tint (1 - F)` (1 under total
    /// internal reflection, where `F = F90`).
    fn reflect_share(&self, y: Vec3, cos_vh: f32) -> f32 {
        let Some(t) = &self.transmission else { return 1.0 };
        let f = self.schlick(cos_vh);
        let (fr, ft) = (f.dot(y), (t.tint * (Vec3::ONE - f)).dot(y));
        if fr + ft > 0.0 {
            fr / (fr + ft)
        } else {
            1.0
        }
    }

    /// Density of `l` under [`Self::sample_interface`]: the visible normal's density
    /// through the reflection (`1 / (4 v.h)`) or refraction (Walter eq. 17) Jacobian,
    /// times the chance of that branch at that microfacet.
    pub(crate) fn interface_pdf(&self, y: Vec3, n: Vec3, v: Vec3, l: Vec3) -> f32 {
        let n_l = n.dot(l);
        if n_l > 0.0 {
            let h = (v + l).normalize_or_zero();
            if h == Vec3::ZERO {
                return 0.0;
            }
            self.reflect_share(y, v.dot(h).abs()) * ggx_pdf(self.alpha, n, v, l)
        } else {
            let Some(h) = self.transmission.as_ref().and_then(|t| t.half_vector(n, v, l)) else {
                return 0.0;
            };
            (1.0 - self.reflect_share(y, v.dot(h))) * self.transmission_pdf(n, v, l)
        }
    }

    /// One visible normal `h` (Heitz 2018) of a refracting boundary, then reflection
    /// about it with probability [`Self::reflect_share`] at `v.h` (uniform `u` decides),
    /// else Snell refraction (PBRT v4's rough dielectric strategy, which makes a smooth
    /// boundary's sample weight exactly its albedo instead of `F / p` or `(1 - F) / p`
    /// for a lobe probability `p` chosen before the microfacet is known).
    pub(crate) fn sample_interface(
        &self,
        y: Vec3,
        n: Vec3,
        v: Vec3,
        u: f32,
        r: Vec2,
    ) -> Option<Vec3> {
        let t = self.transmission.as_ref()?;
        let h = sample_vndf_world(self.alpha, n, v, r);
        let cos_i = v.dot(h);
        if cos_i <= 0.0 {
            return None;
        }
        if u < self.reflect_share(y, cos_i) {
            let l = (h * (2.0 * cos_i) - v).normalize_or_zero();
            return (n.dot(l) > 0.0).then_some(l);
        }
        let inv = 1.0 / t.eta;
        let sin2_t = inv * inv * (1.0 - cos_i * cos_i).max(0.0);
        if sin2_t >= 1.0 {
            return None;
        }
        let l = (-v * inv + h * (inv * cos_i - (1.0 - sin2_t).sqrt())).normalize_or_zero();
        (n.dot(l) < 0.0).then_some(l)
    }

    /// The smooth (roughness 0) transmitted direction of view `v` and the weight it
    /// carries, `tint (1 - F(n.v))` under the layers: `-v` thin-walled, Snell's
    /// refraction about `n` at a volume boundary; `None` without transmission or under
    /// total internal reflection. The deterministic `direct` integrator follows it.
    pub fn smooth_transmission(&self, n: Vec3, v: Vec3) -> Option<(Vec3, Vec3)> {
        let t = self.transmission.as_ref()?;
        let n_v = n.dot(v);
        if n_v <= 0.0 {
            return None;
        }
        let dir = if t.refractive { refract(v, n, t.eta)? } else { -v };
        let weight = t.tint * (Vec3::ONE - self.schlick(n_v)) * self.layers_pass(n, v);
        (dir != Vec3::ZERO).then_some((dir, weight))
    }

    /// The transmission lobe's expected luminance weight at view cosine `n_v`.
    pub(crate) fn transmission_weight(&self, n_v: f32, y: Vec3) -> f32 {
        match &self.transmission {
            Some(t) => (t.tint * (Vec3::ONE - self.schlick(n_v))).dot(y),
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    fn glass(rough: f32, base: Vec3, volume_ior: Option<f32>) -> MetalRoughBrdf {
        let mut b = MetalRoughBrdf::new(base, 0.0, rough);
        b.transmission = TransmissionLobe::new(1.0, 0.0, base, volume_ior);
        b.c_diff = Vec3::ZERO;
        b
    }

    /// `(integral of f |n.l|, integral of pdf)` over the whole sphere of `l` by the
    /// midpoint rule in theta (which resolves sharp lobes at both poles).
    fn sphere_integrals(b: &MetalRoughBrdf, v: Vec3, m: usize) -> (Vec3, f64) {
        let (mut e, mut mass) = (Vec3::ZERO, 0.0f64);
        let (dt, dp) = (PI / m as f32, 2.0 * PI / (2 * m) as f32);
        for i in 0..m {
            let (st, ct) = ((i as f32 + 0.5) * dt).sin_cos();
            for j in 0..2 * m {
                let (sp, cp) = ((j as f32 + 0.5) * dp).sin_cos();
                let l = Vec3::new(st * cp, st * sp, ct);
                e += b.eval(Vec3::Z, v, l) * (ct.abs() * st);
                mass += f64::from(b.pdf(Vec3::Z, v, l) * st);
            }
        }
        (e * (dt * dp), mass * f64::from(dt * dp))
    }

    /// Mean weight of 2^16 stratified samples, each pdf checked against `pdf(l)`.
    fn sample_mean(b: &MetalRoughBrdf, v: Vec3) -> Vec3 {
        let k = 1u32 << 16;
        let mut est = Vec3::ZERO;
        for s in 0..k {
            let lobe = ((u64::from(s) * 2_654_435_761) % u64::from(k)) as f32 / k as f32;
            let r = Vec2::new((s as f32 + 0.5) / k as f32, s.reverse_bits() as f32 / 2f32.powi(32));
            if let Some(bs) = b.sample(Vec3::Z, v, lobe, r) {
                let p = b.pdf(Vec3::Z, v, bs.l);
                assert!((bs.pdf - p).abs() <= 1e-3 * p, "{} vs {p}", bs.pdf);
                est += bs.weight;
            }
        }
        est / k as f32
    }

    #[test]
    fn smooth_thin_sheet_passes_one_minus_f_base_colour_straight_through() {
        // Spec: head-on, roughness 0, transmission 1: reflect F0 = 0.04, transmit
        // (1 - 0.04) baseColor along -v.
        let base = Vec3::new(0.9, 0.5, 0.1);
        let b = glass(0.0, base, None);
        let v = Vec3::Z;
        let mut sum = Vec3::ZERO;
        let k = 4096;
        for s in 0..k {
            let r = Vec2::new((s as f32 + 0.5) / k as f32, 0.37);
            let bs = b.sample(Vec3::Z, v, (s as f32 + 0.25) / k as f32, r).unwrap();
            if bs.l.z < 0.0 {
                assert!((bs.l + v).length() < 1e-2, "{}", bs.l);
            }
            sum += bs.weight;
        }
        let mean = sum / k as f32;
        let want = Vec3::splat(0.04) + base * 0.96;
        assert!((mean - want).abs().max_element() < 5e-3, "{mean} vs {want}");
    }

    #[test]
    fn smooth_refraction_follows_snell() {
        // eta 1.5, incidence 45 degrees: sin t = sin 45 / 1.5.
        let b = glass(0.0, Vec3::ONE, Some(1.5));
        let v = Vec3::new(0.5f32.sqrt(), 0.0, 0.5f32.sqrt());
        let l = b.sample_transmission(Vec3::Z, v, Vec2::new(0.3, 0.6)).unwrap();
        let sin_t = (0.5f32.sqrt()) / 1.5;
        assert!((l - Vec3::new(-sin_t, 0.0, -(1.0 - sin_t * sin_t).sqrt())).length() < 5e-3, "{l}");
        // From inside at 60 degrees (beyond the critical 41.8): total internal reflection.
        let inside =
            MetalRoughBrdf { transmission: b.transmission.map(TransmissionLobe::flipped), ..b };
        let v = Vec3::new(0.75f32.sqrt(), 0.0, 0.5);
        assert_eq!(inside.sample_transmission(Vec3::Z, v, Vec2::new(0.3, 0.6)), None);
        assert_eq!(inside.schlick(0.5), Vec3::ONE);
    }

    #[test]
    fn transmission_pdf_matches_samples_quadrature_and_conserves_energy() {
        // Rough thin sheet, rough refraction into and out of glass, a partly
        // transmissive tinted sheet: the sampled pdf is pdf(l), E[weight] is the
        // quadrature of f |n.l| over the sphere, the pdf's mass is at most 1 and a
        // white transmission-1 surface reflects plus transmits at most 1.
        let white_in = glass(0.5, Vec3::ONE, Some(1.5));
        let white_out = MetalRoughBrdf {
            transmission: white_in.transmission.map(TransmissionLobe::flipped),
            ..white_in
        };
        let mut partial = MetalRoughBrdf::new(Vec3::new(0.8, 0.4, 0.2), 0.0, 0.4);
        partial.transmission = TransmissionLobe::new(0.6, 0.0, partial.c_diff, None);
        partial.c_diff *= 0.4;
        let cases = [
            ("thin", glass(0.4, Vec3::ONE, None), true),
            ("into glass", white_in, true),
            ("out of glass", white_out, true),
            ("water 1.33 rough 0.8", glass(0.8, Vec3::ONE, Some(1.33)), true),
            ("partial thin", partial, false),
        ];
        for (name, b, white) in cases {
            for n_v in [0.35f32, 0.8, 1.0] {
                let v = Vec3::new((1.0 - n_v * n_v).sqrt(), 0.0, n_v);
                let (quad, mass) = sphere_integrals(&b, v, 512);
                let est = sample_mean(&b, v);
                eprintln!("{name} n.v {n_v}: quadrature {quad}, sampled {est}, pdf mass {mass}");
                assert!(mass <= 1.0 + 3e-3 && mass > 0.6, "{name} {n_v}: mass {mass}");
                assert!((est - quad).abs().max_element() < 0.015, "{name} {n_v}: {est} vs {quad}");
                if white {
                    assert!(quad.max_element() <= 1.0 + 3e-3, "{name} {n_v}: gains {quad}");
                    assert!(quad.min_element() > 0.7, "{name} {n_v}: loses {quad}");
                }
            }
        }
    }

    #[test]
    fn metals_and_zero_transmission_have_no_lobe() {
        assert_eq!(TransmissionLobe::new(1.0, 1.0, Vec3::ONE, None), None);
        assert_eq!(TransmissionLobe::new(0.0, 0.0, Vec3::ONE, Some(1.5)), None);
        let half = TransmissionLobe::new(1.0, 0.5, Vec3::ONE, Some(1.0)).unwrap();
        assert_eq!((half.tint, half.refractive, half.straight), (Vec3::splat(0.5), false, true));
    }
}
