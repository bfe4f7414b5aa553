//! SIMD kernels: the BVH's only `unsafe` code.
//!
//! Three kernel sets implement [`Kernels`]: [`Scalar`] (the reference, plain Rust),
//! [`Avx2`] (8 child boxes per instruction for one ray, 4 triangles per instruction,
//! 8 rays per instruction for packets) and [`Avx512`] (as AVX2, but 16 rays per
//! instruction for packet box tests). The AVX kernels can only be constructed through
//! [`Isa::detect`], which checks the CPU at run time, so every `unsafe` call into a
//! `#[target_feature]` function below is justified by the token's existence.
//!
//! The traversal loops themselves live in [`super::traverse`] and [`super::packet`];
//! they are `#[inline(always)]` generics, instantiated here inside `#[target_feature]`
//! functions so that the kernels inline into AVX code.
//!
//! Every kernel performs exactly the scalar reference's IEEE operations (no fused
//! multiply-add, true division), so results are bit-identical; tests check that.
//!
//! AVX-512 intrinsics are stable only from Rust 1.89 (the crate's MSRV is 1.80), so the
//! 16-lane packet kernel sits behind the cargo feature `avx512`; without it the
//! AVX-512 kernel set is not offered and AVX2 is the best one.
#![deny(unsafe_op_in_unsafe_fn)]

use super::node::{Node8, WIDTH};
use super::packet::{
    self, frustum_scalar, open_lanes_scalar, packet_box_scalar, Frustum, Mask, Packet,
};
use super::traverse::{self, node_scalar, Tree, ROBUST_EXIT};
use super::triangle::{intersect_lane, Best, LaneHit, RayPre, Tri4};
use crate::ray::Ray;

/// Box and triangle kernels used by the traversal loops.
pub trait Kernels: Copy {
    /// One ray against the 8 children of `n` (see [`node_scalar`]).
    fn node(self, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]);
    /// One ray against the first `count` triangles of `b`; offers hits to `best`.
    fn block(self, b: &Tri4, count: usize, r: &RayPre, best: &mut Best);
    /// Whether one of the first `count` triangles of `b` is hit at `tnear < t < tfar`.
    fn block_any(self, b: &Tri4, count: usize, r: &RayPre, tfar: f32) -> bool;
    /// A group's interval bounds against the 8 children of `n` (see [`frustum_scalar`]).
    fn frustum(self, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]);
    /// A packet's `active` rays against one box (see [`packet_box_scalar`]).
    fn packet_box(self, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask;
    /// The lanes whose `tfar` still reaches `d` (see [`open_lanes_scalar`]).
    fn open_lanes(self, p: &Packet, d: f32, lanes: Mask) -> Mask;
}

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
}

/// Which kernel set this CPU runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// Plain Rust.
    Scalar,
    /// AVX2 (x86-64).
    Avx2,
    /// AVX-512F (x86-64, cargo feature `avx512`); single-ray paths use the AVX2 kernels.
    Avx512,
}

impl Isa {
    /// The best kernel set the running CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if cfg!(feature = "avx512")
                && std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Scalar
    }

    /// Every kernel set this CPU supports, best last (for tests and benchmarks).
    pub fn available() -> Vec<Isa> {
        let best = Self::detect();
        [Isa::Scalar, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|&i| i as u8 <= best as u8)
            .collect()
    }

    /// The name shown in stats and bench output.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
}

/// Closest hit of one ray with kernel set `isa` (which must come from
/// [`Isa::available`]; an unsupported one falls back to scalar).
pub fn closest(isa: Isa, tree: Tree<'_>, ray: &Ray) -> Best {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(t) => x86::closest(t, tree, ray),
        _ => traverse::closest(Scalar, tree, ray),
    }
}

/// Occlusion of one ray with kernel set `isa`.
pub fn any_hit(isa: Isa, tree: Tree<'_>, ray: &Ray) -> bool {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(t) => x86::any_hit(t, tree, ray),
        _ => traverse::any_hit(Scalar, tree, ray),
    }
}

/// Closest hits of a group of up to 16 rays with kernel set `isa`.
pub fn packet_closest(isa: Isa, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(t) => x86::packet_closest(t, tree, rays, best),
        _ => packet::closest(Scalar, tree, rays, best),
    }
}

