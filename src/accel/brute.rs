//! Brute-force reference backend: tests every triangle for every ray.
//!
//! O(triangles) per ray, so only for tests and tiny scenes; it uses the same watertight
//! test as the BVH and is the oracle both real backends are checked against.

use super::triangle::{intersect_watertight, WatertightRay};
use super::{validate_meshes, Accel, AccelError, AccelStats, TriangleMesh};
use crate::ray::{Hit, Ray};
use glam::Vec3;

/// Owned copy of the meshes, traced exhaustively.
pub struct BruteForce {
    meshes: Vec<(Vec<Vec3>, Vec<[u32; 3]>)>,
    triangles: usize,
}

impl BruteForce {
    /// Copies and validates the meshes.
    pub fn build(meshes: &[TriangleMesh<'_>]) -> Result<Self, AccelError> {
        validate_meshes(meshes)?;
        let meshes: Vec<_> =
            meshes.iter().map(|m| (m.positions.to_vec(), m.indices.to_vec())).collect();
        let triangles = meshes.iter().map(|m| m.1.len()).sum();
        Ok(Self { meshes, triangles })
    }
}

impl Accel for BruteForce {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let w = WatertightRay::new(ray.dir);
        let mut best: Option<Hit> = None;
        let mut tfar = ray.tfar;
        for (g, (pos, idx)) in self.meshes.iter().enumerate() {
            for (p, tri) in idx.iter().enumerate() {
                let (p0, p1, p2) =
                    (pos[tri[0] as usize], pos[tri[1] as usize], pos[tri[2] as usize]);
                if let Some(h) = intersect_watertight(ray.org, &w, p0, p1, p2, ray.tnear, tfar) {
                    tfar = h.t;
                    best = Some(Hit {
                        t: h.t,
                        geom_id: g as u32,
                        prim_id: p as u32,
                        u: h.u,
                        v: h.v,
                        ng: (p1 - p0).cross(p2 - p0),
                    });
                }
            }
        }
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let w = WatertightRay::new(ray.dir);
        self.meshes.iter().any(|(pos, idx)| {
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
