//! AVX-512F kernels (x86-64, cargo feature `avx512`: the intrinsics are stable from
//! Rust 1.89): packet box and triangle tests on all 16 rays in one vector; the other
//! kernels are the AVX2 ones. Same IEEE operations as the scalar reference.
#![deny(unsafe_op_in_unsafe_fn)]

use super::avx2::Avx2;
use crate::accel::bvh::kernels::{Kernels, ROBUST_EXIT};
use crate::accel::bvh::lanes::{Frustum, Mask, Packet, TriLanes};
use crate::accel::bvh::node::{Node8, WIDTH};
use crate::accel::bvh::packet;
use crate::accel::bvh::traverse::{self, Tree};
use crate::accel::bvh::triangle::{Best, RayPre, Tri4};
use crate::accel::MAX_PACKET;
use crate::ray::{Ray, RayBlock, BLOCK_LANES};
use std::arch::x86_64::*;

/// The AVX-512 kernel set: a value exists only if the running CPU has AVX-512F and AVX2.
#[derive(Clone, Copy, Debug)]
pub struct Avx512(Avx2);

impl Avx512 {
    /// The kernel set, if this CPU supports AVX-512F (and AVX2).
    pub fn detect() -> Option<Self> {
        let avx2 = Avx2::detect()?;
        is_x86_feature_detected!("avx512f").then_some(Avx512(avx2))
    }
}

entry_points!(Avx512, "avx2,avx512f");

impl Kernels for Avx512 {
    #[inline(always)]
    fn node(self, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
        self.0.node(n, r, tfar)
    }
    #[inline(always)]
    fn block(self, b: &Tri4, count: usize, r: &RayPre, best: &mut Best) {
        self.0.block(b, count, r, best)
    }
    #[inline(always)]
    fn block_any(self, b: &Tri4, count: usize, r: &RayPre, tfar: f32) -> bool {
        self.0.block_any(b, count, r, tfar)
    }
    #[inline(always)]
    fn frustum(self, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
        self.0.frustum(n, f, tfar)
    }
    #[inline(always)]
    fn packet_box(self, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
        // SAFETY: `self` exists only if `detect` found AVX-512F on this CPU.
        unsafe { packet_box_avx512(p, lo, hi, active) }
    }
    #[inline(always)]
    fn open_lanes(self, p: &Packet, d: f32, lanes: Mask) -> Mask {
        self.0.open_lanes(p, d, lanes)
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
        // SAFETY: as in `packet_box`.
        unsafe { packet_tri_avx512(b, tri, p, perm, lanes, out) }
    }
    #[inline(always)]
    fn lane_range(self, x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32) {
        self.0.lane_range(x, mask)
    }
    /// One 16-ray pass per triangle against one 4-wide test per ray.
    #[inline(always)]
    fn min_tri_lanes(self, count: usize, _lanes: Mask) -> usize {
        count
    }
}

