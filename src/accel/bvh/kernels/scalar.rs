//! The scalar reference kernels: plain Rust, one ray (or lane) at a time. The SIMD
//! kernels must reproduce exactly these IEEE operations (tests compare them).

use super::{Kernels, ROBUST_EXIT};
use crate::accel::bvh::lanes::{lane_range_scalar, Frustum, Mask, Packet, TriLanes};
use crate::accel::bvh::node::{Node8, WIDTH};
use crate::accel::bvh::triangle::{finish, intersect_lane, Best, RayPre, Tri4};
use crate::accel::MAX_PACKET;

/// Scalar reference kernels.
#[derive(Clone, Copy, Debug, Default)]
pub struct Scalar;

impl Kernels for Scalar {
    #[inline(always)]
    fn node(self, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
        node_scalar(n, r, tfar)
    }

    #[inline(always)]
    fn block(self, b: &Tri4, count: usize, r: &RayPre, best: &mut Best) {
        for l in 0..count {
            if let Some(h) = intersect_lane(b, l, r, best.t) {
                best.offer(h, b.id[l]);
            }
        }
    }

    #[inline(always)]
    fn block_any(self, b: &Tri4, count: usize, r: &RayPre, tfar: f32) -> bool {
        (0..count).any(|l| intersect_lane(b, l, r, tfar).is_some_and(|h| h.t < tfar))
    }

    #[inline(always)]
    fn frustum(self, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
        frustum_scalar(n, f, tfar)
    }

    #[inline(always)]
    fn packet_box(self, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
        packet_box_scalar(p, lo, hi, active)
    }

    #[inline(always)]
    fn open_lanes(self, p: &Packet, d: f32, lanes: Mask) -> Mask {
        open_lanes_scalar(p, d, lanes)
    }

    #[inline(always)]
    fn packet_tri(
        self,
        b: &Tri4,
        tri: usize,
        p: &Packet,
        perm: [usize; 3],
        lanes: Mask,
        out: &mut TriLanes,
    ) -> (Mask, Mask) {
        packet_tri_scalar(b, tri, p, perm, lanes, out)
    }

    #[inline(always)]
    fn lane_range(self, x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32) {
        lane_range_scalar(x, mask)
    }

    /// Same work either way in scalar code: always across rays, so the scalar
    /// reference runs (and tests check) the packet path.
    #[inline(always)]
    fn min_tri_lanes(self, _count: usize, _lanes: Mask) -> usize {
        0
    }
}

/// Scalar reference box test of one ray against the 8 children of `n`: bit `c` of the
/// mask is set if child `c`'s box overlaps `[tnear, tfar]`; `dist[c]` is its entry.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // `c` indexes six rows of `n.bounds` in lockstep.
pub fn node_scalar(n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
    let mut mask = 0;
    let mut dist = [0f32; WIDTH];
    for c in 0..WIDTH {
        let tx0 = (n.bounds[r.near[0]][c] - r.org[0]) * r.inv[0];
        let ty0 = (n.bounds[r.near[1]][c] - r.org[1]) * r.inv[1];
        let tz0 = (n.bounds[r.near[2]][c] - r.org[2]) * r.inv[2];
        let tx1 = (n.bounds[r.far[0]][c] - r.org[0]) * r.inv[0];
        let ty1 = (n.bounds[r.far[1]][c] - r.org[1]) * r.inv[1];
        let tz1 = (n.bounds[r.far[2]][c] - r.org[2]) * r.inv[2];
        let te = tx0.max(ty0).max(tz0).max(r.tnear);
        let tx = tx1.min(ty1).min(tz1).min(tfar) * ROBUST_EXIT;
        dist[c] = te;
        if te <= tx {
            mask |= 1 << c;
        }
    }
    (mask, dist)
}

/// Scalar reference test of box `lo..hi` against the rays of `active`: the lanes that
/// hit.
#[inline(always)]
pub fn packet_box_scalar(p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
    let mut mask = 0;
    for l in 0..MAX_PACKET {
        let mut te = p.tnear[l];
        let mut tx = p.tfar[l];
        for a in 0..3 {
            let t0 = (lo[a] - p.o[a][l]) * p.inv[a][l];
            let t1 = (hi[a] - p.o[a][l]) * p.inv[a][l];
            te = te.max(t0.min(t1));
            tx = tx.min(t0.max(t1));
        }
        if active & (1 << l) != 0 && te <= tx * ROBUST_EXIT {
            mask |= 1 << l;
        }
    }
    mask
}

