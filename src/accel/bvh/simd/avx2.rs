//! AVX2 kernels (x86-64): 8 child boxes per instruction for one ray, 4 triangles per
//! instruction (SSE lanes), 8 rays per instruction for packets; and the traversal loops
//! compiled with AVX2 enabled so these kernels inline into them. Same IEEE operations
//! as [`crate::accel::bvh::kernels::scalar`], so the same bits.
#![deny(unsafe_op_in_unsafe_fn)]

use crate::accel::bvh::kernels::{Kernels, ROBUST_EXIT};
use crate::accel::bvh::lanes::{Frustum, Mask, Packet, TriLanes};
use crate::accel::bvh::node::{Node8, WIDTH};
use crate::accel::bvh::packet;
use crate::accel::bvh::traverse::{self, Tree};
use crate::accel::bvh::triangle::{intersect_lane, Best, LaneHit, RayPre, Tri4};
use crate::accel::MAX_PACKET;
use crate::ray::{Ray, RayBlock, BLOCK_LANES};
use std::arch::x86_64::*;

/// The AVX2 kernel set: a value exists only if the running CPU has AVX2.
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

impl Avx2 {
    /// The kernel set, if this CPU supports AVX2.
    pub fn detect() -> Option<Self> {
        is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }
}

entry_points!(Avx2, "avx2");

impl Kernels for Avx2 {
    #[inline(always)]
    fn node(self, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
        // SAFETY: the token proves AVX2 is available.
        unsafe { node8_avx2(n, r, tfar) }
    }
    #[inline(always)]
    fn block(self, b: &Tri4, count: usize, r: &RayPre, best: &mut Best) {
        // SAFETY: the token proves AVX2 (and so SSE4.1) is available.
        let (mask, t, u, v) = unsafe { tri4_sse(b, count, r, best.t) };
        offer_lanes(b, mask, &t, &u, &v, best);
    }
    #[inline(always)]
    fn block_any(self, b: &Tri4, count: usize, r: &RayPre, tfar: f32) -> bool {
        // SAFETY: as in `block`.
        let (mask, t, _, _) = unsafe { tri4_sse(b, count, r, tfar) };
        (0..4).any(|l| mask & (1 << l) != 0 && t[l] < tfar)
    }
    #[inline(always)]
    fn frustum(self, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
        // SAFETY: the token proves AVX2 is available.
        unsafe { frustum_avx2(n, f, tfar) }
    }
    #[inline(always)]
    fn packet_box(self, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
        // SAFETY: the token proves AVX2 is available.
        unsafe { packet_box_avx2(p, lo, hi, active) }
    }
    #[inline(always)]
    fn open_lanes(self, p: &Packet, d: f32, lanes: Mask) -> Mask {
        // SAFETY: the token proves AVX2 is available.
        unsafe { open_lanes_avx2(p, d, lanes) }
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
        let (mut hit, mut edge) = (0, 0);
        for h in 0..2 {
            if (lanes >> (8 * h)) & 0xff != 0 {
                // SAFETY: the token proves AVX2 is available; `h < 2`.
                let (a, e) = unsafe { packet_tri_avx2(b, tri, p, perm, h, out) };
                (hit, edge) = (hit | a << (8 * h), edge | e << (8 * h));
            }
        }
        (hit & lanes, edge & lanes)
    }
    #[inline(always)]
    fn lane_range(self, x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32) {
        // SAFETY: the token proves AVX2 is available.
        unsafe { lane_range_avx2(x, mask) }
    }
    /// One 8-ray pass per triangle and occupied half against one 4-wide test per
    /// ray.
    #[inline(always)]
    fn min_tri_lanes(self, count: usize, lanes: Mask) -> usize {
        count * ((lanes & 0xff != 0) as usize + (lanes >> 8 != 0) as usize)
    }
}

#[inline(always)]
fn offer_lanes(b: &Tri4, mask: u32, t: &[f32; 4], u: &[f32; 4], v: &[f32; 4], best: &mut Best) {
    let mut m = mask;
    while m != 0 {
        let l = m.trailing_zeros() as usize;
        m &= m - 1;
        best.offer(LaneHit { t: t[l], u: u[l], v: v[l] }, b.id[l]);
    }
}

