//! Directional-albedo tables: how much light a lobe reflects in all, per view cosine and
//! roughness, computed once by quadrature of the very formulas the lobes evaluate.
//!
//! [`AlbedoTable`] is the bilinear table; [`specular_terms`] tabulates the glTF
//! specular lobe ([`super::brdf`]) split by Fresnel's two end points, which lets the
//! base layer keep the energy balance the specification's `fresnel_mix` loses at
//! grazing angles (see [`super::MetalRoughBrdf::diffuse_energy`]). The sheen layer's
//! albedo ([`super::sheen`]) uses the same table type.

use super::brdf::{smith_visibility, MIN_ALPHA};
use super::bsdf_sample::{g1, sample_vndf};
use glam::{Vec2, Vec3};
use std::sync::OnceLock;

/// A table of `K` values over view cosine (rows, `0..=1`) and perceptual roughness
/// (columns, `0..=1`), read bilinearly.
pub struct AlbedoTable<const K: usize> {
    cosines: usize,
    roughnesses: usize,
    values: Vec<[f32; K]>,
}

impl<const K: usize> AlbedoTable<K> {
    /// Tabulates `f(cos, roughness)` at `cosines x roughnesses` evenly spaced nodes
    /// (both at least 2), end points included.
    pub fn build(cosines: usize, roughnesses: usize, f: impl Fn(f32, f32) -> [f32; K]) -> Self {
        let (cosines, roughnesses) = (cosines.max(2), roughnesses.max(2));
        let mut values = Vec::with_capacity(cosines * roughnesses);
        for i in 0..cosines {
            for j in 0..roughnesses {
                let c = i as f32 / (cosines - 1) as f32;
                let r = j as f32 / (roughnesses - 1) as f32;
                values.push(f(c, r));
            }
        }
        Self { cosines, roughnesses, values }
    }

    /// The table of precomputed node values, row by row (`cosines x roughnesses`
    /// of them, as [`AlbedoTable::build`] orders them).
    pub fn from_nodes(cosines: usize, roughnesses: usize, values: &[[f32; K]]) -> Self {
        assert!(cosines >= 2 && roughnesses >= 2 && values.len() == cosines * roughnesses);
        Self { cosines, roughnesses, values: values.to_vec() }
    }

    /// The value at a node (`i` cosine, `j` roughness).
    pub fn node(&self, i: usize, j: usize) -> [f32; K] {
        self.values[i.min(self.cosines - 1) * self.roughnesses + j.min(self.roughnesses - 1)]
    }

    /// Bilinear interpolation at `cos`, `roughness` (clamped to `[0, 1]`; NaN reads 0).
    pub fn lookup(&self, cos: f32, roughness: f32) -> [f32; K] {
        let unit = |x: f32| if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
        let x = unit(cos) * (self.cosines - 1) as f32;
        let y = unit(roughness) * (self.roughnesses - 1) as f32;
        let (i, j) = ((x as usize).min(self.cosines - 2), (y as usize).min(self.roughnesses - 2));
        let (fx, fy) = (x - i as f32, y - j as f32);
        let (v00, v01, v10, v11) =
            (self.node(i, j), self.node(i, j + 1), self.node(i + 1, j), self.node(i + 1, j + 1));
        std::array::from_fn(|k| {
            let a = v00[k] + (v01[k] - v00[k]) * fy;
            let b = v10[k] + (v11[k] - v10[k]) * fy;
            a + (b - a) * fx
        })
    }
}

/// The glTF specular lobe's energy terms for one view cosine and roughness, with
/// `s = (1 - |V.H|)^5` the Schlick weight and `F = F0 (1 - s) + F90 s`:
/// - `[0]`, `[1]`: `integral of D V (1 - s) (N.L) dL` and `... s ...`, so the lobe's
///   directional albedo is `E_spec = F0 [0] + F90 [1]`;
/// - `[2]`, `[3]`: `integral of (1 - s) (N.L) / pi dL` and `... s ...`, so the
///   specification's diffuse part `(1 - F) / pi` integrates to
///   `D = 1 - F0 [2] - F90 [3]` (for a white `c_diff`).
pub type SpecularTerms = [f32; 4];