/// Occlusion of a group of up to 16 rays with kernel set `isa`.
pub fn packet_any_hit(isa: Isa, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(t) => x86::packet_any_hit(t, tree, rays, out),
        _ => packet::any_hit(Scalar, tree, rays, out),
    }
}

/// Runs one kernel of `isa` on its own (for the SIMD-versus-scalar tests).
pub fn node_kernel(isa: Isa, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx2(k)) => k.node(n, r, tfar),
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx512(k)) => k.node(n, r, tfar),
        _ => Scalar.node(n, r, tfar),
    }
}

/// Runs the group (frustum) node kernel of `isa` on its own (for tests).
pub fn frustum_kernel(isa: Isa, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx2(k)) => k.frustum(n, f, tfar),
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx512(k)) => k.frustum(n, f, tfar),
        _ => Scalar.frustum(n, f, tfar),
    }
}

/// Runs the open-lanes kernel of `isa` on its own (for tests).
pub fn open_lanes_kernel(isa: Isa, p: &Packet, d: f32, lanes: Mask) -> Mask {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx2(k)) => k.open_lanes(p, d, lanes),
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx512(k)) => k.open_lanes(p, d, lanes),
        _ => Scalar.open_lanes(p, d, lanes),
    }
}

/// Runs the block kernel of `isa` on its own (for tests).
pub fn block_kernel(isa: Isa, b: &Tri4, count: usize, r: &RayPre, best: &mut Best) {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx2(k)) => k.block(b, count, r, best),
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx512(k)) => k.block(b, count, r, best),
        _ => Scalar.block(b, count, r, best),
    }
}