/// One ray against 8 child boxes: each slab row is one 8-lane vector.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn node8_avx2(n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
    let mut dist = [0f32; WIDTH];
    // SAFETY: AVX2 is available (caller contract); every load reads one whole
    // [f32; 8] row of `n.bounds` and the store writes all of `dist`.
    let mask = unsafe {
        let row = |i: usize| _mm256_loadu_ps(n.bounds[i].as_ptr());
        let ox = _mm256_set1_ps(r.org[0]);
        let oy = _mm256_set1_ps(r.org[1]);
        let oz = _mm256_set1_ps(r.org[2]);
        let ix = _mm256_set1_ps(r.inv[0]);
        let iy = _mm256_set1_ps(r.inv[1]);
        let iz = _mm256_set1_ps(r.inv[2]);
        let tx0 = _mm256_mul_ps(_mm256_sub_ps(row(r.near[0]), ox), ix);
        let ty0 = _mm256_mul_ps(_mm256_sub_ps(row(r.near[1]), oy), iy);
        let tz0 = _mm256_mul_ps(_mm256_sub_ps(row(r.near[2]), oz), iz);
        let tx1 = _mm256_mul_ps(_mm256_sub_ps(row(r.far[0]), ox), ix);
        let ty1 = _mm256_mul_ps(_mm256_sub_ps(row(r.far[1]), oy), iy);
        let tz1 = _mm256_mul_ps(_mm256_sub_ps(row(r.far[2]), oz), iz);
        let te =
            _mm256_max_ps(_mm256_max_ps(tx0, ty0), _mm256_max_ps(tz0, _mm256_set1_ps(r.tnear)));
        let tx = _mm256_mul_ps(
            _mm256_min_ps(_mm256_min_ps(tx1, ty1), _mm256_min_ps(tz1, _mm256_set1_ps(tfar))),
            _mm256_set1_ps(ROBUST_EXIT),
        );
        _mm256_storeu_ps(dist.as_mut_ptr(), te);
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(te, tx)) as u32
    };
    (mask, dist)
}

/// A group's interval bounds against 8 child boxes (the AVX2 form of
/// [`frustum_scalar`](crate::accel::bvh::kernels::scalar::frustum_scalar), same operations).
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn frustum_avx2(n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
    let mut dist = [0f32; WIDTH];
    // SAFETY: AVX2 is available (caller contract); every load reads one whole
    // [f32; 8] row of `n.bounds` and the store writes all of `dist`.
    let mask = unsafe {
        let mut te = _mm256_set1_ps(f.tnear);
        let mut tx = _mm256_set1_ps(tfar);
        for a in 0..3 {
            if f.mixed[a] {
                continue;
            }
            let imin = _mm256_set1_ps(f.imin[a]);
            let imax = _mm256_set1_ps(f.imax[a]);
            let dn = _mm256_sub_ps(
                _mm256_loadu_ps(n.bounds[f.near[a]].as_ptr()),
                _mm256_set1_ps(f.o_near[a]),
            );
            let df = _mm256_sub_ps(
                _mm256_loadu_ps(n.bounds[f.far[a]].as_ptr()),
                _mm256_set1_ps(f.o_far[a]),
            );
            te = _mm256_max_ps(te, _mm256_min_ps(_mm256_mul_ps(dn, imin), _mm256_mul_ps(dn, imax)));
            tx = _mm256_min_ps(tx, _mm256_max_ps(_mm256_mul_ps(df, imin), _mm256_mul_ps(df, imax)));
        }
        let tx = _mm256_mul_ps(tx, _mm256_set1_ps(ROBUST_EXIT));
        _mm256_storeu_ps(dist.as_mut_ptr(), te);
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(te, tx)) as u32
    };
    (mask & n.valid, dist)
}

