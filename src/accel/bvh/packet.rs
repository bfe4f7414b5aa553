//! Group traversal for up to 16 coherent rays (a pixel's 5-ray bundle, a 4x4 block of
//! the shared-corner grid): one walk of the tree for the whole group, each node's
//! children tested against all active rays at once (SIMD over rays in
//! [`super::simd`]), a child visited when any ray hits it and only with the rays that
//! do (Wald, Slusallek, Benthin, Wagner 2001 "Interactive rendering with coherent ray
//! tracing"; Wald, Benthin, Boulos 2008 "Getting rid of packets" for wide nodes).
//!
//! Leaves run the single-ray triangle kernel for each ray of the leaf's mask, so every
//! ray's answer is the same `(t, id)` minimum the single-ray path finds.

use super::node::{is_leaf, leaf_parts, ChildRef, WIDTH};
use super::simd::Kernels;
use super::traverse::{Tree, ROBUST_EXIT, STACK};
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
/// hit and the smallest entry distance among them (`+inf` if none).
#[inline(always)]
pub fn packet_box_scalar(p: &Packet, lo: [f32; 3], hi: [f32; 3], active: Mask) -> (Mask, f32) {
    let mut mask = 0;
    let mut dmin = f32::INFINITY;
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
            dmin = dmin.min(te);
        }
    }
    (mask, dmin)
}

/// Drops the lanes of `mask` whose current `tfar` is already nearer than `d`.
#[inline(always)]
fn still_open(p: &Packet, mut mask: Mask, d: f32) -> Mask {
    let mut m = mask;
    while m != 0 {
        let l = m.trailing_zeros() as usize;
        m &= m - 1;
        // Also drops the lane if `d` is NaN.
        if d.is_nan() || d > p.tfar[l] * ROBUST_EXIT {
            mask &= !(1 << l);
        }
    }
    mask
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
    let mut stack = [(0 as ChildRef, 0 as Mask, 0f32); STACK];
    let mut sp = 0usize;
    let (mut cur, mut mask) = (0 as ChildRef, active);
    loop {
        if !is_leaf(cur) {
            let node = &tree.nodes[cur as usize];
            let mut buf = [(0 as ChildRef, 0 as Mask, 0f32); WIDTH];
            let mut len = 0;
            for c in 0..WIDTH {
                let r = node.child[c];
                if r == super::node::EMPTY {
                    break;
                }
                let (lo, hi) = node.child_box(c);
                let (m, d) = k.packet_box(&p, lo, hi, mask);
                if m != 0 {
                    let mut i = len;
                    while i > 0 && buf[i - 1].2 > d {
                        buf[i] = buf[i - 1];
                        i -= 1;
                    }
                    buf[i] = (r, m, d);
                    len += 1;
                }
            }
            if len > 0 {
                for &e in buf[1..len].iter().rev() {
                    stack[sp] = e;
                    sp += 1;
                }
                (cur, mask) = (buf[0].0, buf[0].1);
                continue;
            }
        } else {
            let (b, count) = leaf_parts(cur);
            let blk = &tree.blocks[b];
            let mut m = mask;
            while m != 0 {
                let l = m.trailing_zeros() as usize;
                m &= m - 1;
                let r = pre[l].get_or_insert_with(|| RayPre::new(&rays[l]));
                let before = best[l].id;
                k.block(blk, count, r, &mut best[l]);
                if best[l].id != before {
                    best[l].block = b as u32;
                }
                p.tfar[l] = best[l].t;
            }
        }
        loop {
            if sp == 0 {
                return;
            }
            sp -= 1;
            let (c, m, d) = stack[sp];
            let m = still_open(&p, m, d);
            if m != 0 {
                (cur, mask) = (c, m);
                break;
            }
        }
    }
}

/// Occlusion of up to 16 rays; `out[l]` is set for each blocked lane.
#[inline(always)]
pub fn any_hit<K: Kernels>(k: K, tree: Tree<'_>, rays: &[Ray], out: &mut [bool]) {
    let n = rays.len().min(MAX_PACKET);
    out[..n].fill(false);
    let (mut p, mut active) = Packet::new(&rays[..n]);
    if tree.nodes.is_empty() || active == 0 {
        return;
    }
    let mut pre = [None; MAX_PACKET];
    let mut stack = [(0 as ChildRef, 0 as Mask); STACK];
    let mut sp = 0usize;
    let (mut cur, mut mask) = (0 as ChildRef, active);
    loop {
        if !is_leaf(cur) {
            let node = &tree.nodes[cur as usize];
            let mut first = None;
            for c in 0..WIDTH {
                let r = node.child[c];
                if r == super::node::EMPTY {
                    break;
                }
                let (lo, hi) = node.child_box(c);
                let (m, _) = k.packet_box(&p, lo, hi, mask);
                if m != 0 {
                    if first.is_none() {
                        first = Some((r, m));
                    } else {
                        stack[sp] = (r, m);
                        sp += 1;
                    }
                }
            }
            if let Some(f) = first {
                (cur, mask) = f;
                continue;
            }
        } else {
            let (b, count) = leaf_parts(cur);
            let blk = &tree.blocks[b];
            let mut m = mask;
            while m != 0 {
                let l = m.trailing_zeros() as usize;
                m &= m - 1;
                let r = pre[l].get_or_insert_with(|| RayPre::new(&rays[l]));
                if k.block_any(blk, count, r, rays[l].tfar) {
                    out[l] = true;
                    active &= !(1 << l);
                    // A finished ray fails every later box test.
                    p.tfar[l] = f32::NEG_INFINITY;
                }
            }
            if active == 0 {
                return;
            }
        }
        loop {
            if sp == 0 {
                return;
            }
            sp -= 1;
            let (c, m) = stack[sp];
            let m = m & active;
            if m != 0 {
                (cur, mask) = (c, m);
                break;
            }
        }
    }
}
