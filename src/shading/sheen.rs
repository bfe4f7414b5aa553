//! `KHR_materials_sheen`: the "Charlie" sheen layer of Estevez & Kulla 2017
//! ("Production Friendly Microfacet Sheen BRDF", SIGGRAPH 2017 course notes), as the
//! extension's implementation notes write it.
//!
//! - `alpha_g = sheenRoughness^2`, distribution
//!   `D = (2 + 1/alpha_g) (1 - (N.H)^2)^(1 / (2 alpha_g)) / (2 pi)`;
//! - the Charlie visibility `V = 1 / ((1 + Lambda(N.V) + Lambda(N.L)) 4 N.V N.L)` with the
//!   paper's fitted `Lambda(c) = exp(l(c))` for `c < 0.5`, else
//!   `exp(2 l(0.5) - l(1 - c))`, `l(x) = a / (1 + b x^c) + d x + e` whose coefficients
//!   are interpolated between two fits by `(1 - alpha_g)^2`;
//! - `f_sheen = sheenColor D V` (no Fresnel term, which the extension allows);
//! - layering by albedo scaling: the base material is multiplied by
//!   `min(1 - max3(sheenColor) E(N.V), 1 - max3(sheenColor) E(N.L))`, with `E(cos)` the
//!   sheen's directional albedo for a white colour.
//!
//! The extension points to a published table of `E`; here it is computed once by
//! quadrature of the very BRDF above ([`albedo`]), so it matches the lobe exactly
//! rather than a table of a slightly different fit.

use super::albedo::AlbedoTable;
use glam::Vec3;
use std::f32::consts::PI;
use std::sync::OnceLock;

/// Smallest `alpha_g`: `sheenRoughness = 0` would be a delta at grazing angles, which
/// no light or sample finds; the lobe stays finite.
const MIN_ALPHA: f32 = 1e-3;

/// The sheen layer of one shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheenLobe {
    /// `sheenColor` (linear RGB, factor x texture).
    pub color: Vec3,
    /// `sheenRoughness` in `[0, 1]` (factor x texture A).
    pub roughness: f32,
}

impl SheenLobe {
    /// The layer for `color` and perceptual `roughness`, `None` when the colour is
    /// black (the extension: the layer is then disabled).
    pub fn new(color: Vec3, roughness: f32) -> Option<Self> {
        let color = color.max(Vec3::ZERO);
        let roughness = if roughness.is_nan() { 0.0 } else { roughness.clamp(0.0, 1.0) };
        (color.max_element() > 0.0 && color.is_finite()).then_some(Self { color, roughness })
    }

    /// `alpha_g = sheenRoughness^2` (at least `MIN_ALPHA`).
    pub fn alpha(&self) -> f32 {
        (self.roughness * self.roughness).max(MIN_ALPHA)
    }

    /// `f_sheen = sheenColor D V` for cosines `n_v`, `n_l` (both > 0) and `n_h`.
    pub fn eval(&self, n_v: f32, n_l: f32, n_h: f32) -> Vec3 {
        self.color * brdf(self.alpha(), n_v, n_l, n_h)
    }

    /// The albedo scaling of the base layer,
    /// `min(1 - max3(sheenColor) E(N.V), 1 - max3(sheenColor) E(N.L))`.
    pub fn base_scaling(&self, n_v: f32, n_l: f32) -> f32 {
        let m = self.color.max_element();
        let e = albedo(n_v, self.roughness).max(albedo(n_l, self.roughness));
        (1.0 - m * e).max(0.0)
    }

    /// The simplified albedo scaling `1 - max3(sheenColor) E(N.V)` (view only), which
    /// the extension gives for light not from one direction.
    pub fn view_scaling(&self, n_v: f32) -> f32 {
        (1.0 - self.color.max_element() * albedo(n_v, self.roughness)).max(0.0)
    }

    /// The layer's directional albedo for view cosine `n_v` (colour x `E`).
    pub fn albedo(&self, n_v: f32) -> Vec3 {
        self.color * albedo(n_v, self.roughness)
    }
}

/// The Charlie distribution `D(N.H)` for `alpha_g`.
pub fn charlie_d(alpha: f32, n_h: f32) -> f32 {
    let inv_r = 1.0 / alpha;
    let sin2h = (1.0 - n_h * n_h).max(0.0);
    (2.0 + inv_r) * sin2h.powf(0.5 * inv_r) / (2.0 * PI)
}

/// The fitted exponent `l(x)` of the Charlie masking term (Estevez & Kulla 2017, as
/// quoted by KHR_materials_sheen).
fn l_fit(x: f32, alpha: f32) -> f32 {
    let t = (1.0 - alpha) * (1.0 - alpha);
    let mix = |a: f32, b: f32| a + (b - a) * t;
    let a = mix(21.5473, 25.3245);
    let b = mix(3.82987, 3.32435);
    let c = mix(0.19823, 0.16801);
    let d = mix(-1.97760, -1.27393);
    let e = mix(-4.32054, -4.85967);
    a / (1.0 + b * x.powf(c)) + d * x + e
}

/// `Lambda(cos)` of the Charlie masking term.
fn lambda(cos: f32, alpha: f32) -> f32 {
    let c = cos.abs();
    if c < 0.5 {
        l_fit(c, alpha).exp()
    } else {
        (2.0 * l_fit(0.5, alpha) - l_fit(1.0 - c, alpha)).exp()
    }
}