/// One ray against the 4 lanes of a triangle block, the watertight test of
/// [`intersect_lane`] lane-parallel. Returns the mask of hit lanes (among the first
/// `count`) with `tnear < t <= tmax`, and `t, u, v` per lane.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn tri4_sse(
    b: &Tri4,
    count: usize,
    r: &RayPre,
    tmax: f32,
) -> (u32, [f32; 4], [f32; 4], [f32; 4]) {
    let w = &r.w;
    let (kx, ky, kz) = (w.kx, w.ky, w.kz);
    let mut to = [0f32; 4];
    let mut uo = [0f32; 4];
    let mut vo = [0f32; 4];
    let valid = (1u32 << count) - 1;
    // SAFETY: AVX2 (which implies SSE4.1) is available (caller contract); every
    // load reads one whole [f32; 4] row of `b.p`, every store writes a whole local
    // [f32; 4].
    let (mut mask, edge) = unsafe {
        let ld = |v: usize, a: usize| _mm_loadu_ps(b.p[v][a].as_ptr());
        let o = |a: usize| _mm_set1_ps(r.org[a]);
        let a_x = _mm_sub_ps(ld(0, kx), o(kx));
        let a_y = _mm_sub_ps(ld(0, ky), o(ky));
        let a_z = _mm_sub_ps(ld(0, kz), o(kz));
        let b_x = _mm_sub_ps(ld(1, kx), o(kx));
        let b_y = _mm_sub_ps(ld(1, ky), o(ky));
        let b_z = _mm_sub_ps(ld(1, kz), o(kz));
        let c_x = _mm_sub_ps(ld(2, kx), o(kx));
        let c_y = _mm_sub_ps(ld(2, ky), o(ky));
        let c_z = _mm_sub_ps(ld(2, kz), o(kz));
        let sx = _mm_set1_ps(w.sx);
        let sy = _mm_set1_ps(w.sy);
        let sz = _mm_set1_ps(w.sz);
        let ax = _mm_sub_ps(a_x, _mm_mul_ps(sx, a_z));
        let ay = _mm_sub_ps(a_y, _mm_mul_ps(sy, a_z));
        let bx = _mm_sub_ps(b_x, _mm_mul_ps(sx, b_z));
        let by = _mm_sub_ps(b_y, _mm_mul_ps(sy, b_z));
        let cx = _mm_sub_ps(c_x, _mm_mul_ps(sx, c_z));
        let cy = _mm_sub_ps(c_y, _mm_mul_ps(sy, c_z));
        let u = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
        let v = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
        let ww = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));
        let zero = _mm_setzero_ps();
        let neg = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)),
            _mm_cmplt_ps(ww, zero),
        );
        let pos = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)),
            _mm_cmpgt_ps(ww, zero),
        );
        let inside = valid & !(_mm_movemask_ps(_mm_and_ps(neg, pos)) as u32);
        let on_edge = _mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(u, zero), _mm_cmpeq_ps(v, zero)),
            _mm_cmpeq_ps(ww, zero),
        );
        // Lanes with a zero edge function need the double-precision fallback, which
        // may change their sign test: they go through the scalar reference.
        let edge = valid & _mm_movemask_ps(on_edge) as u32;
        let det = _mm_add_ps(_mm_add_ps(u, v), ww);
        let t_scaled = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(u, _mm_mul_ps(sz, a_z)), _mm_mul_ps(v, _mm_mul_ps(sz, b_z))),
            _mm_mul_ps(ww, _mm_mul_ps(sz, c_z)),
        );
        let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
        let t = _mm_mul_ps(t_scaled, inv_det);
        let ok = _mm_and_ps(
            _mm_cmpneq_ps(det, zero),
            _mm_and_ps(_mm_cmpgt_ps(t, _mm_set1_ps(r.tnear)), _mm_cmple_ps(t, _mm_set1_ps(tmax))),
        );
        _mm_storeu_ps(to.as_mut_ptr(), t);
        _mm_storeu_ps(uo.as_mut_ptr(), _mm_mul_ps(v, inv_det));
        _mm_storeu_ps(vo.as_mut_ptr(), _mm_mul_ps(ww, inv_det));
        (inside & !edge & _mm_movemask_ps(ok) as u32, edge)
    };
    let mut e = edge;
    while e != 0 {
        let l = e.trailing_zeros() as usize;
        e &= e - 1;
        if let Some(h) = intersect_lane(b, l, r, tmax) {
            (to[l], uo[l], vo[l]) = (h.t, h.u, h.v);
            mask |= 1 << l;
        }
    }
    (mask, to, uo, vo)
}

