//! Group traversal for up to 16 coherent rays (a pixel's 5-ray bundle, a 4x4 block of
//! the shared-corner grid): one walk of the tree for the whole group.
//!
//! Inner nodes are culled for the whole group at once with a conservative interval
//! (frustum) test: per axis, the group's origins and reciprocal directions are bounded
//! by intervals and the slab distances by interval arithmetic, so one 8-wide test
//! decides each node for all rays (Reshetov, Soupikov, Hurley 2005 "Multi-level ray
//! tracing algorithm"; Wald, Boulos, Shirley 2007 "Ray tracing deformable scenes using
//! dynamic bounding volume hierarchies", interval culling; Embree's frustum culling of
//! coherent packets). Children that survive are tested per ray (16 rays per SIMD
//! instruction in [`super::simd`]), so each subtree is entered only with the rays whose
//! own box test passes; at a leaf those rays run the single-ray triangle kernel, so
//! every ray's answer is the same `(t, id)` minimum the single-ray path finds.
//!
//! The interval bound is exact under rounding: `round` is monotone and the extremes of
//! `(b - o) * inv` over a box of `(o, inv)` sit at its corners, so the rounded corner
//! products bound every ray's rounded slab distance.

use super::kernels::Kernels;
use super::lanes::Mask;
use super::lanes::{Frustum, Packet, TriLanes};
use super::node::{is_leaf, leaf_parts, ChildRef, WIDTH};
use super::traverse::{Stack, Tree};
use super::triangle::{intersect_lane, Best, LaneHit, RayPre};
use crate::accel::MAX_PACKET;
use crate::ray::{Ray, RayBlock, BLOCK_LANES};

/// Largest current `tfar` among the lanes of `mask`.
#[inline(always)]
fn max_tfar<K: Kernels>(k: K, p: &Packet, mask: Mask) -> f32 {
    k.lane_range(&p.tfar, mask).1
}

/// The group's interval bounds ([`Frustum::new`]'s values) with the kernels'
/// reductions.
#[inline(always)]
fn frustum<K: Kernels>(k: K, p: &Packet, active: Mask) -> Frustum {
    let r = |x: &[f32; MAX_PACKET]| k.lane_range(x, active);
    let o = [r(&p.o[0]), r(&p.o[1]), r(&p.o[2])];
    let inv = [r(&p.inv[0]), r(&p.inv[1]), r(&p.inv[2])];
    Frustum::from_ranges(o, inv, r(&p.tnear).0)
}

/// A pending subtree: its reference, the rays whose own box test hit it, and the
/// smallest entry distance among them.
#[derive(Clone, Copy)]
struct Entry {
    r: ChildRef,
    lanes: Mask,
    dist: f32,
}

const NO_ENTRY: Entry = Entry { r: 0, lanes: 0, dist: 0.0 };

/// Walks the tree for the group. At each node the frustum test culls children for the
/// whole group with one 8-wide test; each surviving child is then tested per ray (16
/// rays per instruction), so a subtree is entered only with the rays that really hit
/// its box. `leaf(packet, block, count, lanes)` returns the lanes still active (any-hit
/// rays drop out when blocked).
#[inline(always)]
fn walk<K: Kernels>(
    k: K,
    tree: Tree<'_>,
    p: &mut Packet,
    mut active: Mask,
    mut leaf: impl FnMut(&mut Packet, usize, usize, Mask) -> Mask,
) {
    let f = frustum(k, p, active);
    // Largest tfar of the active rays: the frustum's far bound, refreshed after leaves.
    let mut tfar = max_tfar(k, p, active);
    let mut stack = Stack::new(NO_ENTRY);
    let mut cur = Entry { r: 0, lanes: active, dist: 0.0 };
    loop {
        if !is_leaf(cur.r) {
            let n = &tree.nodes[cur.r as usize];
            let (mut mask, fdist) = k.frustum(n, &f, tfar);
            let mut buf = [NO_ENTRY; WIDTH];
            let mut len = 0;
            while mask != 0 {
                let c = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (lo, hi) = n.child_box(c);
                let lanes = k.packet_box(p, lo, hi, cur.lanes);
                if lanes == 0 {
                    continue;
                }
                // The frustum entry bounds every ray's entry from below: a safe key for
                // ordering and for culling on pop.
                let e = Entry { r: n.child[c], lanes, dist: fdist[c] };
                let mut i = len;
                while i > 0 && buf[i - 1].dist > e.dist {
                    buf[i] = buf[i - 1];
                    i -= 1;
                }
                buf[i] = e;
                len += 1;
            }
            if len > 0 {
                for &e in buf[1..len].iter().rev() {
                    stack.push(e);
                }
                cur = buf[0];
                continue;
            }
        } else {
            let (b, count) = leaf_parts(cur.r);
            active = leaf(p, b, count, cur.lanes) | (active & !cur.lanes);
            if active == 0 {
                return;
            }
            tfar = max_tfar(k, p, active);
        }
        loop {
            let Some(e) = stack.pop() else {
                return;
            };
            let lanes = k.open_lanes(p, e.dist, e.lanes & active);
            if lanes != 0 {
                cur = Entry { lanes, ..e };
                break;
            }
        }
    }
}

