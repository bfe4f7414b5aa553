//! Rays and hits: the values every intersection backend consumes and produces.

use glam::Vec3;

/// A ray segment `org + t * dir` for `t` in `[tnear, tfar]`.
///
/// `dir` need not be normalised; `t` is measured in units of `dir`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin in world space.
    pub org: Vec3,
    /// Direction in world space (not necessarily unit length).
    pub dir: Vec3,
    /// Smallest accepted hit distance.
    pub tnear: f32,
    /// Largest accepted hit distance.
    pub tfar: f32,
}

impl Ray {
    /// A ray from `org` along `dir` over `[0, inf)`.
    pub fn new(org: Vec3, dir: Vec3) -> Self {
        Self { org, dir, tnear: 0.0, tfar: f32::INFINITY }
    }

    /// A ray over `[tnear, tfar]`.
    pub fn segment(org: Vec3, dir: Vec3, tnear: f32, tfar: f32) -> Self {
        Self { org, dir, tnear, tfar }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.org + self.dir * t
    }

    /// A ray that no backend can hit (empty interval); used to pad packets.
    pub const INACTIVE: Ray = Ray { org: Vec3::ZERO, dir: Vec3::Z, tnear: 1.0, tfar: 0.0 };
}

/// The closest intersection of a ray with a triangle mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Hit distance along the ray, in units of `ray.dir`.
    pub t: f32,
    /// Index of the mesh (geometry) that was hit, as given to the backend.
    pub geom_id: u32,
    /// Index of the triangle within that mesh.
    pub prim_id: u32,
    /// Barycentric coordinate of vertex 1 (Embree's convention: `p = (1-u-v) p0 + u p1 + v p2`).
    pub u: f32,
    /// Barycentric coordinate of vertex 2.
    pub v: f32,
    /// Unnormalised geometric normal `(p1 - p0) x (p2 - p0)` in world space.
    pub ng: Vec3,
}