/// Triangle `tri` of `b` against rays `8h..8h + 8` of the packet, which share the
/// permutation `perm`: [`packet_tri_scalar`](crate::accel::bvh::kernels::scalar::packet_tri_scalar) with 8 rays per vector, same IEEE
/// operations in the same order. Returns `(hit, edge)` masks of the 8 lanes (not
/// yet masked by the active lanes) and writes `t, u, v` of lanes `8h..8h + 8`.
///
/// # Safety
/// The CPU must support AVX2, and `h < 2`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn packet_tri_avx2(
    b: &Tri4,
    tri: usize,
    p: &Packet,
    perm: [usize; 3],
    h: usize,
    out: &mut TriLanes,
) -> (Mask, Mask) {
    let [kx, ky, kz] = perm;
    let q = &b.p;
    // SAFETY: AVX2 is available and `h < 2` (caller contract): every load reads
    // elements `8h..8h + 8` of a 16-element array, every store writes them.
    unsafe {
        let ld = |a: &[f32; 16]| _mm256_loadu_ps(a.as_ptr().add(8 * h));
        let vx = |v: usize, a: usize| _mm256_set1_ps(q[v][a][tri]);
        let (ox, oy, oz) = (ld(&p.o[kx]), ld(&p.o[ky]), ld(&p.o[kz]));
        let a_x = _mm256_sub_ps(vx(0, kx), ox);
        let a_y = _mm256_sub_ps(vx(0, ky), oy);
        let a_z = _mm256_sub_ps(vx(0, kz), oz);
        let b_x = _mm256_sub_ps(vx(1, kx), ox);
        let b_y = _mm256_sub_ps(vx(1, ky), oy);
        let b_z = _mm256_sub_ps(vx(1, kz), oz);
        let c_x = _mm256_sub_ps(vx(2, kx), ox);
        let c_y = _mm256_sub_ps(vx(2, ky), oy);
        let c_z = _mm256_sub_ps(vx(2, kz), oz);
        let (sx, sy, sz) = (ld(&p.shear[0]), ld(&p.shear[1]), ld(&p.shear[2]));
        let ax = _mm256_sub_ps(a_x, _mm256_mul_ps(sx, a_z));
        let ay = _mm256_sub_ps(a_y, _mm256_mul_ps(sy, a_z));
        let bx = _mm256_sub_ps(b_x, _mm256_mul_ps(sx, b_z));
        let by = _mm256_sub_ps(b_y, _mm256_mul_ps(sy, b_z));
        let cx = _mm256_sub_ps(c_x, _mm256_mul_ps(sx, c_z));
        let cy = _mm256_sub_ps(c_y, _mm256_mul_ps(sy, c_z));
        let u = _mm256_sub_ps(_mm256_mul_ps(cx, by), _mm256_mul_ps(cy, bx));
        let v = _mm256_sub_ps(_mm256_mul_ps(ax, cy), _mm256_mul_ps(ay, cx));
        let ww = _mm256_sub_ps(_mm256_mul_ps(bx, ay), _mm256_mul_ps(by, ax));
        let zero = _mm256_setzero_ps();
        let lt = |x| _mm256_cmp_ps::<_CMP_LT_OQ>(x, zero);
        let gt = |x| _mm256_cmp_ps::<_CMP_GT_OQ>(x, zero);
        let eq = |x| _mm256_cmp_ps::<_CMP_EQ_OQ>(x, zero);
        let neg = _mm256_or_ps(_mm256_or_ps(lt(u), lt(v)), lt(ww));
        let pos = _mm256_or_ps(_mm256_or_ps(gt(u), gt(v)), gt(ww));
        let on_edge = _mm256_or_ps(_mm256_or_ps(eq(u), eq(v)), eq(ww));
        let det = _mm256_add_ps(_mm256_add_ps(u, v), ww);
        let t_scaled = _mm256_add_ps(
            _mm256_add_ps(
                _mm256_mul_ps(u, _mm256_mul_ps(sz, a_z)),
                _mm256_mul_ps(v, _mm256_mul_ps(sz, b_z)),
            ),
            _mm256_mul_ps(ww, _mm256_mul_ps(sz, c_z)),
        );
        let inv_det = _mm256_div_ps(_mm256_set1_ps(1.0), det);
        let t = _mm256_mul_ps(t_scaled, inv_det);
        let ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_NEQ_OQ>(det, zero),
            _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GT_OQ>(t, ld(&p.tnear)),
                _mm256_cmp_ps::<_CMP_LE_OQ>(t, ld(&p.tfar)),
            ),
        );
        let hit = _mm256_andnot_ps(_mm256_or_ps(on_edge, _mm256_and_ps(neg, pos)), ok);
        let st = |a: &mut [f32; 16], x| _mm256_storeu_ps(a.as_mut_ptr().add(8 * h), x);
        st(&mut out.t, t);
        st(&mut out.u, _mm256_mul_ps(v, inv_det));
        st(&mut out.v, _mm256_mul_ps(ww, inv_det));
        (_mm256_movemask_ps(hit) as Mask, _mm256_movemask_ps(on_edge) as Mask)
    }
}