/// Runs the packet box kernel of `isa` on its own (for tests).
pub fn packet_box_kernel(isa: Isa, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
    match x86::token(isa) {
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx2(k)) => k.packet_box(p, lo, hi, active),
        #[cfg(target_arch = "x86_64")]
        Some(x86::Token::Avx512(k)) => k.packet_box(p, lo, hi, active),
        _ => Scalar.packet_box(p, lo, hi, active),
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod x86 {
    //! No SIMD kernels off x86-64: everything runs the scalar reference.
    use super::Isa;
    pub enum Token {}
    pub fn token(_: Isa) -> Option<Token> {
        None
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use std::arch::x86_64::*;

    /// Proof that AVX2 was detected on this CPU.
    #[derive(Clone, Copy, Debug)]
    pub struct Avx2Token(());
    /// Proof that AVX-512F (and AVX2) was detected on this CPU.
    #[derive(Clone, Copy, Debug)]
    pub struct Avx512Token(());

    /// A detected kernel set.
    #[derive(Clone, Copy, Debug)]
    pub enum Token {
        Avx2(Avx2Token),
        Avx512(Avx512Token),
    }

    /// The token for `isa` if (and only if) the CPU supports it.
    pub fn token(isa: Isa) -> Option<Token> {
        match isa {
            Isa::Avx512
                if cfg!(feature = "avx512")
                    && is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx2") =>
            {
                Some(Token::Avx512(Avx512Token(())))
            }
            Isa::Avx2 if is_x86_feature_detected!("avx2") => Some(Token::Avx2(Avx2Token(()))),
            _ => None,
        }
    }

    pub fn closest(t: Token, tree: Tree<'_>, ray: &Ray) -> Best {
        match t {
            // SAFETY: a token exists only if `token` detected the feature on this CPU.
            Token::Avx2(k) => unsafe { closest_avx2(k, tree, ray) },
            // SAFETY: as above.
            Token::Avx512(k) => unsafe { closest_avx512(k, tree, ray) },
        }
    }

    pub fn any_hit(t: Token, tree: Tree<'_>, ray: &Ray) -> bool {
        match t {
            // SAFETY: a token exists only if `token` detected the feature on this CPU.
            Token::Avx2(k) => unsafe { any_avx2(k, tree, ray) },
            // SAFETY: as above.
            Token::Avx512(k) => unsafe { any_avx512(k, tree, ray) },
        }
    }

    pub fn packet_closest(t: Token, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
        match t {
            // SAFETY: a token exists only if `token` detected the feature on this CPU.
            Token::Avx2(k) => unsafe { packet_closest_avx2(k, tree, rays, best) },
            // SAFETY: as above.
            Token::Avx512(k) => unsafe { packet_closest_avx512(k, tree, rays, best) },
        }
    }

    pub fn packet_any_hit(t: Token, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
        match t {
            // SAFETY: a token exists only if `token` detected the feature on this CPU.
            Token::Avx2(k) => unsafe { packet_any_avx2(k, tree, rays, out) },
            // SAFETY: as above.
            Token::Avx512(k) => unsafe { packet_any_avx512(k, tree, rays, out) },
        }
    }

    // Traversal loops compiled with the features enabled, so the kernels inline.
    #[target_feature(enable = "avx2")]
    unsafe fn closest_avx2(k: Avx2Token, tree: Tree<'_>, ray: &Ray) -> Best {
        traverse::closest(k, tree, ray)
    }
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn closest_avx512(k: Avx512Token, tree: Tree<'_>, ray: &Ray) -> Best {
        traverse::closest(k, tree, ray)
    }
    #[target_feature(enable = "avx2")]
    unsafe fn any_avx2(k: Avx2Token, tree: Tree<'_>, ray: &Ray) -> bool {
        traverse::any_hit(k, tree, ray)
    }
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn any_avx512(k: Avx512Token, tree: Tree<'_>, ray: &Ray) -> bool {
        traverse::any_hit(k, tree, ray)
    }
    #[target_feature(enable = "avx2")]
    unsafe fn packet_closest_avx2(k: Avx2Token, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
        packet::closest(k, tree, rays, best)
    }
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn packet_closest_avx512(
        k: Avx512Token,
        tree: Tree<'_>,
        rays: &[Ray],
        best: &mut [Best],
    ) {
        packet::closest(k, tree, rays, best)
    }
    #[target_feature(enable = "avx2")]
    unsafe fn packet_any_avx2(k: Avx2Token, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
        packet::any_hit(k, tree, rays, out)
    }
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn packet_any_avx512(k: Avx512Token, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
        packet::any_hit(k, tree, rays, out)
    }

    impl Kernels for Avx2Token {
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
    }

    impl Kernels for Avx512Token {
        #[inline(always)]
        fn node(self, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
            Avx2Token(()).node(n, r, tfar)
        }
        #[inline(always)]
        fn block(self, b: &Tri4, count: usize, r: &RayPre, best: &mut Best) {
            Avx2Token(()).block(b, count, r, best)
        }
        #[inline(always)]
        fn block_any(self, b: &Tri4, count: usize, r: &RayPre, tfar: f32) -> bool {
            Avx2Token(()).block_any(b, count, r, tfar)
        }
        #[inline(always)]
        fn frustum(self, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
            Avx2Token(()).frustum(n, f, tfar)
        }
        #[inline(always)]
        fn packet_box(self, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
            // SAFETY: the token proves AVX-512F is available.
            unsafe { packet_box_avx512(p, lo, hi, active) }
        }
        #[inline(always)]
        fn open_lanes(self, p: &Packet, d: f32, lanes: Mask) -> Mask {
            Avx2Token(()).open_lanes(p, d, lanes)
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
    /// [`frustum_scalar`], same operations).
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
                te = _mm256_max_ps(
                    te,
                    _mm256_min_ps(_mm256_mul_ps(dn, imin), _mm256_mul_ps(dn, imax)),
                );
                tx = _mm256_min_ps(
                    tx,
                    _mm256_max_ps(_mm256_mul_ps(df, imin), _mm256_mul_ps(df, imax)),
                );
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
                _mm_and_ps(
                    _mm_cmpgt_ps(t, _mm_set1_ps(r.tnear)),
                    _mm_cmple_ps(t, _mm_set1_ps(tmax)),
                ),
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

    /// A packet's rays against one box, all 16 rays in one vector.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(feature = "avx512")]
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

    /// Without the `avx512` feature (Rust < 1.89 has no stable AVX-512 intrinsics) the
    /// AVX-512 kernel set runs the AVX2 packet kernel.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(not(feature = "avx512"))]
    #[inline(always)]
    unsafe fn packet_box_avx512(p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
        // SAFETY: AVX-512F CPUs detected by `token` also have AVX2 (checked there).
        unsafe { packet_box_avx2(p, lo, hi, active) }
    }
}