/// Midpoint quadrature of [`SpecularTerms`] on `steps x steps` strata: the specular
/// terms by visible-normal sampling (Heitz 2018: `D V (N.L) / pdf = G2 / G1(V)`, exact
/// for any roughness, mirror-like ones included), the diffuse terms by
/// cosine-weighted directions.
pub fn specular_quadrature(n_v: f32, roughness: f32, steps: usize) -> SpecularTerms {
    let roughness = if roughness.is_nan() { 0.0 } else { roughness.clamp(0.0, 1.0) };
    let alpha = (roughness * roughness).max(MIN_ALPHA);
    let n_v = n_v.clamp(1e-4, 1.0);
    let v = Vec3::new((1.0 - n_v * n_v).sqrt(), 0.0, n_v);
    let g1_v = g1(alpha, n_v);
    let mut sum = [0.0f64; 4];
    for i in 0..steps {
        for j in 0..steps {
            let r = Vec2::new((i as f32 + 0.5) / steps as f32, (j as f32 + 0.5) / steps as f32);
            let h = sample_vndf(v, alpha, r);
            let v_h = v.dot(h);
            let l = 2.0 * v_h * h - v;
            if l.z > 0.0 && v_h > 0.0 {
                let s = (1.0 - v_h).powi(5);
                let g2 = 4.0 * l.z * n_v * smith_visibility(alpha, l.z, n_v);
                let w = f64::from(g2 / g1_v);
                sum[0] += (1.0 - f64::from(s)) * w;
                sum[1] += f64::from(s) * w;
            }
            let (rad, phi) = (r.x.sqrt(), std::f32::consts::TAU * r.y);
            let l = Vec3::new(rad * phi.cos(), rad * phi.sin(), (1.0 - r.x).max(0.0).sqrt());
            let h = (l + v).normalize_or_zero();
            let s = f64::from((1.0 - v.dot(h).abs()).powi(5));
            sum[2] += 1.0 - s;
            sum[3] += s;
        }
    }
    let n = (steps * steps) as f64;
    sum.map(|x| (x / n) as f32)
}

/// Table resolution of [`specular_terms`]: view cosines and roughnesses.
const SPEC_COSINES: usize = 32;
const SPEC_ROUGHNESSES: usize = 16;
/// Strata per dimension of each table entry's quadrature.
const SPEC_STEPS: usize = 32;

/// The [`specular_terms`] table by quadrature: what `albedo_table.rs` holds.
pub fn specular_table() -> AlbedoTable<4> {
    AlbedoTable::build(SPEC_COSINES, SPEC_ROUGHNESSES, |c, r| specular_quadrature(c, r, SPEC_STEPS))
}

/// [`SpecularTerms`] at view cosine `n_v` and perceptual `roughness`, bilinear in the
/// table [`specular_table`] computes, precomputed in `albedo_table.rs` (its quadrature
/// took ~30 ms of every render; a test checks the two agree).
pub fn specular_terms(n_v: f32, roughness: f32) -> SpecularTerms {
    static TABLE: OnceLock<AlbedoTable<4>> = OnceLock::new();
    TABLE
        .get_or_init(|| {
            AlbedoTable::from_nodes(SPEC_COSINES, SPEC_ROUGHNESSES, &table::SPECULAR_TERMS)
        })
        .lookup(n_v, roughness)
}

