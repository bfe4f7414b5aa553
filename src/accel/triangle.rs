//! Watertight ray/triangle intersection (Woop, Benthin, Wald 2013,
//! "Watertight Ray/Triangle Intersection", JCGT 2(1)).
//!
//! Shared by the brute-force reference and the BVH so that both agree with Embree's
//! robust mode on shared edges: a ray through an edge hits exactly one of its triangles
//! (or both, never neither).

use glam::Vec3;

/// Per-ray precomputation of the watertight test: the axis permutation and shear.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    /// Index of the dominant direction axis (becomes z).
    pub kz: usize,
    /// Other two axes, ordered to keep the winding.
    pub kx: usize,
    /// See `kx`.
    pub ky: usize,
    /// Shear constants.
    pub sx: f32,
    /// See `sx`.
    pub sy: f32,
    /// See `sx`.
    pub sz: f32,
}

impl WatertightRay {
    /// Precomputes the permutation and shear for direction `dir`.
    pub fn new(dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let dz = dir[kz];
        Self { kz, kx, ky, sx: dir[kx] / dz, sy: dir[ky] / dz, sz: 1.0 / dz }
    }
}

/// Result of a ray/triangle test: distance and Embree-convention barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Weight of vertex 1.
    pub u: f32,
    /// Weight of vertex 2.
    pub v: f32,
}

/// Intersects ray `org + t dir` (with precomputed `w = WatertightRay::new(dir)`) with
/// triangle `(p0, p1, p2)`, accepting `t` in `(tnear, tfar)`; both sides count.
#[inline]
pub fn intersect_watertight(
    org: Vec3,
    w: &WatertightRay,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
    tnear: f32,
    tfar: f32,
) -> Option<TriangleHit> {
    let a = p0 - org;
    let b = p1 - org;
    let c = p2 - org;
    let ax = a[w.kx] - w.sx * a[w.kz];
    let ay = a[w.ky] - w.sy * a[w.kz];
    let bx = b[w.kx] - w.sx * b[w.kz];
    let by = b[w.ky] - w.sy * b[w.kz];
    let cx = c[w.kx] - w.sx * c[w.kz];
    let cy = c[w.ky] - w.sy * c[w.kz];
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut ww = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || ww == 0.0 {
        // Fall back to double precision on edges, as the paper recommends.
        let (axd, ayd, bxd, byd, cxd, cyd) =
            (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
        u = (cxd * byd - cyd * bxd) as f32;
        v = (axd * cyd - ayd * cxd) as f32;
        ww = (bxd * ayd - byd * axd) as f32;
    }
    if (u < 0.0 || v < 0.0 || ww < 0.0) && (u > 0.0 || v > 0.0 || ww > 0.0) {
        return None;
    }
    let det = u + v + ww;
    if det == 0.0 {
        return None;
    }
    let az = w.sz * a[w.kz];
    let bz = w.sz * b[w.kz];
    let cz = w.sz * c[w.kz];
    let t_scaled = u * az + v * bz + ww * cz;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t > tnear && t < tfar) {
        return None;
    }
    // u weights p0 in the paper's notation; Embree's u weights p1, v weights p2.
    Some(TriangleHit { t, u: v * inv_det, v: ww * inv_det })
}
