//! Instances: placements of a shared mesh, as the two-level backends trace them.
//!
//! A two-level structure keeps each mesh once, in its own (object) space, and places it
//! with one affine transform per instance (Embree's `RTC_GEOMETRY_TYPE_INSTANCE`; the BVH's
//! top level over instance boxes). A ray meets an instance by going the other way: its
//! origin and direction are mapped into object space by the inverse transform, where the
//! hit distance `t` is unchanged (the map is affine and the direction is not
//! renormalised), as are the barycentrics. The geometric normal goes back to world space
//! by the cofactor matrix `det(A) A^-T`, which makes it exactly the cross product of the
//! transformed edges (`(A e1) x (A e2) = cof(A) (e1 x e2)`), so an instance's hit reports
//! the same `ng` as an expanded world-space copy in the mesh's vertex order.

use super::{AccelError, TriangleMesh};
use crate::ray::Ray;
use glam::{Mat3, Mat4, Vec3};

/// One placement of `meshes[mesh]`: object-to-world transform (affine; the last row
/// must be `0 0 0 1`). Its index in the slice given to a builder is its instance id.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshInstance {
    /// Index of the placed mesh.
    pub mesh: u32,
    /// Object-to-world transform.
    pub transform: Mat4,
}

/// Whether `meshes` and `instances` describe a flat scene: instance `i` places mesh
/// `i` with the identity, so a single-level structure over world-space meshes traces
/// it (and reports `inst_id == geom_id`).
pub fn is_flat(meshes: &[TriangleMesh<'_>], instances: &[MeshInstance]) -> bool {
    instances.len() == meshes.len()
        && instances
            .iter()
            .enumerate()
            .all(|(i, inst)| inst.mesh as usize == i && inst.transform == Mat4::IDENTITY)
}

/// Checks that every instance names an existing mesh and has a finite, invertible
/// affine transform (a singular one would flatten the mesh and has no object space).
pub fn validate_instances(
    meshes: &[TriangleMesh<'_>],
    instances: &[MeshInstance],
) -> Result<(), AccelError> {
    if instances.len() >= u32::MAX as usize {
        return Err(AccelError::TooLarge(format!("{} instances", instances.len())));
    }
    for (i, inst) in instances.iter().enumerate() {
        if inst.mesh as usize >= meshes.len() {
            return Err(AccelError::BadInstance {
                instance: i,
                reason: format!("places mesh {}, but there are {} meshes", inst.mesh, meshes.len()),
            });
        }
        if !is_valid_transform(&inst.transform) {
            return Err(AccelError::BadInstance {
                instance: i,
                reason: "transform is not a finite, invertible affine matrix".into(),
            });
        }
    }
    Ok(())
}

/// Whether `m` is a finite, invertible affine matrix (last row `0 0 0 1`).
pub fn is_valid_transform(m: &Mat4) -> bool {
    let det = Mat3::from_mat4(*m).determinant();
    m.is_finite() && m.row(3) == glam::Vec4::W && det != 0.0 && det.is_finite()
}

/// An instance's transforms, precomputed for tracing. The object-to-world matrix
/// itself is not kept (a builder needs it once, for [`world_box`]): tracing only maps
/// rays in and normals out, and the top levels hold one of these per instance.
#[derive(Clone, Copy, Debug)]
pub struct InstanceXf {
    /// World to object.
    pub to_object: Mat4,
    /// `det(A) A^-T` of the linear part `A`: object-space edge cross products to world.
    pub cofactor: Mat3,
    /// Whether the transform is the identity (rays and normals pass unchanged).
    pub identity: bool,
}

impl InstanceXf {
    /// The transforms of `to_world` (validated by [`validate_instances`]).
    pub fn new(to_world: Mat4) -> Self {
        let linear = Mat3::from_mat4(to_world);
        let cofactor = linear.inverse().transpose() * linear.determinant();
        Self { to_object: to_world.inverse(), cofactor, identity: to_world == Mat4::IDENTITY }
    }

    /// `ray` in object space (same `t` interval).
    #[inline]
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        if self.identity {
            return *ray;
        }
        Ray {
            org: self.to_object.transform_point3(ray.org),
            dir: self.to_object.transform_vector3(ray.dir),
            ..*ray
        }
    }

    /// An object-space edge cross product as the world-space one.
    #[inline]
    pub fn ng_to_world(&self, ng: Vec3) -> Vec3 {
        if self.identity {
            ng
        } else {
            self.cofactor * ng
        }
    }
}

/// World-space box of the object-space box `lo..hi` placed by `to_world` (its eight
/// corners transformed).
pub fn world_box(to_world: &Mat4, lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
    let mut wlo = Vec3::splat(f32::INFINITY);
    let mut whi = Vec3::splat(f32::NEG_INFINITY);
    for c in 0..8 {
        let p = Vec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        let w = to_world.transform_point3(p);
        wlo = wlo.min(w);
        whi = whi.max(w);
    }
    (wlo, whi)
}

/// Object-space bounds of a mesh (`None` when it has no triangles).
pub fn mesh_bounds(mesh: &TriangleMesh<'_>) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for t in mesh.indices {
        for &i in t {
            let p = mesh.positions[i as usize];
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    (!mesh.indices.is_empty()).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn cofactor_maps_edge_crosses_and_rays_keep_t() {
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, -1.0, 0.5),
            Quat::from_rotation_y(0.7),
            Vec3::new(1.0, 2.0, 3.0),
        );
        let x = InstanceXf::new(m);
        let (e1, e2) = (Vec3::new(1.0, 0.2, 0.0), Vec3::new(0.1, 1.0, 0.3));
        let world = m.transform_vector3(e1).cross(m.transform_vector3(e2));
        assert!((x.ng_to_world(e1.cross(e2)) - world).length() < 1e-5);
        let r = Ray::new(Vec3::new(4.0, -1.0, 2.0), Vec3::new(-1.0, 0.5, 0.25));
        let o = x.ray_to_object(&r);
        let p = m.transform_point3(o.at(1.7));
        assert!((p - r.at(1.7)).length() < 1e-5, "{p} {}", r.at(1.7));
    }

    #[test]
    fn singular_and_dangling_instances_are_rejected() {
        let pos = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let meshes = [TriangleMesh { positions: &pos, indices: &[[0, 1, 2]] }];
        let ok = MeshInstance { mesh: 0, transform: Mat4::from_translation(Vec3::X) };
        assert!(validate_instances(&meshes, &[ok]).is_ok());
        assert!(!is_flat(&meshes, &[ok]));
        assert!(is_flat(&meshes, &[MeshInstance { mesh: 0, transform: Mat4::IDENTITY }]));
        let flat = MeshInstance { transform: Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)), ..ok };
        let dangling = MeshInstance { mesh: 1, ..ok };
        for bad in [flat, dangling] {
            let e = validate_instances(&meshes, &[ok, bad]).unwrap_err();
            assert!(matches!(e, AccelError::BadInstance { instance: 1, .. }), "{e}");
        }
    }
}