#[path = "albedo_table.rs"]
mod table;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::brdf::ggx_dv;
    use crate::shading::hemisphere_integral;
    use std::f32::consts::PI;

    /// `albedo_table.rs` as [`specular_table`] computes it.
    fn specular_table_source() -> String {
        let t = specular_table();
        let mut src = String::from(
            "//! Precomputed [`super::specular_table`] (32 view cosines x 16 roughnesses, row by\n\
             //! row). Generated: `SATRENDER_REGENERATE=1 cargo test --release --lib\n\
             //! specular_table_is_its_quadrature`; that test fails when it is stale.\n\n\
             /// Node values of the specular-terms table.\n\
             #[rustfmt::skip]\n\
             pub(super) const SPECULAR_TERMS: [[f32; 4]; 512] = [\n",
        );
        for i in 0..SPEC_COSINES {
            for j in 0..SPEC_ROUGHNESSES {
                let v = t.node(i, j);
                src += &format!("    [{:?}, {:?}, {:?}, {:?}],\n", v[0], v[1], v[2], v[3]);
            }
        }
        src + "];\n"
    }

    #[test]
    fn specular_table_is_its_quadrature() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/shading/albedo_table.rs");
        if std::env::var_os("SATRENDER_REGENERATE").is_some() {
            std::fs::write(path, specular_table_source()).expect("albedo_table.rs written");
        }
        assert_eq!(table::SPECULAR_TERMS.len(), SPEC_COSINES * SPEC_ROUGHNESSES);
        let t = specular_table();
        for i in 0..SPEC_COSINES {
            for j in 0..SPEC_ROUGHNESSES {
                let (want, got) = (t.node(i, j), table::SPECULAR_TERMS[i * SPEC_ROUGHNESSES + j]);
                for k in 0..4 {
                    // Bit for bit on the machine that wrote it; libm's cos and sin may
                    // round differently elsewhere.
                    let err = (want[k] - got[k]).abs();
                    assert!(err <= 1e-6, "node ({i}, {j}) term {k}: {} vs {}", got[k], want[k]);
                }
            }
        }
    }

    #[test]
    fn table_reads_its_nodes_and_interpolates_linearly() {
        let t = AlbedoTable::build(5, 3, |c, r| [c + 10.0 * r, c * r]);
        assert_eq!(t.lookup(0.25, 0.5), [0.25 + 5.0, 0.125]);
        let mid = t.lookup(0.375, 0.75);
        assert!((mid[0] - (0.375 + 7.5)).abs() < 1e-5, "{mid:?}");
        assert_eq!(t.lookup(f32::NAN, 2.0), t.node(0, 2));
    }

    #[test]
    fn specular_terms_match_direct_quadrature_of_the_lobe() {
        // Against a plain midpoint quadrature over the hemisphere of the same formulas
        // (rough enough lobes for that quadrature to be accurate).
        for (n_v, r) in [(0.9f32, 0.5f32), (0.3, 0.8), (0.55, 0.7), (0.15, 1.0)] {
            let alpha = r * r;
            let v = Vec3::new((1.0 - n_v * n_v).sqrt(), 0.0, n_v);
            let term = |k: usize| {
                hemisphere_integral(160, |l| {
                    let h = (l + v).normalize();
                    let s = (1.0 - v.dot(h).abs()).powi(5);
                    let w = if k.is_multiple_of(2) { 1.0 - s } else { s };
                    let lobe = if k < 2 { ggx_dv(alpha, h.z.max(0.0), l.z, n_v) } else { 1.0 / PI };
                    f64::from(lobe * w * l.z)
                }) as f32
            };
            let got = specular_terms(n_v, r);
            for (k, g) in got.iter().enumerate() {
                let want = term(k);
                assert!((g - want).abs() < 0.01, "n.v {n_v} r {r} term {k}: {g} vs {want}");
            }
        }
    }

    #[test]
    fn a_mirror_reflects_schlicks_fresnel_at_the_view_angle() {
        // roughness 0: E_spec = F(N.V) exactly (the half vector is the normal).
        for n_v in [1.0f32, 0.5, 0.2] {
            let [a, b, _, _] = specular_quadrature(n_v, 0.0, 16);
            let s = (1.0 - n_v).powi(5);
            assert!((a - (1.0 - s)).abs() < 2e-3 && (b - s).abs() < 2e-3, "{n_v}: {a} {b}");
        }
    }
}