/// A packet's rays against one box, 8 rays per vector (two halves).
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn packet_box_avx2(p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
    let mut mask = 0u32;
    for h in 0..2 {
        // SAFETY: AVX2 is available (caller contract); loads touch elements
        // `8h..8h + 8` of 16-element arrays.
        unsafe {
            let ld = |a: &[f32; 16]| _mm256_loadu_ps(a.as_ptr().add(8 * h));
            let mut te = ld(&p.tnear);
            let mut tx = ld(&p.tfar);
            for a in 0..3 {
                let o = ld(&p.o[a]);
                let inv = ld(&p.inv[a]);
                let t0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(lo[a]), o), inv);
                let t1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(hi[a]), o), inv);
                te = _mm256_max_ps(te, _mm256_min_ps(t0, t1));
                tx = _mm256_min_ps(tx, _mm256_max_ps(t0, t1));
            }
            let tx = _mm256_mul_ps(tx, _mm256_set1_ps(ROBUST_EXIT));
            mask |= (_mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(te, tx)) as u32) << (8 * h);
        }
    }
    mask as Mask & active
}

/// The lanes whose `tfar` still reaches `d`, 8 lanes per vector.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn open_lanes_avx2(p: &Packet, d: f32, lanes: Mask) -> Mask {
    // SAFETY: AVX2 is available (caller contract); the loads read elements 0..8 and
    // 8..16 of the 16-element `tfar`.
    let keep = unsafe {
        let dv = _mm256_set1_ps(d);
        let r = _mm256_set1_ps(ROBUST_EXIT);
        let lo = _mm256_mul_ps(_mm256_loadu_ps(p.tfar.as_ptr()), r);
        let hi = _mm256_mul_ps(_mm256_loadu_ps(p.tfar.as_ptr().add(8)), r);
        let a = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(dv, lo)) as u32;
        let b = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(dv, hi)) as u32;
        a | (b << 8)
    };
    keep as Mask & lanes
}

/// Smallest and largest of `x` over the lanes of `mask`, NaN lanes skipped: both
/// halves blended with `+inf` / `-inf` where a lane does not count, then a horizontal
/// `min` / `max` ([`lane_range_scalar`](crate::accel::bvh::lanes::lane_range_scalar)'s
/// values: min and max of the same set are exact in any order).
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn lane_range_avx2(x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32) {
    // SAFETY: AVX2 is available (caller contract); the loads read elements 0..8 and
    // 8..16 of the 16-element `x`.
    unsafe {
        let m = _mm256_set1_epi32(mask as i32);
        // Lanes that count: mask bit set and not NaN.
        let on = |bits: __m256i, v: __m256| {
            let lane = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(m, bits), bits));
            _mm256_and_ps(lane, _mm256_cmp_ps::<_CMP_ORD_Q>(v, v))
        };
        let a = _mm256_loadu_ps(x.as_ptr());
        let b = _mm256_loadu_ps(x.as_ptr().add(8));
        let ona = on(_mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128), a);
        let onb = on(_mm256_setr_epi32(256, 512, 1024, 2048, 4096, 8192, 16384, 32768), b);
        let inf = _mm256_set1_ps(f32::INFINITY);
        let ninf = _mm256_set1_ps(f32::NEG_INFINITY);
        let lo = _mm256_min_ps(_mm256_blendv_ps(inf, a, ona), _mm256_blendv_ps(inf, b, onb));
        let hi = _mm256_max_ps(_mm256_blendv_ps(ninf, a, ona), _mm256_blendv_ps(ninf, b, onb));
        // 8 -> 4 -> 2 -> 1 lanes.
        let lo = _mm_min_ps(_mm256_castps256_ps128(lo), _mm256_extractf128_ps::<1>(lo));
        let hi = _mm_max_ps(_mm256_castps256_ps128(hi), _mm256_extractf128_ps::<1>(hi));
        let lo = _mm_min_ps(lo, _mm_movehl_ps(lo, lo));
        let hi = _mm_max_ps(hi, _mm_movehl_ps(hi, hi));
        let lo = _mm_min_ss(lo, _mm_shuffle_ps::<1>(lo, lo));
        let hi = _mm_max_ss(hi, _mm_shuffle_ps::<1>(hi, hi));
        (_mm_cvtss_f32(lo), _mm_cvtss_f32(hi))
    }
}
