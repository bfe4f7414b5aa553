//! SIMD kernel sets and the choice between them at run time.
//!
//! Three kernel sets implement [`Kernels`]: [`Scalar`] (the reference, plain Rust, in
//! [`super::kernels`]), [`avx2`] (8 child boxes per instruction for one ray, 4 triangles
//! per instruction, 8 rays per instruction for packets) and `avx512` (as AVX2, but 16
//! rays per instruction for packet box and triangle tests). The per-ISA files are the
//! BVH's only `unsafe` code (`#[allow(unsafe_code)]` on those two modules alone, under
//! the crate's `#![deny(unsafe_code)]`): their kernel sets can only be constructed by
//! `detect`, which checks the CPU at run time, so every `unsafe` call into a
//! `#[target_feature]` function is justified by the token's existence.
//!
//! The traversal loops live in [`super::traverse`] and [`super::packet`]; they are
//! `#[inline(always)]` generics over [`Kernels`], instantiated in the ISA files inside
//! `#[target_feature]` functions so that the kernels inline into AVX code. This module
//! only dispatches: [`Isa`] names a set, the entry points run it.
//!
//! Every kernel performs exactly the scalar reference's IEEE operations (no fused
//! multiply-add, true division), so results are bit-identical; tests check that.
//!
//! AVX-512 intrinsics are stable only from Rust 1.89 (the crate's MSRV is 1.80), so the
//! 16-lane packet kernels sit behind the cargo feature `avx512`; without it the
//! AVX-512 kernel set is not offered and AVX2 is the best one.