/// Triangle `tri` of `b` against all 16 rays of the packet in one vector (the
/// AVX-512 form of [`packet_tri_avx2`], same operations).
///
/// # Safety
/// The CPU must support AVX-512F.
#[clippy::msrv = "1.89"]
#[target_feature(enable = "avx2,avx512f")]
#[inline]
unsafe fn packet_tri_avx512(
    b: &Tri4,
    tri: usize,
    p: &Packet,
    perm: [usize; 3],
    lanes: Mask,
    out: &mut TriLanes,
) -> (Mask, Mask) {
    let [kx, ky, kz] = perm;
    let q = &b.p;
    // SAFETY: AVX-512F is available (caller contract); every load reads and every
    // store writes a whole 16-element array.
    unsafe {
        let ld = |a: &[f32; 16]| _mm512_loadu_ps(a.as_ptr());
        let vx = |v: usize, a: usize| _mm512_set1_ps(q[v][a][tri]);
        let (ox, oy, oz) = (ld(&p.o[kx]), ld(&p.o[ky]), ld(&p.o[kz]));
        let a_x = _mm512_sub_ps(vx(0, kx), ox);
        let a_y = _mm512_sub_ps(vx(0, ky), oy);
        let a_z = _mm512_sub_ps(vx(0, kz), oz);
        let b_x = _mm512_sub_ps(vx(1, kx), ox);
        let b_y = _mm512_sub_ps(vx(1, ky), oy);
        let b_z = _mm512_sub_ps(vx(1, kz), oz);
        let c_x = _mm512_sub_ps(vx(2, kx), ox);
        let c_y = _mm512_sub_ps(vx(2, ky), oy);
        let c_z = _mm512_sub_ps(vx(2, kz), oz);
        let (sx, sy, sz) = (ld(&p.shear[0]), ld(&p.shear[1]), ld(&p.shear[2]));
        let ax = _mm512_sub_ps(a_x, _mm512_mul_ps(sx, a_z));
        let ay = _mm512_sub_ps(a_y, _mm512_mul_ps(sy, a_z));
        let bx = _mm512_sub_ps(b_x, _mm512_mul_ps(sx, b_z));
        let by = _mm512_sub_ps(b_y, _mm512_mul_ps(sy, b_z));
        let cx = _mm512_sub_ps(c_x, _mm512_mul_ps(sx, c_z));
        let cy = _mm512_sub_ps(c_y, _mm512_mul_ps(sy, c_z));
        let u = _mm512_sub_ps(_mm512_mul_ps(cx, by), _mm512_mul_ps(cy, bx));
        let v = _mm512_sub_ps(_mm512_mul_ps(ax, cy), _mm512_mul_ps(ay, cx));
        let ww = _mm512_sub_ps(_mm512_mul_ps(bx, ay), _mm512_mul_ps(by, ax));
        let zero = _mm512_setzero_ps();
        let lt = |x| _mm512_cmp_ps_mask::<_CMP_LT_OQ>(x, zero);
        let gt = |x| _mm512_cmp_ps_mask::<_CMP_GT_OQ>(x, zero);
        let eq = |x| _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(x, zero);
        let neg = lt(u) | lt(v) | lt(ww);
        let pos = gt(u) | gt(v) | gt(ww);
        let on_edge = (eq(u) | eq(v) | eq(ww)) & lanes;
        let det = _mm512_add_ps(_mm512_add_ps(u, v), ww);
        let t_scaled = _mm512_add_ps(
            _mm512_add_ps(
                _mm512_mul_ps(u, _mm512_mul_ps(sz, a_z)),
                _mm512_mul_ps(v, _mm512_mul_ps(sz, b_z)),
            ),
            _mm512_mul_ps(ww, _mm512_mul_ps(sz, c_z)),
        );
        let inv_det = _mm512_div_ps(_mm512_set1_ps(1.0), det);
        let t = _mm512_mul_ps(t_scaled, inv_det);
        let ok = _mm512_cmp_ps_mask::<_CMP_NEQ_OQ>(det, zero)
            & _mm512_cmp_ps_mask::<_CMP_GT_OQ>(t, ld(&p.tnear))
            & _mm512_cmp_ps_mask::<_CMP_LE_OQ>(t, ld(&p.tfar));
        _mm512_storeu_ps(out.t.as_mut_ptr(), t);
        _mm512_storeu_ps(out.u.as_mut_ptr(), _mm512_mul_ps(v, inv_det));
        _mm512_storeu_ps(out.v.as_mut_ptr(), _mm512_mul_ps(ww, inv_det));
        (ok & !(neg & pos) & !on_edge & lanes, on_edge)
    }
}

/// A packet's rays against one box, all 16 rays in one vector.
///
/// # Safety
/// The CPU must support AVX-512F.
#[clippy::msrv = "1.89"]
#[target_feature(enable = "avx2,avx512f")]
#[inline]
unsafe fn packet_box_avx512(p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
    // SAFETY: AVX-512F is available (caller contract); each load reads a whole
    // 16-element array.
    unsafe {
        let ld = |a: &[f32; 16]| _mm512_loadu_ps(a.as_ptr());
        let mut te = ld(&p.tnear);
        let mut tx = ld(&p.tfar);
        for a in 0..3 {
            let o = ld(&p.o[a]);
            let inv = ld(&p.inv[a]);
            let t0 = _mm512_mul_ps(_mm512_sub_ps(_mm512_set1_ps(lo[a]), o), inv);
            let t1 = _mm512_mul_ps(_mm512_sub_ps(_mm512_set1_ps(hi[a]), o), inv);
            te = _mm512_max_ps(te, _mm512_min_ps(t0, t1));
            tx = _mm512_min_ps(tx, _mm512_max_ps(t0, t1));
        }
        let tx = _mm512_mul_ps(tx, _mm512_set1_ps(ROBUST_EXIT));
        _mm512_mask_cmp_ps_mask::<_CMP_LE_OQ>(active, te, tx)
    }
}
