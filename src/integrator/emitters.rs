//! Emissive triangles as area lights, sampled in proportion to their power.
//!
//! A triangle's power is taken as `area x Y(emissiveFactor x emissiveStrength)`
//! (`Y`: luminance; an emissive texture modulates the radiance at the sampled point
//! but not the choice, which stays unbiased since every emitting triangle keeps a
//! non-zero probability). A point is drawn uniformly on the chosen triangle
//! (`b1 = 1 - sqrt(r1)`, `b2 = r2 sqrt(r1)`, Turk 1990), so its density per area is
//! `P(triangle) / area`, per steradian `P / area x d^2 / |cos theta_light|`.

use crate::scene::{Material, Scene};
use glam::{Vec2, Vec3};
use std::collections::HashMap;

/// Luminance weights (Rec. 709).
const Y: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

/// The emitting triangles of a scene and their sampling distribution.
#[derive(Clone, Debug, Default)]
pub struct Emitters {
    tris: Vec<(u32, u32)>,
    cdf: Vec<f64>,
    /// `P(triangle) / area` by (instance, triangle).
    pdf_area: HashMap<(u32, u32), f32>,
}

/// A point drawn on an emitter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterSample {
    /// Instance id.
    pub inst_id: u32,
    /// Triangle id.
    pub prim_id: u32,
    /// Barycentrics of vertices 1 and 2.
    pub bary: Vec2,
    /// World position.
    pub position: Vec3,
    /// Unit geometric normal (counter-clockwise front).
    pub normal: Vec3,
    /// Density per unit area.
    pub pdf_area: f32,
}

impl Emitters {
    /// Collects the emitting triangles of `scene` (`default_material` for meshes without
    /// a material).
    pub fn new(scene: &Scene, default_material: &Material) -> Self {
        let mut tris = Vec::new();
        let mut power = Vec::new();
        for g in 0..scene.instance_count() as u32 {
            let Some(obj) = scene.object(g) else { continue };
            let m = scene.materials.get(obj.material).unwrap_or(default_material);
            let y = (m.emissive_factor * m.emissive_strength).max(Vec3::ZERO).dot(Y);
            if !(y > 0.0 && y.is_finite()) {
                continue;
            }
            for t in 0..obj.indices.len() as u32 {
                let Some(p) = obj.indices(t).map(|i| obj.positions(i)) else { continue };
                let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
                if area > 0.0 && area.is_finite() {
                    tris.push((g, t));
                    power.push((f64::from(area) * f64::from(y), area));
                }
            }
        }
        let total: f64 = power.iter().map(|p| p.0).sum();
        let mut cdf = Vec::with_capacity(tris.len());
        let mut acc = 0.0;
        let mut pdf_area = HashMap::with_capacity(tris.len());
        for (k, (p, area)) in power.iter().enumerate() {
            acc += p;
            cdf.push(acc);
            pdf_area.insert(tris[k], (p / total) as f32 / area);
        }
        Self { tris, cdf, pdf_area }
    }

    /// Whether there is nothing to sample.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// Number of emitting triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// Density per unit area of the point sampler at a point of triangle `prim` of
    /// instance `inst` (0 for a triangle that does not emit).
    pub fn pdf_area(&self, inst: u32, prim: u32) -> f32 {
        self.pdf_area.get(&(inst, prim)).copied().unwrap_or(0.0)
    }

    /// Draws a point: `pick` chooses the triangle, `r` the point on it.
    pub fn sample(&self, scene: &Scene, pick: f32, r: Vec2) -> Option<EmitterSample> {
        let total = *self.cdf.last()?;
        let x = f64::from(pick.clamp(0.0, 1.0)) * total;
        let k = self.cdf.partition_point(|c| *c <= x).min(self.tris.len() - 1);
        let (g, t) = self.tris[k];
        let obj = scene.object(g)?;
        let p = obj.positions(obj.indices(t)?);
        let s = r.x.sqrt();
        let bary = Vec2::new(1.0 - s, r.y * s);
        let w0 = 1.0 - bary.x - bary.y;
        let position = p[0] * w0 + p[1] * bary.x + p[2] * bary.y;
        let normal = obj.face_normal(p).normalize_or_zero();
        Some(EmitterSample {
            inst_id: g,
            prim_id: t,
            bary,
            position,
            normal,
            pdf_area: self.pdf_area(g, t),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Mesh;

    #[test]
    fn triangles_are_chosen_by_power_and_points_are_uniform() {
        let mut scene = Scene::default();
        let lamp =
            Material { emissive_factor: Vec3::ONE, emissive_strength: 2.0, ..Material::default() };
        scene.materials = vec![Material::default(), lamp];
        // Mesh 0 does not emit; mesh 1 has triangles of area 0.5 and 2.
        scene.meshes.push(Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            indices: vec![[0, 1, 2]],
            material: 0,
            ..Mesh::default()
        });
        scene.meshes.push(Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::new(2.0, 0.0, 1.0),
                Vec3::new(0.0, 2.0, 1.0),
            ],
            indices: vec![[0, 1, 2], [0, 3, 4]],
            material: 1,
            ..Mesh::default()
        });
        let e = Emitters::new(&scene, &Material::default());
        assert_eq!(e.len(), 2);
        assert_eq!(e.pdf_area(0, 0), 0.0);
        let a2 = 0.5 * (Vec3::new(2.0, 0.0, 1.0).cross(Vec3::new(0.0, 2.0, 1.0))).length();
        let total = 0.5 + a2;
        // P(tri) / area = 1 / total area for equal radiance.
        assert!((e.pdf_area(1, 0) - 1.0 / total).abs() < 1e-6);
        assert!((e.pdf_area(1, 1) - 1.0 / total).abs() < 1e-6);
        let n = 10_000;
        let mut first = 0;
        let mut mean = Vec3::ZERO;
        for k in 0..n {
            let s = e.sample(&scene, (k as f32 + 0.5) / n as f32, Vec2::new(0.37, 0.81)).unwrap();
            if s.prim_id == 0 {
                first += 1;
            } else {
                mean += s.position;
            }
        }
        assert!(((first as f32 / n as f32) - 0.5 / total).abs() < 1e-3);
        // Uniform points on the big triangle have its centroid as mean (over r).
        let mut c = Vec3::ZERO;
        let m = 64;
        for i in 0..m {
            for j in 0..m {
                let r = Vec2::new((i as f32 + 0.5) / m as f32, (j as f32 + 0.5) / m as f32);
                c += e.sample(&scene, 0.999, r).unwrap().position;
            }
        }
        c /= (m * m) as f32;
        assert!((c - Vec3::new(2.0, 2.0, 2.0) / 3.0).length() < 1e-2, "{c}");
        let _ = mean;
    }
}