/// Defines for kernel set `$set` (a detected-CPU token implementing [`Kernels`]) the
/// four traversal entry points as safe methods, each running the generic loop inside a
/// `#[target_feature(enable = $features)]` function so that the kernels inline into
/// it. Expanded only in the ISA files, whose `unsafe` it is; names resolve there.
macro_rules! entry_points {
    ($set:ident, $features:literal) => {
        impl $set {
            /// [`traverse::closest`] with these kernels.
            pub fn closest(self, tree: Tree<'_>, ray: &Ray) -> Best {
                #[target_feature(enable = $features)]
                unsafe fn run(k: $set, tree: Tree<'_>, ray: &Ray) -> Best {
                    traverse::closest(k, tree, ray)
                }
                // SAFETY: a `$set` exists only if its `detect` found `$features` on this CPU.
                unsafe { run(self, tree, ray) }
            }

            /// [`traverse::any_hit`] with these kernels.
            pub fn any_hit(self, tree: Tree<'_>, ray: &Ray) -> bool {
                #[target_feature(enable = $features)]
                unsafe fn run(k: $set, tree: Tree<'_>, ray: &Ray) -> bool {
                    traverse::any_hit(k, tree, ray)
                }
                // SAFETY: as in `closest`.
                unsafe { run(self, tree, ray) }
            }

            /// [`packet::closest`] with these kernels.
            pub fn packet_closest(self, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
                #[target_feature(enable = $features)]
                unsafe fn run(k: $set, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
                    packet::closest(k, tree, rays, best)
                }
                // SAFETY: as in `closest`.
                unsafe { run(self, tree, rays, best) }
            }

            /// [`packet::closest_block`] with these kernels.
            pub fn packet_closest_block(
                self,
                tree: Tree<'_>,
                block: &RayBlock,
                best: &mut [Best; BLOCK_LANES],
            ) {
                #[target_feature(enable = $features)]
                unsafe fn run(
                    k: $set,
                    tree: Tree<'_>,
                    block: &RayBlock,
                    best: &mut [Best; BLOCK_LANES],
                ) {
                    packet::closest_block(k, tree, block, best)
                }
                // SAFETY: as in `closest`.
                unsafe { run(self, tree, block, best) }
            }

            /// [`packet::any_hit`] with these kernels.
            pub fn packet_any_hit(self, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
                #[target_feature(enable = $features)]
                unsafe fn run(k: $set, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
                    packet::any_hit(k, tree, rays, out)
                }
                // SAFETY: as in `closest`.
                unsafe { run(self, tree, rays, out) }
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)] // AVX2 intrinsics; every unsafe block has its SAFETY line.
pub mod avx2;
#[cfg(all(target_arch = "x86_64", feature = "avx512"))]
#[allow(unsafe_code)] // AVX-512 intrinsics; every unsafe block has its SAFETY line.
pub mod avx512;

pub use super::kernels::Kernels;
use super::kernels::Scalar;
use super::lanes::{Frustum, Mask, Packet, TriLanes};
use super::node::{Node8, WIDTH};
use super::triangle::{Best, RayPre, Tri4};
use super::{packet, traverse, traverse::Tree};
use crate::accel::MAX_PACKET;
use crate::ray::{Ray, RayBlock, BLOCK_LANES};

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
        [Isa::Avx512, Isa::Avx2].into_iter().find(|&i| token(i).is_some()).unwrap_or(Isa::Scalar)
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

/// A detected SIMD kernel set (no variants off x86-64).
#[derive(Clone, Copy, Debug)]
enum Token {
    #[cfg(target_arch = "x86_64")]
    Avx2(avx2::Avx2),
    #[cfg(all(target_arch = "x86_64", feature = "avx512"))]
    Avx512(avx512::Avx512),
}

/// The kernel set for `isa` if (and only if) the CPU supports it.
fn token(isa: Isa) -> Option<Token> {
    match isa {
        #[cfg(all(target_arch = "x86_64", feature = "avx512"))]
        Isa::Avx512 => avx512::Avx512::detect().map(Token::Avx512),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => avx2::Avx2::detect().map(Token::Avx2),
        _ => None,
    }
}

/// Runs `$simd` with `$k` bound to the detected kernel set of `$isa`, else `$scalar`
/// (by default `$simd` with the scalar set).
macro_rules! dispatch {
    ($isa:expr, |$k:ident| $simd:expr, $scalar:expr) => {
        match token($isa) {
            #[cfg(target_arch = "x86_64")]
            Some(Token::Avx2($k)) => $simd,
            #[cfg(all(target_arch = "x86_64", feature = "avx512"))]
            Some(Token::Avx512($k)) => $simd,
            _ => $scalar,
        }
    };
    ($isa:expr, |$k:ident| $body:expr) => {
        dispatch!($isa, |$k| $body, {
            let $k = Scalar;
            $body
        })
    };
}

/// Closest hit of one ray with kernel set `isa` (which must come from
/// [`Isa::available`]; an unsupported one falls back to scalar).
pub fn closest(isa: Isa, tree: Tree<'_>, ray: &Ray) -> Best {
    dispatch!(isa, |k| k.closest(tree, ray), traverse::closest(Scalar, tree, ray))
}

/// Occlusion of one ray with kernel set `isa`.
pub fn any_hit(isa: Isa, tree: Tree<'_>, ray: &Ray) -> bool {
    dispatch!(isa, |k| k.any_hit(tree, ray), traverse::any_hit(Scalar, tree, ray))
}

/// Closest hits of a group of up to 16 rays with kernel set `isa`.
pub fn packet_closest(isa: Isa, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
    dispatch!(
        isa,
        |k| k.packet_closest(tree, rays, best),
        packet::closest(Scalar, tree, rays, best)
    )
}

/// Closest hits of the 16 rays of a structure-of-arrays block with kernel set `isa`.
pub fn packet_closest_block(
    isa: Isa,
    tree: Tree<'_>,
    block: &RayBlock,
    best: &mut [Best; BLOCK_LANES],
) {
    dispatch!(
        isa,
        |k| k.packet_closest_block(tree, block, best),
        packet::closest_block(Scalar, tree, block, best)
    )
}

/// Occlusion of a group of up to 16 rays with kernel set `isa`.
pub fn packet_any_hit(isa: Isa, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
    dispatch!(isa, |k| k.packet_any_hit(tree, rays, out), packet::any_hit(Scalar, tree, rays, out))
}

/// Runs one kernel of `isa` on its own (for the SIMD-versus-scalar tests).
pub fn node_kernel(isa: Isa, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]) {
    dispatch!(isa, |k| k.node(n, r, tfar))
}

/// Runs the group (frustum) node kernel of `isa` on its own (for tests).
pub fn frustum_kernel(isa: Isa, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
    dispatch!(isa, |k| k.frustum(n, f, tfar))
}

/// Runs the open-lanes kernel of `isa` on its own (for tests).
pub fn open_lanes_kernel(isa: Isa, p: &Packet, d: f32, lanes: Mask) -> Mask {
    dispatch!(isa, |k| k.open_lanes(p, d, lanes))
}

/// Runs the masked lane-range kernel of `isa` on its own (for tests).
pub fn lane_range_kernel(isa: Isa, x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32) {
    dispatch!(isa, |k| k.lane_range(x, mask))
}

/// Runs the packet triangle kernel of `isa` on its own (for tests).
pub fn packet_tri_kernel(
    isa: Isa,
    b: &Tri4,
    tri: usize,
    p: &Packet,
    perm: [usize; 3],
    lanes: Mask,
    out: &mut TriLanes,
) -> (Mask, Mask) {
    dispatch!(isa, |k| k.packet_tri(b, tri, p, perm, lanes, out))
}

/// Runs the block kernel of `isa` on its own (for tests).
pub fn block_kernel(isa: Isa, b: &Tri4, count: usize, r: &RayPre, best: &mut Best) {
    dispatch!(isa, |k| k.block(b, count, r, best))
}

/// Runs the packet box kernel of `isa` on its own (for tests).
pub fn packet_box_kernel(isa: Isa, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask {
    dispatch!(isa, |k| k.packet_box(p, lo, hi, active))
}
