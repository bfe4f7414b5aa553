//! Brute-force reference backend: tests every triangle for every ray.
//!
//! O(triangles) per ray, so only for tests and tiny scenes; it uses the same watertight
//! test as the BVH and is the oracle both real backends are checked against.

use super::instance::{is_flat, validate_instances, InstanceXf};
use super::triangle::{intersect_watertight, WatertightRay};
use super::{validate_meshes, Accel, AccelError, AccelStats, InstancedScene, TriangleMesh};
use crate::ray::{Hit, Ray};
use glam::Vec3;

/// Owned copy of the meshes, traced exhaustively (through every instance, in order).
pub struct BruteForce {
    meshes: Vec<(Vec<Vec3>, Vec<[u32; 3]>)>,
    /// `(mesh, transforms)` per instance.
    instances: Vec<(u32, InstanceXf)>,
    triangles: usize,
    two_level: bool,
}

impl BruteForce {
    /// Copies and validates the meshes (a flat scene: mesh `i` is instance `i`).
    pub fn build(meshes: &[TriangleMesh<'_>]) -> Result<Self, AccelError> {
        let flat: Vec<_> = (0..meshes.len() as u32)
            .map(|mesh| super::MeshInstance { mesh, transform: glam::Mat4::IDENTITY })
            .collect();
        Self::build_instanced(InstancedScene { meshes, instances: &flat })
    }

    /// Copies and validates meshes and instances.
    pub fn build_instanced(scene: InstancedScene<'_>) -> Result<Self, AccelError> {
        validate_meshes(scene.meshes)?;
        validate_instances(scene.meshes, scene.instances)?;
        let meshes: Vec<_> =
            scene.meshes.iter().map(|m| (m.positions.to_vec(), m.indices.to_vec())).collect();
        let instances: Vec<_> =
            scene.instances.iter().map(|i| (i.mesh, InstanceXf::new(i.transform))).collect();
        let triangles = instances.iter().map(|i| meshes[i.0 as usize].1.len()).sum();
        let two_level = !is_flat(scene.meshes, scene.instances);
        Ok(Self { meshes, instances, triangles, two_level })
    }
}

impl Accel for BruteForce {
    fn intersect(&self, world: &Ray) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut tfar = world.tfar;
        for (inst, (g, xf)) in self.instances.iter().enumerate() {
            let ray = xf.ray_to_object(world);
            let w = WatertightRay::new(ray.dir);
            let (pos, idx) = &self.meshes[*g as usize];
            for (p, tri) in idx.iter().enumerate() {
                let (p0, p1, p2) =
                    (pos[tri[0] as usize], pos[tri[1] as usize], pos[tri[2] as usize]);
                if let Some(h) = intersect_watertight(ray.org, &w, p0, p1, p2, ray.tnear, tfar) {
                    tfar = h.t;
                    best = Some(Hit {
                        t: h.t,
                        geom_id: *g,
                        inst_id: inst as u32,
                        prim_id: p as u32,
                        u: h.u,
                        v: h.v,
                        ng: xf.ng_to_world((p1 - p0).cross(p2 - p0)),
                    });
                }
            }
        }
        best
    }

    fn occluded(&self, world: &Ray) -> bool {
        self.instances.iter().any(|(g, xf)| {
            let ray = xf.ray_to_object(world);
            let w = WatertightRay::new(ray.dir);
            let (pos, idx) = &self.meshes[*g as usize];
            idx.iter().any(|tri| {
                let (p0, p1, p2) =
                    (pos[tri[0] as usize], pos[tri[1] as usize], pos[tri[2] as usize]);
                intersect_watertight(ray.org, &w, p0, p1, p2, ray.tnear, ray.tfar).is_some()
            })
        })
    }

    fn stats(&self) -> AccelStats {
        AccelStats {
            backend: "brute",
            triangles: self.triangles,
            instances: if self.two_level { self.instances.len() } else { 0 },
            build_seconds: 0.0,
            memory_bytes: self.meshes.iter().map(|m| m.0.len() * 12 + m.1.len() * 12).sum(),
            sah_cost: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_unit_triangle_with_exact_barycentrics() {
        let pos = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let idx = [[0u32, 1, 2]];
        let acc = BruteForce::build(&[TriangleMesh { positions: &pos, indices: &idx }]).unwrap();
        let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
        let h = acc.intersect(&ray).expect("hit");
        assert_eq!(h.t, 1.0);
        assert_eq!((h.u, h.v), (0.25, 0.5));
        assert_eq!(h.ng, Vec3::Z);
        assert!(acc.occluded(&ray));
        let miss = Ray::new(Vec3::new(0.75, 0.5, 1.0), -Vec3::Z);
        assert!(acc.intersect(&miss).is_none());
        assert!(!acc.occluded(&miss));
    }

    #[test]
    fn rejects_out_of_range_index() {
        let pos = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let idx = [[0u32, 1, 3]];
        let err = BruteForce::build(&[TriangleMesh { positions: &pos, indices: &idx }])
            .err()
            .expect("error");
        assert!(err.to_string().contains("vertex 3"), "{err}");
    }
}
