//! Leaf triangles: blocks of four stored structure-of-arrays, tested with the
//! watertight algorithm of Woop, Benthin and Wald 2013 ("Watertight Ray/Triangle
//! Intersection", JCGT 2(1)).
//!
//! The arithmetic is exactly that of [`crate::accel::triangle::intersect_watertight`]
//! (same operations in the same order, no fused multiply-add), so the BVH, the
//! brute-force reference and the SIMD kernels in [`super::simd`] produce bit-identical
//! `t, u, v`. Vertices are kept as given (not as edges) for that reason.

use crate::accel::triangle::WatertightRay;

/// Marks a padding lane of a [`Tri4`].
pub const NO_TRIANGLE: u32 = u32::MAX;

/// Four triangles, structure-of-arrays: `p[vertex][axis][lane]`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct Tri4 {
    /// Vertex coordinates.
    pub p: [[[f32; 4]; 3]; 3],
    /// Global triangle index per lane (meshes concatenated in order), or
    /// [`NO_TRIANGLE`] for padding. Also the tie-break key between equal `t`.
    pub id: [u32; 4],
}

impl Tri4 {
    /// A block of padding lanes (degenerate triangles at the origin that never hit).
    pub fn empty() -> Self {
        Self { p: [[[0.0; 4]; 3]; 3], id: [NO_TRIANGLE; 4] }
    }

    /// Vertex `v` of lane `l`.
    #[inline]
    pub fn vertex(&self, v: usize, l: usize) -> glam::Vec3 {
        glam::Vec3::new(self.p[v][0][l], self.p[v][1][l], self.p[v][2][l])
    }
}

/// Per-ray data for traversal: origin, safe reciprocal direction (for slab tests),
/// child-box row selection by direction sign, and the watertight shear.
#[derive(Clone, Copy, Debug)]
pub struct RayPre {
    /// Origin.
    pub org: [f32; 3],
    /// Reciprocal direction; zero components are replaced by a huge finite value of
    /// the same sign so that `0 * inf` never produces NaN (as Embree's `rcp_safe`).
    pub inv: [f32; 3],
    /// Row of [`super::node::Node8::bounds`] holding the near plane per axis.
    pub near: [usize; 3],
    /// Row holding the far plane per axis.
    pub far: [usize; 3],
    /// Smallest accepted `t` (exclusive).
    pub tnear: f32,
    /// Watertight shear and axis permutation.
    pub w: WatertightRay,
}

/// Reciprocal that stays finite: `|d| < 1e-18` becomes `±1e18` (sign kept).
#[inline]
pub fn safe_rcp(d: f32) -> f32 {
    const TINY: f32 = 1e-18;
    if d.abs() < TINY {
        if d.is_sign_negative() {
            -1.0 / TINY
        } else {
            1.0 / TINY
        }
    } else {
        1.0 / d
    }
}

impl RayPre {
    /// Precomputes traversal data for `ray`.
    pub fn new(ray: &crate::ray::Ray) -> Self {
        let d = ray.dir.to_array();
        let inv = [safe_rcp(d[0]), safe_rcp(d[1]), safe_rcp(d[2])];
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            if inv[a] >= 0.0 {
                near[a] = a;
                far[a] = a + 3;
            } else {
                near[a] = a + 3;
                far[a] = a;
            }
        }
        Self {
            org: ray.org.to_array(),
            inv,
            near,
            far,
            tnear: ray.tnear,
            w: WatertightRay::new(ray.dir),
        }
    }
}

/// A candidate triangle hit in a block: `t` and Embree barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneHit {
    /// Ray parameter.
    pub t: f32,
    /// Weight of vertex 1.
    pub u: f32,
    /// Weight of vertex 2.
    pub v: f32,
}

/// The best hit so far of one ray: `t`, barycentrics and the global triangle id.
///
/// Ties in `t` go to the smaller id, so the final answer is the minimum of
/// `(t, id)` over all triangles the ray hits, whatever order traversal visits them
/// in. That makes packet and single-ray results identical and equal to the
/// brute-force reference (which scans in id order and keeps the first of equal `t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Best {
    /// Current closest `t` (the ray's `tfar` while nothing was hit).
    pub t: f32,
    /// Weight of vertex 1.
    pub u: f32,
    /// Weight of vertex 2.
    pub v: f32,
    /// Global triangle id, [`NO_TRIANGLE`] while nothing was hit.
    pub id: u32,
    /// Leaf block holding triangle `id` (set by traversal, for fetching its vertices).
    pub block: u32,
}

impl Best {
    /// Nothing hit yet; accepts `t < tfar`.
    pub fn new(tfar: f32) -> Self {
        Self { t: tfar, u: 0.0, v: 0.0, id: NO_TRIANGLE, block: 0 }
    }

    /// Offers candidate `h` of triangle `id`; keeps the smaller `(t, id)`.
    /// Equal `t` only counts once something was hit (the ray's own `tfar` is exclusive).
    #[inline]
    pub fn offer(&mut self, h: LaneHit, id: u32) {
        if h.t < self.t || (h.t == self.t && id < self.id && self.id != NO_TRIANGLE) {
            *self = Self { t: h.t, u: h.u, v: h.v, id, block: self.block };
        }
    }
}

