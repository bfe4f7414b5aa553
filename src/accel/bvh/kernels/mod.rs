//! The box and triangle kernels the traversal loops ([`super::traverse`],
//! [`super::packet`]) are generic over, and the scalar reference set ([`scalar`]).
//! The SIMD sets in [`super::simd`] implement the same trait with the same IEEE
//! operations, so every set gives bit-identical results.
//!
//! Dependencies point one way: node, triangle and lane data <- kernels <- traversal
//! loops <- [`super::simd`] (which instantiates the loops with each kernel set).

pub mod scalar;

use super::lanes::{Frustum, Mask, Packet, TriLanes};
use super::node::{Node8, WIDTH};
use super::triangle::{Best, RayPre, Tri4};
use crate::accel::MAX_PACKET;

pub use scalar::Scalar;

/// Slab exits are scaled by this to keep box tests conservative under rounding
/// (Ize 2013, "Robust BVH Ray Traversal", JCGT 2(2): `1 + 2 gamma(3)`).
pub const ROBUST_EXIT: f32 = 1.0 + 3.0 * f32::EPSILON;

/// Box and triangle kernels used by the traversal loops.
pub trait Kernels: Copy {
    /// One ray against the 8 children of `n` (see [`scalar::node_scalar`]).
    fn node(self, n: &Node8, r: &RayPre, tfar: f32) -> (u32, [f32; WIDTH]);
    /// One ray against the first `count` triangles of `b`; offers hits to `best`.
    fn block(self, b: &Tri4, count: usize, r: &RayPre, best: &mut Best);
    /// Whether one of the first `count` triangles of `b` is hit at `tnear < t < tfar`.
    fn block_any(self, b: &Tri4, count: usize, r: &RayPre, tfar: f32) -> bool;
    /// A group's interval bounds against the 8 children of `n` (see [`scalar::frustum_scalar`]).
    fn frustum(self, n: &Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]);
    /// A packet's `active` rays against one box (see [`scalar::packet_box_scalar`]).
    fn packet_box(self, p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> Mask;
    /// The lanes whose `tfar` still reaches `d` (see [`scalar::open_lanes_scalar`]).
    fn open_lanes(self, p: &Packet, d: f32, lanes: Mask) -> Mask;
    /// Triangle `tri` of `b` against the packet's rays of `lanes` sharing `perm`
    /// (see [`scalar::packet_tri_scalar`]): `(hit lanes, edge lanes)`.
    fn packet_tri(
        self,
        b: &Tri4,
        tri: usize,
        p: &Packet,
        perm: [usize; 3],
        lanes: Mask,
        out: &mut TriLanes,
    ) -> (Mask, Mask);
    /// Smallest and largest of `x` over the lanes of `mask`, NaN lanes skipped;
    /// `(+inf, -inf)` for none (see [`super::lanes::lane_range_scalar`]).
    fn lane_range(self, x: &[f32; MAX_PACKET], mask: Mask) -> (f32, f32);
    /// Fewest active rays for which testing the `count` triangles of a leaf across
    /// rays (one [`Kernels::packet_tri`] per triangle) is cheaper than one
    /// [`Kernels::block`] per ray.
    fn min_tri_lanes(self, count: usize, lanes: Mask) -> usize;
}