/// Scalar reference: the lanes of `lanes` whose current `tfar` can still reach entry
/// distance `d` (a NaN `d` keeps none).
#[inline(always)]
pub fn open_lanes_scalar(p: &Packet, d: f32, lanes: Mask) -> Mask {
    let mut keep = 0;
    for l in 0..MAX_PACKET {
        if d <= p.tfar[l] * ROBUST_EXIT {
            keep |= 1 << l;
        }
    }
    keep & lanes
}

/// Scalar reference: triangle `tri` of block `b` against the rays of `lanes`, which
/// share the axis permutation `perm = (kx, ky, kz)`: exactly the operations of
/// [`intersect_lane`] with `tmax = p.tfar[l]`, lane by lane. Returns the lanes hit with
/// `tnear < t <= tfar` (results in `out`) and the lanes where an edge function is
/// exactly zero: those need the double-precision fallback and are left to the caller
/// ([`intersect_lane`]), as the single-ray kernels do.
#[inline(always)]
pub fn packet_tri_scalar(
    b: &Tri4,
    tri: usize,
    p: &Packet,
    perm: [usize; 3],
    lanes: Mask,
    out: &mut TriLanes,
) -> (Mask, Mask) {
    let [kx, ky, kz] = perm;
    let q = &b.p;
    let (mut hit, mut edge) = (0, 0);
    for l in 0..MAX_PACKET {
        if lanes & (1 << l) == 0 {
            continue;
        }
        let o = |a: usize| p.o[a][l];
        let a_x = q[0][kx][tri] - o(kx);
        let a_y = q[0][ky][tri] - o(ky);
        let a_z = q[0][kz][tri] - o(kz);
        let b_x = q[1][kx][tri] - o(kx);
        let b_y = q[1][ky][tri] - o(ky);
        let b_z = q[1][kz][tri] - o(kz);
        let c_x = q[2][kx][tri] - o(kx);
        let c_y = q[2][ky][tri] - o(ky);
        let c_z = q[2][kz][tri] - o(kz);
        let (sx, sy, sz) = (p.shear[0][l], p.shear[1][l], p.shear[2][l]);
        let ax = a_x - sx * a_z;
        let ay = a_y - sy * a_z;
        let bx = b_x - sx * b_z;
        let by = b_y - sy * b_z;
        let cx = c_x - sx * c_z;
        let cy = c_y - sy * c_z;
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let ww = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || ww == 0.0 {
            edge |= 1 << l;
            continue;
        }
        if let Some(h) = finish(u, v, ww, sz * a_z, sz * b_z, sz * c_z, p.tnear[l], p.tfar[l]) {
            (out.t[l], out.u[l], out.v[l]) = (h.t, h.u, h.v);
            hit |= 1 << l;
        }
    }
    (hit, edge)
}

/// Scalar reference of the group test of the 8 children of `n`: bit `c` is set when
/// child `c` may be hit by some ray with `t <= tfar`; `dist[c]` is a lower bound of
/// every ray's entry distance.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // `c` indexes six rows of `n.bounds` in lockstep.
pub fn frustum_scalar(n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
    let mut mask = 0;
    let mut dist = [0f32; WIDTH];
    for c in 0..WIDTH {
        let mut te = f.tnear;
        let mut tx = tfar;
        for a in 0..3 {
            if f.mixed[a] {
                continue;
            }
            let dn = n.bounds[f.near[a]][c] - f.o_near[a];
            let df = n.bounds[f.far[a]][c] - f.o_far[a];
            te = te.max((dn * f.imin[a]).min(dn * f.imax[a]));
            tx = tx.min((df * f.imin[a]).max(df * f.imax[a]));
        }
        dist[c] = te;
        if te <= tx * ROBUST_EXIT {
            mask |= 1 << c;
        }
    }
    (mask & n.valid, dist)
}