/// Scalar reference: tests lane `l` of `block` against the ray, accepting
/// `tnear < t <= tmax`. Bit-identical to `intersect_watertight`.
#[inline]
pub fn intersect_lane(block: &Tri4, l: usize, r: &RayPre, tmax: f32) -> Option<LaneHit> {
    let w = &r.w;
    let o = r.org;
    let p = &block.p;
    let (kx, ky, kz) = (w.kx, w.ky, w.kz);
    // a = p0 - org, b = p1 - org, c = p2 - org, per permuted axis.
    let a_x = p[0][kx][l] - o[kx];
    let a_y = p[0][ky][l] - o[ky];
    let a_z = p[0][kz][l] - o[kz];
    let b_x = p[1][kx][l] - o[kx];
    let b_y = p[1][ky][l] - o[ky];
    let b_z = p[1][kz][l] - o[kz];
    let c_x = p[2][kx][l] - o[kx];
    let c_y = p[2][ky][l] - o[ky];
    let c_z = p[2][kz][l] - o[kz];
    let ax = a_x - w.sx * a_z;
    let ay = a_y - w.sy * a_z;
    let bx = b_x - w.sx * b_z;
    let by = b_y - w.sy * b_z;
    let cx = c_x - w.sx * c_z;
    let cy = c_y - w.sy * c_z;
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut ww = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || ww == 0.0 {
        (u, v, ww) = edge_f64(ax, ay, bx, by, cx, cy);
    }
    finish(u, v, ww, w.sz * a_z, w.sz * b_z, w.sz * c_z, r.tnear, tmax)
}

/// Double-precision edge functions for the case where a single-precision one is
/// exactly zero (the paper's fallback, section 3.2).
#[inline]
pub fn edge_f64(ax: f32, ay: f32, bx: f32, by: f32, cx: f32, cy: f32) -> (f32, f32, f32) {
    let (axd, ayd, bxd, byd, cxd, cyd) =
        (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
    ((cxd * byd - cyd * bxd) as f32, (axd * cyd - ayd * cxd) as f32, (bxd * ayd - byd * axd) as f32)
}

/// Sign test, determinant, distance and barycentrics from the edge functions.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn finish(
    u: f32,
    v: f32,
    ww: f32,
    az: f32,
    bz: f32,
    cz: f32,
    tnear: f32,
    tmax: f32,
) -> Option<LaneHit> {
    if (u < 0.0 || v < 0.0 || ww < 0.0) && (u > 0.0 || v > 0.0 || ww > 0.0) {
        return None;
    }
    let det = u + v + ww;
    if det == 0.0 {
        return None;
    }
    let t_scaled = u * az + v * bz + ww * cz;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t > tnear && t <= tmax) {
        return None;
    }
    Some(LaneHit { t, u: v * inv_det, v: ww * inv_det })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::triangle::intersect_watertight;
    use crate::ray::Ray;
    use glam::Vec3;

    #[test]
    fn lane_test_matches_shared_watertight_test_bit_for_bit() {
        let mut s = 0x1234_5678u32;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s as f32 / u32::MAX as f32) * 2.0 - 1.0
        };
        let mut hits = 0;
        for _ in 0..20000 {
            let mut block = Tri4::empty();
            for v in 0..3 {
                for a in 0..3 {
                    block.p[v][a][1] = rnd();
                }
            }
            block.id[1] = 0;
            let (p0, p1, p2) = (block.vertex(0, 1), block.vertex(1, 1), block.vertex(2, 1));
            // Aimed near the centroid: about half the rays hit.
            let org = Vec3::new(rnd(), rnd(), rnd()) * 3.0;
            let aim = (p0 + p1 + p2) / 3.0 + Vec3::new(rnd(), rnd(), rnd()) * 0.3;
            let ray = Ray::new(org, aim - org);
            let pre = RayPre::new(&ray);
            let want = intersect_watertight(ray.org, &pre.w, p0, p1, p2, ray.tnear, ray.tfar);
            let got = intersect_lane(&block, 1, &pre, f32::MAX);
            assert_eq!(want.map(|h| (h.t, h.u, h.v)), got.map(|h| (h.t, h.u, h.v)));
            hits += want.is_some() as usize;
            assert!(intersect_lane(&block, 0, &pre, f32::MAX).is_none());
        }
        assert!(hits > 1000, "too few hits to mean anything: {hits}");
    }

    #[test]
    fn best_breaks_ties_by_id() {
        let mut b = Best::new(10.0);
        b.offer(LaneHit { t: 10.0, u: 0.0, v: 0.0 }, 3);
        assert_eq!(b.id, NO_TRIANGLE, "tfar itself is exclusive");
        b.offer(LaneHit { t: 5.0, u: 0.1, v: 0.2 }, 7);
        b.offer(LaneHit { t: 5.0, u: 0.3, v: 0.4 }, 2);
        b.offer(LaneHit { t: 5.0, u: 0.5, v: 0.6 }, 4);
        assert_eq!((b.t, b.id, b.u), (5.0, 2, 0.3));
    }
}
