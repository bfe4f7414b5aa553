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

use super::node::{is_leaf, leaf_parts, ChildRef, WIDTH};
use super::simd::Kernels;
use super::traverse::{Stack, Tree, ROBUST_EXIT};
use super::triangle::{safe_rcp, Best, RayPre};
use crate::accel::MAX_PACKET;
use crate::ray::Ray;

/// Lane mask of a packet.
pub type Mask = u16;

/// Up to 16 rays, structure-of-arrays, for box tests over rays.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Packet {
    /// Origins `o[axis][lane]`.
    pub o: [[f32; MAX_PACKET]; 3],
    /// Safe reciprocal directions `inv[axis][lane]`.
    pub inv: [[f32; MAX_PACKET]; 3],
    /// Lower bounds of the ray intervals.
    pub tnear: [f32; MAX_PACKET],
    /// Upper bounds: the current closest hit (or `-inf` for finished any-hit rays).
    pub tfar: [f32; MAX_PACKET],
}

impl Packet {
    /// Packs `rays` (at most 16); lanes past the end and rays with an empty interval
    /// are inactive. Returns the packet and its active mask.
    pub fn new(rays: &[Ray]) -> (Self, Mask) {
        let mut p = Packet {
            o: [[0.0; MAX_PACKET]; 3],
            inv: [[1.0; MAX_PACKET]; 3],
            tnear: [1.0; MAX_PACKET],
            tfar: [f32::NEG_INFINITY; MAX_PACKET],
        };
        let mut active = 0;
        for (l, r) in rays.iter().enumerate().take(MAX_PACKET) {
            let d = r.dir.to_array();
            let o = r.org.to_array();
            for a in 0..3 {
                p.o[a][l] = o[a];
                p.inv[a][l] = safe_rcp(d[a]);
            }
            p.tnear[l] = r.tnear;
            p.tfar[l] = r.tfar;
            if r.tnear <= r.tfar {
                active |= 1 << l;
            }
        }
        (p, active)
    }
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

/// Interval bounds of a group's rays, per axis, for [`frustum_scalar`].
#[derive(Clone, Copy, Debug)]
pub struct Frustum {
    /// Row of the node bounds holding each axis's near plane (for the group's sign).
    pub near: [usize; 3],
    /// Row holding the far plane.
    pub far: [usize; 3],
    /// Origin bound that minimises the near distance (`max o` for positive directions).
    pub o_near: [f32; 3],
    /// Origin bound that maximises the far distance.
    pub o_far: [f32; 3],
    /// Smallest and largest reciprocal direction.
    pub imin: [f32; 3],
    /// See `imin`.
    pub imax: [f32; 3],
    /// Axes whose direction signs differ within the group: they do not cull.
    pub mixed: [bool; 3],
    /// Smallest `tnear` of the group.
    pub tnear: f32,
}

impl Frustum {
    /// Bounds the rays of `active` in `p` (at least one).
    pub fn new(p: &Packet, active: Mask) -> Self {
        let mut f = Frustum {
            near: [0, 1, 2],
            far: [3, 4, 5],
            o_near: [0.0; 3],
            o_far: [0.0; 3],
            imin: [f32::INFINITY; 3],
            imax: [f32::NEG_INFINITY; 3],
            mixed: [false; 3],
            tnear: f32::INFINITY,
        };
        let mut omin = [f32::INFINITY; 3];
        let mut omax = [f32::NEG_INFINITY; 3];
        let mut m = active;
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            for a in 0..3 {
                omin[a] = omin[a].min(p.o[a][l]);
                omax[a] = omax[a].max(p.o[a][l]);
                f.imin[a] = f.imin[a].min(p.inv[a][l]);
                f.imax[a] = f.imax[a].max(p.inv[a][l]);
            }
            f.tnear = f.tnear.min(p.tnear[l]);
        }
        for a in 0..3 {
            if f.imin[a] >= 0.0 {
                // (lo - o) * inv is smallest at o = max o; (hi - o) * inv largest at min o.
                (f.near[a], f.far[a], f.o_near[a], f.o_far[a]) = (a, a + 3, omax[a], omin[a]);
            } else if f.imax[a] < 0.0 {
                (f.near[a], f.far[a], f.o_near[a], f.o_far[a]) = (a + 3, a, omin[a], omax[a]);
            } else {
                f.mixed[a] = true;
            }
        }
        f
    }
}

/// Scalar reference of the group test of the 8 children of `n`: bit `c` is set when
/// child `c` may be hit by some ray with `t <= tfar`; `dist[c]` is a lower bound of
/// every ray's entry distance.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // `c` indexes six rows of `n.bounds` in lockstep.
pub fn frustum_scalar(n: &super::node::Node8, f: &Frustum, tfar: f32) -> (u32, [f32; WIDTH]) {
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

/// Largest current `tfar` among the lanes of `mask`.
#[inline(always)]
fn max_tfar(p: &Packet, mask: Mask) -> f32 {
    let mut t = f32::NEG_INFINITY;
    let mut m = mask;
    while m != 0 {
        let l = m.trailing_zeros() as usize;
        m &= m - 1;
        t = t.max(p.tfar[l]);
    }
    t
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
    let f = Frustum::new(p, active);
    // Largest tfar of the active rays: the frustum's far bound, refreshed after leaves.
    let mut tfar = max_tfar(p, active);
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
            tfar = max_tfar(p, active);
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
    if tree.nodes.is_empty() || active == 0 {
        return;
    }
    let mut pre = [None; MAX_PACKET];
    walk(k, tree, &mut p, active, |p, b, count, lanes| {
        let blk = &tree.blocks[b];
        let mut m = lanes;
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            let r = pre[l].get_or_insert_with(|| RayPre::new(&rays[l]));
            let before = best[l].id;
            k.block(blk, count, r, &mut best[l]);
            if best[l].id != before {
                best[l].block = b as u32;
                p.tfar[l] = best[l].t;
            }
        }
        lanes
    });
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