/// Closest hits of up to 16 rays; `best[l]` receives lane `l`'s result.
#[inline(always)]
pub fn closest<K: Kernels>(k: K, tree: Tree<'_>, rays: &[Ray], best: &mut [Best]) {
    let n = rays.len().min(MAX_PACKET);
    for (b, r) in best.iter_mut().zip(&rays[..n]) {
        *b = Best::new(r.tfar);
    }
    let (mut p, active) = Packet::new(&rays[..n]);
    closest_packet(k, tree, &mut p, active, |l| rays[l], best);
}

/// Closest hits of the 16 rays of a structure-of-arrays block (the renderer's
/// shared-corner grid): the packet is filled by whole-array copies, and a lane's
/// [`Ray`] is assembled only where a leaf needs the single-ray test.
#[inline(always)]
pub fn closest_block<K: Kernels>(
    k: K,
    tree: Tree<'_>,
    block: &RayBlock,
    best: &mut [Best; BLOCK_LANES],
) {
    for (b, &t) in best.iter_mut().zip(&block.tfar) {
        *b = Best::new(t);
    }
    let (mut p, active) = Packet::from_block(block);
    closest_packet(k, tree, &mut p, active, |l| block.get(l), best);
}

/// The closest-hit walk of packet `p` (lanes `active`); `ray(l)` is lane `l`'s ray
/// for the single-ray fallbacks; `best` was initialised from the rays' `tfar`.
#[inline(always)]
fn closest_packet<K: Kernels>(
    k: K,
    tree: Tree<'_>,
    p: &mut Packet,
    active: Mask,
    ray: impl Fn(usize) -> Ray,
    best: &mut [Best],
) {
    if tree.nodes.is_empty() || active == 0 {
        return;
    }
    let mut pre = [None; MAX_PACKET];
    let mut out = TriLanes::new();
    let perm = p.perm;
    walk(k, tree, p, active, |p, b, count, lanes| {
        let blk = &tree.blocks[b];
        match perm {
            // Enough rays for the lane-parallel test to beat one 4-triangle test per ray.
            Some(perm) if lanes.count_ones() as usize >= k.min_tri_lanes(count, lanes) => {
                for tri in 0..count {
                    let (hit, edge) = k.packet_tri(blk, tri, p, perm, lanes, &mut out);
                    let id = blk.id[tri];
                    let mut m = hit;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let h = LaneHit { t: out.t[l], u: out.u[l], v: out.v[l] };
                        offer(&mut best[l], p, l, b, h, id);
                    }
                    let mut m = edge;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let r = pre[l].get_or_insert_with(|| RayPre::new(&ray(l)));
                        if let Some(h) = intersect_lane(blk, tri, r, best[l].t) {
                            offer(&mut best[l], p, l, b, h, id);
                        }
                    }
                }
            }
            _ => {
                let mut m = lanes;
                while m != 0 {
                    let l = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let r = pre[l].get_or_insert_with(|| RayPre::new(&ray(l)));
                    let before = best[l].id;
                    k.block(blk, count, r, &mut best[l]);
                    if best[l].id != before {
                        best[l].block = b as u32;
                        p.tfar[l] = best[l].t;
                    }
                }
            }
        }
        lanes
    });
}

/// Offers hit `h` of triangle `id` (in block `b`) to lane `l`, keeping the packet's
/// `tfar` equal to the lane's best distance.
#[inline(always)]
fn offer(best: &mut Best, p: &mut Packet, l: usize, b: usize, h: LaneHit, id: u32) {
    let before = best.id;
    best.offer(h, id);
    if best.id != before {
        best.block = b as u32;
        p.tfar[l] = best.t;
    }
}

/// Occlusion of up to 16 rays; `out[l]` is set for each blocked lane.
#[inline(always)]
pub fn any_hit<K: Kernels>(k: K, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
    let n = rays.len().min(MAX_PACKET);
    out[..n].fill(false);
    let (mut p, active) = Packet::new(&rays[..n]);
    if tree.nodes.is_empty() || active == 0 {
        return;
    }
    let mut pre = [None; MAX_PACKET];
    walk(k, tree, &mut p, active, |p, b, count, lanes| {
        let blk = &tree.blocks[b];
        let mut still = lanes;
        let mut m = lanes;
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            let r = pre[l].get_or_insert_with(|| RayPre::new(&rays[l]));
            if k.block_any(blk, count, r, rays[l].tfar) {
                out[l] = true;
                still &= !(1 << l);
                // A finished ray fails every later box test.
                p.tfar[l] = f32::NEG_INFINITY;
            }
        }
        still
    });
}