/// `D V` of a white sheen for `alpha_g` (cosines of view and light > 0).
pub fn brdf(alpha: f32, n_v: f32, n_l: f32, n_h: f32) -> f32 {
    if n_v <= 0.0 || n_l <= 0.0 {
        return 0.0;
    }
    let vis = 1.0 / ((1.0 + lambda(n_v, alpha) + lambda(n_l, alpha)) * (4.0 * n_v * n_l));
    charlie_d(alpha, n_h) * vis
}

/// Resolution of the albedo table: view cosines (rows) and roughnesses (columns).
const E_COS: usize = 32;
const E_ROUGH: usize = 16;

/// `E(cos, roughness) = integral of D V (N.L) dL` of a white sheen over the hemisphere,
/// by midpoint quadrature (64 x 64 over theta and half the azimuth: the lobe is
/// symmetric about the plane of `N` and `V`).
pub fn albedo_quadrature(n_v: f32, roughness: f32, steps: usize) -> f32 {
    let alpha = (roughness * roughness).max(MIN_ALPHA);
    let n_v = n_v.clamp(1e-4, 1.0);
    let v = Vec3::new((1.0 - n_v * n_v).sqrt(), 0.0, n_v);
    let mut sum = 0.0f64;
    let (dt, dp) = (0.5 * PI / steps as f32, PI / steps as f32);
    for i in 0..steps {
        let th = (i as f32 + 0.5) * dt;
        let (st, ct) = th.sin_cos();
        for j in 0..steps {
            let ph = (j as f32 + 0.5) * dp;
            let l = Vec3::new(st * ph.cos(), st * ph.sin(), ct);
            let h = (v + l).normalize_or_zero();
            let f = brdf(alpha, n_v, ct, h.z);
            sum += f64::from(f * ct * st);
        }
    }
    (sum * 2.0 * f64::from(dt * dp)) as f32
}

fn table() -> &'static AlbedoTable<1> {
    static TABLE: OnceLock<AlbedoTable<1>> = OnceLock::new();
    TABLE.get_or_init(|| {
        AlbedoTable::build(E_COS, E_ROUGH, |c, r| [albedo_quadrature(c, r, 64).min(1.0)])
    })
}

/// The white sheen's directional albedo `E(cos, roughness)`, bilinear in the table.
pub fn albedo(n_v: f32, roughness: f32) -> f32 {
    table().lookup(n_v, roughness)[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charlie_distribution_is_normalised() {
        // integral of D(h) (N.H) dH over the hemisphere = 1 (a microfacet NDF).
        for r in [0.3f32, 0.6, 1.0] {
            let a = r * r;
            let m = 2000;
            let mut s = 0.0f64;
            for i in 0..m {
                let th = (i as f32 + 0.5) / m as f32 * 0.5 * PI;
                let (st, ct) = th.sin_cos();
                s += f64::from(charlie_d(a, ct) * ct * st);
            }
            let s = s * 2.0 * f64::from(PI) * f64::from(0.5 * PI / m as f32);
            assert!((s - 1.0).abs() < 2e-3, "r {r}: {s}");
        }
    }

    #[test]
    fn albedo_table_matches_a_finer_quadrature_and_stays_below_one() {
        for (c, r) in [(0.9f32, 0.5f32), (0.3, 0.8), (0.55, 0.33), (0.1, 1.0), (0.7, 0.2)] {
            let fine = albedo_quadrature(c, r, 192);
            let got = albedo(c, r);
            assert!((got - fine).abs() < 0.01, "E({c}, {r}) {got} vs {fine}");
        }
        for i in 0..E_COS {
            for j in 0..E_ROUGH {
                let [e] = table().node(i, j);
                assert!((0.0..=1.0).contains(&e), "{i},{j}: {e}");
            }
        }
        // A rough sheen reflects a noticeable part of the light, a smooth one little
        // (its lobe lies at grazing angles).
        assert!(albedo(0.8, 1.0) > 0.1 && albedo(0.8, 1.0) > albedo(0.8, 0.1));
    }

    #[test]
    fn a_white_sheen_over_a_white_lambertian_base_does_not_gain_energy() {
        // f = f_sheen + base * scaling; integral of f (N.L) <= 1 for a white base and
        // colour (what the albedo scaling is for), and > the base alone.
        for r in [0.2f32, 0.5, 1.0] {
            let s = SheenLobe::new(Vec3::ONE, r).unwrap();
            for n_v in [0.2f32, 0.6, 1.0] {
                let v = Vec3::new((1.0 - n_v * n_v).sqrt(), 0.0, n_v);
                let base = |l: Vec3| s.base_scaling(n_v, l.z) / PI * l.z;
                let e = crate::shading::hemisphere_integral(128, |l| {
                    let h = (v + l).normalize();
                    f64::from(s.eval(n_v, l.z, h.z).x * l.z + base(l))
                });
                let b = crate::shading::hemisphere_integral(128, |l| f64::from(base(l)));
                assert!(e <= 1.0 + 5e-3 && e > b, "r {r} n.v {n_v}: {e} (base {b})");
            }
        }
    }
}
