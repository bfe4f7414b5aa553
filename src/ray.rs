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
    /// Index of the instance (placement of the mesh) that was hit, as given to the
    /// backend; for a flat build (one identity instance per mesh) it equals `geom_id`.
    pub inst_id: u32,
    /// Index of the triangle within that mesh.
    pub prim_id: u32,
    /// Barycentric coordinate of vertex 1 (Embree's convention: `p = (1-u-v) p0 + u p1 + v p2`).
    pub u: f32,
    /// Barycentric coordinate of vertex 2.
    pub v: f32,
    /// Unnormalised geometric normal `(p1 - p0) x (p2 - p0)` in world space (for an
    /// instance: of the transformed vertices, in the mesh's vertex order).
    pub ng: Vec3,
}

/// Lanes of a [`RayBlock`] / [`HitBlock`]: Embree's widest packet, one 4x4 block of the
/// renderer's shared-corner grid.
pub const BLOCK_LANES: usize = 16;

/// Sixteen rays in structure-of-arrays form, the layout Embree's `RTCRay16` and the
/// BVH's packets use, so backends copy whole arrays instead of converting ray by ray.
///
/// `repr(C)` because the raw-C Embree baseline of `satrender bench` reads it too.
/// A lane with an empty interval (`tnear > tfar`, as [`RayBlock::INACTIVE`]) is padding.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayBlock {
    /// Origin x of each lane.
    pub org_x: [f32; BLOCK_LANES],
    /// Origin y.
    pub org_y: [f32; BLOCK_LANES],
    /// Origin z.
    pub org_z: [f32; BLOCK_LANES],
    /// Direction x.
    pub dir_x: [f32; BLOCK_LANES],
    /// Direction y.
    pub dir_y: [f32; BLOCK_LANES],
    /// Direction z.
    pub dir_z: [f32; BLOCK_LANES],
    /// Smallest accepted hit distance.
    pub tnear: [f32; BLOCK_LANES],
    /// Largest accepted hit distance.
    pub tfar: [f32; BLOCK_LANES],
}

impl RayBlock {
    /// Every lane [`Ray::INACTIVE`].
    pub const INACTIVE: RayBlock = RayBlock {
        org_x: [0.0; BLOCK_LANES],
        org_y: [0.0; BLOCK_LANES],
        org_z: [0.0; BLOCK_LANES],
        dir_x: [0.0; BLOCK_LANES],
        dir_y: [0.0; BLOCK_LANES],
        dir_z: [1.0; BLOCK_LANES],
        tnear: [1.0; BLOCK_LANES],
        tfar: [0.0; BLOCK_LANES],
    };

    /// Writes `r` into `lane` (< [`BLOCK_LANES`]).
    #[inline]
    pub fn set(&mut self, lane: usize, r: &Ray) {
        self.org_x[lane] = r.org.x;
        self.org_y[lane] = r.org.y;
        self.org_z[lane] = r.org.z;
        self.dir_x[lane] = r.dir.x;
        self.dir_y[lane] = r.dir.y;
        self.dir_z[lane] = r.dir.z;
        self.tnear[lane] = r.tnear;
        self.tfar[lane] = r.tfar;
    }

    /// The ray in `lane` (< [`BLOCK_LANES`]).
    #[inline]
    pub fn get(&self, lane: usize) -> Ray {
        Ray {
            org: Vec3::new(self.org_x[lane], self.org_y[lane], self.org_z[lane]),
            dir: Vec3::new(self.dir_x[lane], self.dir_y[lane], self.dir_z[lane]),
            tnear: self.tnear[lane],
            tfar: self.tfar[lane],
        }
    }
}

/// The closest hits of a [`RayBlock`], structure of arrays; `geom_id == MISS` is a miss
/// (the other fields of that lane are then meaningless).
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitBlock {
    /// Hit distance.
    pub t: [f32; BLOCK_LANES],
    /// Barycentric coordinate of vertex 1.
    pub u: [f32; BLOCK_LANES],
    /// Barycentric coordinate of vertex 2.
    pub v: [f32; BLOCK_LANES],
    /// Unnormalised geometric normal x.
    pub ng_x: [f32; BLOCK_LANES],
    /// Normal y.
    pub ng_y: [f32; BLOCK_LANES],
    /// Normal z.
    pub ng_z: [f32; BLOCK_LANES],
    /// Geometry (mesh) index, or [`HitBlock::MISS`].
    pub geom_id: [u32; BLOCK_LANES],
    /// Triangle index within the mesh.
    pub prim_id: [u32; BLOCK_LANES],
    /// Instance index.
    pub inst_id: [u32; BLOCK_LANES],
}

impl HitBlock {
    /// The `geom_id` of a lane that hit nothing (Embree's `RTC_INVALID_GEOMETRY_ID`).
    pub const MISS: u32 = u32::MAX;

    /// Every lane a miss.
    pub const EMPTY: HitBlock = HitBlock {
        t: [f32::INFINITY; BLOCK_LANES],
        u: [0.0; BLOCK_LANES],
        v: [0.0; BLOCK_LANES],
        ng_x: [0.0; BLOCK_LANES],
        ng_y: [0.0; BLOCK_LANES],
        ng_z: [0.0; BLOCK_LANES],
        geom_id: [Self::MISS; BLOCK_LANES],
        prim_id: [Self::MISS; BLOCK_LANES],
        inst_id: [Self::MISS; BLOCK_LANES],
    };

    /// The hit of `lane` (< [`BLOCK_LANES`]).
    #[inline]
    pub fn get(&self, lane: usize) -> Option<Hit> {
        (self.geom_id[lane] != Self::MISS).then(|| Hit {
            t: self.t[lane],
            geom_id: self.geom_id[lane],
            inst_id: self.inst_id[lane],
            prim_id: self.prim_id[lane],
            u: self.u[lane],
            v: self.v[lane],
            ng: Vec3::new(self.ng_x[lane], self.ng_y[lane], self.ng_z[lane]),
        })
    }

    /// Stores `hit` (None: a miss) in `lane` (< [`BLOCK_LANES`]).
    #[inline]
    pub fn set(&mut self, lane: usize, hit: Option<Hit>) {
        match hit {
            Some(h) => {
                self.t[lane] = h.t;
                self.u[lane] = h.u;
                self.v[lane] = h.v;
                self.ng_x[lane] = h.ng.x;
                self.ng_y[lane] = h.ng.y;
                self.ng_z[lane] = h.ng.z;
                self.geom_id[lane] = h.geom_id;
                self.prim_id[lane] = h.prim_id;
                self.inst_id[lane] = h.inst_id;
            }
            None => self.geom_id[lane] = Self::MISS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_round_trip_rays_and_hits() {
        let mut b = RayBlock::INACTIVE;
        let r = Ray::segment(Vec3::new(1.0, 2.0, 3.0), Vec3::new(-4.0, 5.0, 6.0), 0.5, 7.0);
        b.set(3, &r);
        assert_eq!(b.get(3), r);
        assert_eq!(b.get(4), Ray::INACTIVE);
        let mut h = HitBlock::EMPTY;
        let hit = Hit { t: 2.0, geom_id: 7, inst_id: 3, prim_id: 9, u: 0.25, v: 0.5, ng: Vec3::X };
        h.set(5, Some(hit));
        assert_eq!((h.get(5), h.get(6)), (Some(hit), None));
        h.set(5, None);
        assert_eq!(h.get(5), None);
    }
}
