//! Instances: a mesh stored once in its own space and placed in the world by one
//! transform per instance (glTF meshes referenced by several nodes,
//! `EXT_mesh_gpu_instancing`), and [`Object`], the view of one instance the renderer
//! reads a hit's attributes through.
//!
//! Attributes go to world space as glTF defines for node transforms (spec 3.7.2.1):
//! positions by the matrix, normals by its inverse transpose, tangents by its linear
//! part; a mirroring transform (negative determinant) turns counter-clockwise object
//! triangles clockwise, so the front face's normal is the negated cross product of the
//! world vertices and the tangent's handedness flips. This is exactly what the loader
//! does for a world-space copy, vertex by vertex, so an instance shades as its
//! expanded copy would.

use super::Mesh;
use crate::accel::MeshInstance;
use glam::{Mat3, Mat4, Vec3, Vec4};

/// An object-to-world transform with what attribute transforms need, precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Object to world.
    pub transform: Mat4,
    /// Inverse transpose of the linear part (normals).
    pub normal_matrix: Mat3,
    /// Whether the determinant is negative (winding and tangent handedness flip).
    pub mirrored: bool,
    /// Whether `transform` is the identity (attributes pass unchanged).
    pub identity: bool,
}

impl Placement {
    /// The identity: a world-space mesh.
    pub const IDENTITY: Placement = Placement {
        transform: Mat4::IDENTITY,
        normal_matrix: Mat3::IDENTITY,
        mirrored: false,
        identity: true,
    };

    /// The placement by `transform` (invertible; a singular one keeps its linear part
    /// as the normal matrix, as the loader does).
    pub fn new(transform: Mat4) -> Self {
        let linear = Mat3::from_mat4(transform);
        let det = linear.determinant();
        let normal_matrix =
            if det != 0.0 && det.is_finite() { linear.inverse().transpose() } else { linear };
        Self {
            transform,
            normal_matrix,
            mirrored: det < 0.0,
            identity: transform == Mat4::IDENTITY,
        }
    }

    /// A point to world space.
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        if self.identity {
            p
        } else {
            self.transform.transform_point3(p)
        }
    }

    /// A unit normal to world space (unit again).
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        if self.identity {
            n
        } else {
            (self.normal_matrix * n).normalize_or_zero()
        }
    }

    /// A tangent with handedness in `w` to world space.
    #[inline]
    pub fn tangent(&self, t: Vec4) -> Vec4 {
        if self.identity {
            return t;
        }
        let v = (Mat3::from_mat4(self.transform) * t.truncate()).normalize_or_zero();
        v.extend(if self.mirrored { -t.w } else { t.w })
    }
}

/// One placement of [`super::Scene::meshes`]`[mesh]`; its index in
/// [`super::Scene::instances`] is the instance id the accelerators report.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Index into [`super::Scene::meshes`].
    pub mesh: usize,
    /// Object-to-world placement.
    pub placement: Placement,
}

impl Instance {
    /// `meshes[mesh]` placed by `transform`.
    pub fn new(mesh: usize, transform: Mat4) -> Self {
        Self { mesh, placement: Placement::new(transform) }
    }

    /// What the accelerators build from.
    pub fn accel(&self) -> MeshInstance {
        MeshInstance { mesh: self.mesh as u32, transform: self.placement.transform }
    }
}

/// One instance of a mesh as the renderer sees it: the mesh (dereferences to it) and
/// its placement. [`Object::positions`] and the attribute helpers give world space.
#[derive(Clone, Copy, Debug)]
pub struct Object<'a> {
    /// The placed mesh.
    pub mesh: &'a Mesh,
    /// Its placement.
    pub placement: &'a Placement,
}

impl std::ops::Deref for Object<'_> {
    type Target = Mesh;
    fn deref(&self) -> &Mesh {
        self.mesh
    }
}

impl Object<'_> {
    /// Vertex indices of triangle `prim`, or `None` for an id the mesh does not have
    /// (a backend bug or a stale id must not panic).
    pub fn indices(&self, prim: u32) -> Option<[usize; 3]> {
        let t = self.mesh.indices.get(prim as usize)?;
        let t = [t[0] as usize, t[1] as usize, t[2] as usize];
        (t.iter().all(|&i| i < self.mesh.positions.len())).then_some(t)
    }

    /// World-space vertices of triangle `t` (from [`Object::indices`]).
    pub fn positions(&self, t: [usize; 3]) -> [Vec3; 3] {
        t.map(|i| self.placement.point(self.mesh.positions[i]))
    }

    /// Unnormalised world-space normal of the front face of the triangle with world
    /// vertices `p` (counter-clockwise in object space; clockwise under a mirror).
    pub fn face_normal(&self, p: [Vec3; 3]) -> Vec3 {
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        if self.placement.mirrored {
            -n
        } else {
            n
        }
    }

    /// World-space shading normals of vertices `t`, when the mesh has them.
    pub fn normals(&self, t: [usize; 3]) -> Option<[Vec3; 3]> {
        let n = &self.mesh.normals;
        Some([*n.get(t[0])?, *n.get(t[1])?, *n.get(t[2])?].map(|v| self.placement.normal(v)))
    }

    /// World-space tangents of vertices `t`, when the mesh has them.
    pub fn tangents(&self, t: [usize; 3]) -> Option<[Vec4; 3]> {
        let ts = self.mesh.tangents.as_ref()?;
        Some([*ts.get(t[0])?, *ts.get(t[1])?, *ts.get(t[2])?].map(|v| self.placement.tangent(v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirroring_placement_flips_the_face_and_the_handedness() {
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            tangents: Some(vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 3]),
            indices: vec![[0, 1, 2]],
            ..Mesh::default()
        };
        let mirror = Placement::new(Mat4::from_scale(Vec3::new(1.0, 1.0, -2.0)));
        let obj = Object { mesh: &mesh, placement: &mirror };
        let t = obj.indices(0).unwrap();
        // z -> -2z: the face looked at +z and now looks at -z, as its normal does,
        // although the world vertices (all at z = 0) did not move.
        let ng = obj.face_normal(obj.positions(t)).normalize();
        assert_eq!(ng, -Vec3::Z);
        assert_eq!(obj.normals(t).unwrap()[0], -Vec3::Z);
        assert_eq!(obj.tangents(t).unwrap()[0], Vec4::new(1.0, 0.0, 0.0, -1.0));
        assert!(obj.indices(1).is_none());
    }
}
