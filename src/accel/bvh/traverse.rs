//! Single-ray traversal: ordered closest hit and early-exit any hit.
//!
//! Generic over [`Kernels`] so the same loop runs with the scalar reference kernels
//! and, monomorphised inside `#[target_feature]` functions in [`super::simd`], with
//! AVX2 box and triangle tests. Children are visited near to far (sorted by slab entry
//! distance); the stack keeps each entry's distance so a popped subtree farther than
//! the current hit is skipped without touching its node.

use super::kernels::Kernels;
use super::kernels::ROBUST_EXIT;
use super::node::{is_leaf, leaf_parts, ChildRef, Node8, WIDTH};
use super::triangle::{Best, RayPre, Tri4};
use crate::ray::Ray;

/// Traversal stack: a small inline array (cheap to set up per ray) that spills to the
/// heap in the rare deep case. Depth is bounded anyway (at most `WIDTH - 1` entries
/// per level; the builder switches to median splits past binary depth 48).
pub struct Stack<T: Copy> {
    inline: [T; INLINE],
    len: usize,
    spill: Vec<T>,
}

/// Inline stack entries.
const INLINE: usize = 64;

impl<T: Copy> Stack<T> {
    /// An empty stack; `fill` initialises the inline slots.
    #[inline(always)]
    pub fn new(fill: T) -> Self {
        Self { inline: [fill; INLINE], len: 0, spill: Vec::new() }
    }

    /// Pushes `v`.
    #[inline(always)]
    pub fn push(&mut self, v: T) {
        if self.len < INLINE {
            self.inline[self.len] = v;
        } else {
            self.spill.push(v);
        }
        self.len += 1;
    }

    /// Pops the top entry.
    #[inline(always)]
    pub fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        if self.len < INLINE {
            Some(self.inline[self.len])
        } else {
            self.spill.pop()
        }
    }
}

/// Borrowed tree for traversal.
#[derive(Clone, Copy)]
pub struct Tree<'a> {
    /// Nodes (root first; empty for an empty scene).
    pub nodes: &'a [Node8],
    /// Leaf blocks.
    pub blocks: &'a [Tri4],
}

/// Whether `ray`'s interval `[tnear, tfar]` is non-empty (false for NaN bounds).
#[inline(always)]
pub fn ray_is_live(ray: &Ray) -> bool {
    ray.tnear <= ray.tfar
}

/// Closest hit of `ray` (as a [`Best`]; `id` is `NO_TRIANGLE` on a miss).
#[inline(always)]
pub fn closest<K: Kernels>(k: K, tree: Tree<'_>, ray: &Ray) -> Best {
    let mut best = Best::new(ray.tfar);
    if tree.nodes.is_empty() || !ray_is_live(ray) {
        return best;
    }
    let r = RayPre::new(ray);
    let mut stack = Stack::new((0 as ChildRef, 0f32));
    let mut cur: ChildRef = 0;
    loop {
        if !is_leaf(cur) {
            let n = &tree.nodes[cur as usize];
            let (mut mask, dist) = k.node(n, &r, best.t);
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    cur = n.child[first];
                    continue;
                }
                // Two or more: sort the hit children by entry distance (at most 8, so
                // insertion sort), push all but the nearest far-to-near.
                let mut buf = [(0 as ChildRef, 0f32); WIDTH];
                buf[0] = (n.child[first], dist[first]);
                let mut len = 1;
                while mask != 0 {
                    let c = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let e = (n.child[c], dist[c]);
                    let mut i = len;
                    while i > 0 && buf[i - 1].1 > e.1 {
                        buf[i] = buf[i - 1];
                        i -= 1;
                    }
                    buf[i] = e;
                    len += 1;
                }
                for &e in buf[1..len].iter().rev() {
                    stack.push(e);
                }
                cur = buf[0].0;
                continue;
            }
        } else {
            let (b, count) = leaf_parts(cur);
            let before = best.id;
            k.block(&tree.blocks[b], count, &r, &mut best);
            if best.id != before {
                best.block = b as u32;
            }
        }
        // Pop the nearest pending subtree that can still beat the current hit.
        loop {
            let Some((c, d)) = stack.pop() else {
                return best;
            };
            if d <= best.t * ROBUST_EXIT {
                cur = c;
                break;
            }
        }
    }
}

/// Whether anything blocks `ray` within `(tnear, tfar)`; stops at the first hit.
#[inline(always)]
pub fn any_hit<K: Kernels>(k: K, tree: Tree<'_>, ray: &Ray) -> bool {
    if tree.nodes.is_empty() || !ray_is_live(ray) {
        return false;
    }
    let r = RayPre::new(ray);
    let mut stack = Stack::new(0 as ChildRef);
    let mut cur: ChildRef = 0;
    loop {
        if !is_leaf(cur) {
            let n = &tree.nodes[cur as usize];
            let (mut mask, _) = k.node(n, &r, ray.tfar);
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                while mask != 0 {
                    let c = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    stack.push(n.child[c]);
                }
                cur = n.child[first];
                continue;
            }
        } else {
            let (b, count) = leaf_parts(cur);
            if k.block_any(&tree.blocks[b], count, &r, ray.tfar) {
                return true;
            }
        }
        match stack.pop() {
            Some(c) => cur = c,
            None => return false,
        }
    }
}
