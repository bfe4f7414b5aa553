//! Binned SAH builder (Wald 2007, "On fast construction of SAH-based bounding volume
//! hierarchies"), parallel with rayon, followed by a collapse of the binary tree into
//! 8-wide nodes (largest-surface-area child opened first, as in Embree's BVH8 builder).
//!
//! SAH cost model (MacDonald & Booth 1990): `C = C_trav * sum_inner A(n)/A(root) +
//! C_tri * sum_leaves A(l)/A(root) * |l|` with `C_trav = C_tri = 1`; the reported cost
//! is evaluated on the final 8-wide tree.

use super::node::{leaf_ref, ChildRef, Node8, MAX_BLOCKS, MAX_LEAF, WIDTH};
use super::triangle::Tri4;
use crate::accel::{AccelError, TriangleMesh};

/// Centroid bins per axis (most; small ranges use fewer, see [`bin_count`]).
const BINS: usize = 32;
/// Below this many primitives a subtree is built on the current thread.
const PARALLEL_THRESHOLD: usize = 4096;
/// Above this many primitives a node's binning pass runs in parallel chunks.
const PARALLEL_BINNING: usize = 1 << 16;
/// Past this binary depth, splits fall back to the object median, bounding the depth
/// (and so the traversal stack) however unbalanced SAH splits get.
const MAX_SAH_DEPTH: u32 = 48;
/// Relative cost of a node traversal step versus one triangle test.
const C_TRAV: f32 = 1.0;

/// Axis-aligned box.
#[derive(Clone, Copy, Debug)]
pub struct Aabb {
    /// Minimum corner.
    pub lo: [f32; 3],
    /// Maximum corner.
    pub hi: [f32; 3],
}

impl Aabb {
    /// The empty box (`lo = +inf`, `hi = -inf`).
    pub const EMPTY: Aabb = Aabb { lo: [f32::INFINITY; 3], hi: [f32::NEG_INFINITY; 3] };

    // Compare-selects rather than `f32::min`/`max`: the vertices are validated finite
    // (`validate_meshes`), so NaN handling would only cost (the selects are `minps`).
    #[inline]
    fn grow(&mut self, o: &Aabb) {
        for (a, (lo, hi)) in self.lo.iter_mut().zip(&mut self.hi).enumerate() {
            *lo = if o.lo[a] < *lo { o.lo[a] } else { *lo };
            *hi = if o.hi[a] > *hi { o.hi[a] } else { *hi };
        }
    }

    #[inline]
    fn grow_point(&mut self, p: [f32; 3]) {
        for (a, (lo, hi)) in self.lo.iter_mut().zip(&mut self.hi).enumerate() {
            *lo = if p[a] < *lo { p[a] } else { *lo };
            *hi = if p[a] > *hi { p[a] } else { *hi };
        }
    }

    /// Half the surface area (0 for empty or inverted boxes).
    #[inline]
    pub fn half_area(&self) -> f32 {
        let d = [self.hi[0] - self.lo[0], self.hi[1] - self.lo[1], self.hi[2] - self.lo[2]];
        if d[0] < 0.0 || d[1] < 0.0 || d[2] < 0.0 {
            return 0.0;
        }
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
}

/// A triangle's box and its global id, the unit the builder sorts.
#[derive(Clone, Copy, Debug)]
struct PrimRef {
    b: Aabb,
    id: u32,
}

impl PrimRef {
    #[inline]
    fn centroid(&self, a: usize) -> f32 {
        (self.b.lo[a] + self.b.hi[a]) * 0.5
    }
}

/// Binary build tree; leaves hold ranges of the sorted primitive array.
enum Node2 {
    Leaf { b: Aabb, start: usize, count: usize },
    Inner { b: Aabb, kids: Box<[Node2; 2]> },
}

impl Node2 {
    fn bounds(&self) -> &Aabb {
        match self {
            Node2::Leaf { b, .. } | Node2::Inner { b, .. } => b,
        }
    }
}

/// The built structure, ready for traversal.
pub struct Built {
    /// Nodes; `nodes[0]` is the root (absent for an empty scene).
    pub nodes: Vec<Node8>,
    /// Leaf triangle blocks.
    pub blocks: Vec<Tri4>,
    /// SAH cost of the 8-wide tree.
    pub sah_cost: f64,
}

/// Builds the BVH over all triangles of `meshes` (already validated).
pub fn build(meshes: &[TriangleMesh<'_>]) -> Result<Built, AccelError> {
    use rayon::prelude::*;
    let total: usize = meshes.iter().map(|m| m.indices.len()).sum();
    // Leaves hold at most one block each and blocks are addressed by leaf refs.
    if total >= (MAX_BLOCKS - 1).min(u32::MAX as usize - 1) {
        return Err(AccelError::TooLarge(format!("{total} triangles")));
    }
    let mut offsets = Vec::with_capacity(meshes.len());
    let mut acc = 0usize;
    for m in meshes {
        offsets.push(acc);
        acc += m.indices.len();
    }
    let mut prims: Vec<PrimRef> = Vec::with_capacity(total);
    for (m, mesh) in meshes.iter().enumerate() {
        let base = offsets[m];
        let part: Vec<PrimRef> = mesh
            .indices
            .par_iter()
            .enumerate()
            .map(|(i, tri)| {
                let mut b = Aabb::EMPTY;
                for &v in tri {
                    b.grow_point(mesh.positions[v as usize].to_array());
                }
                PrimRef { b, id: (base + i) as u32 }
            })
            .collect();
        prims.extend(part);
    }
    if prims.is_empty() {
        return Ok(Built { nodes: Vec::new(), blocks: Vec::new(), sah_cost: 0.0 });
    }
    let (b, cb) = bounds_of(&prims);
    let root = build_rec(&mut prims, 0, 0, Bounds { b, cb });

    // Global id -> (mesh, triangle) to fetch vertices while filling blocks.
    let locate = |id: u32| -> (usize, usize) {
        let m = offsets.partition_point(|&o| o <= id as usize) - 1;
        (m, id as usize - offsets[m])
    };
    let mut c = Collapse {
        nodes: Vec::new(),
        blocks: Vec::new(),
        prims: &prims,
        meshes,
        locate: &locate,
        sah: 0.0,
        root_area: root.bounds().half_area(),
    };
    match &root {
        Node2::Leaf { b, .. } => {
            // A single leaf still gets a root node so traversal has one entry point.
            c.nodes.push(Node8::empty());
            let r = c.child_ref(&root);
            c.nodes[0].set(0, b.lo, b.hi, r);
            c.sah += C_TRAV as f64;
        }
        Node2::Inner { .. } => {
            c.inner(&root);
        }
    }
    let Collapse { nodes, blocks, sah, .. } = c;
    Ok(Built { nodes, blocks, sah_cost: sah })
}

fn bounds_of(prims: &[PrimRef]) -> (Aabb, Aabb) {
    let mut b = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for p in prims {
        b.grow(&p.b);
        cb.grow_point([p.centroid(0), p.centroid(1), p.centroid(2)]);
    }
    (b, cb)
}

/// Bounds of a range of primitives (`b`) and of their centroids (`cb`).
#[derive(Clone, Copy, Debug)]
struct Bounds {
    b: Aabb,
    cb: Aabb,
}

/// Recursive binned SAH build over `prims` (with bounds `bounds`), whose first element
/// sits at `start` in the whole array. Children's bounds come out of the partition
/// pass, so each level reads its primitives twice (bin, partition).
fn build_rec(prims: &mut [PrimRef], start: usize, depth: u32, bounds: Bounds) -> Node2 {
    let n = prims.len();
    let Bounds { b, cb } = bounds;
    if n == 1 {
        return Node2::Leaf { b, start, count: n };
    }
    let leaf_cost = n as f32 * b.half_area();
    let mut split = None;
    // Largest centroid extent; degenerate (all centroids equal) means no bin split.
    let ext = [cb.hi[0] - cb.lo[0], cb.hi[1] - cb.lo[1], cb.hi[2] - cb.lo[2]];
    if depth < MAX_SAH_DEPTH && ext.iter().any(|&e| e > 0.0) {
        if let Some((axis, bin, cost)) = best_split(prims, &cb, &ext) {
            let split_cost = C_TRAV * b.half_area() + cost;
            if n > MAX_LEAF || split_cost < leaf_cost {
                let nb = bin_count(n);
                let scale = nb as f32 * (1.0 - 1e-6) / ext[axis];
                let lo = cb.lo[axis];
                let (m, halves) =
                    partition(prims, |p| bin_of(p.centroid(axis), lo, scale, nb) < bin);
                if m > 0 && m < n {
                    split = Some((m, halves));
                }
            } else {
                return Node2::Leaf { b, start, count: n };
            }
        }
    }
    let (m, [lb, rb]) = match split {
        Some(s) => s,
        None if n <= MAX_LEAF => return Node2::Leaf { b, start, count: n },
        None => {
            // Object median on the widest centroid axis: always splits, halves the depth.
            let axis = (0..3).max_by(|&i, &j| ext[i].total_cmp(&ext[j])).unwrap_or(0);
            let m = n / 2;
            prims.select_nth_unstable_by(m, |p, q| p.centroid(axis).total_cmp(&q.centroid(axis)));
            let side = |p: &[PrimRef]| {
                let (b, cb) = bounds_of(p);
                Bounds { b, cb }
            };
            (m, [side(&prims[..m]), side(&prims[m..])])
        }
    };
    let (l, r) = prims.split_at_mut(m);
    let (ln, rn) = if n > PARALLEL_THRESHOLD {
        rayon::join(
            || build_rec(l, start, depth + 1, lb),
            || build_rec(r, start + m, depth + 1, rb),
        )
    } else {
        (build_rec(l, start, depth + 1, lb), build_rec(r, start + m, depth + 1, rb))
    };
    Node2::Inner { b, kids: Box::new([ln, rn]) }
}

/// Bins for `n` primitives: 32, or `n` (at least 8) for small ranges, whose sweep
/// over 32 mostly empty bins would cost more than the binning itself.
#[inline]
fn bin_count(n: usize) -> usize {
    n.clamp(8, BINS)
}

#[inline]
fn bin_of(c: f32, lo: f32, scale: f32, nb: usize) -> usize {
    (((c - lo) * scale) as usize).min(nb - 1)
}

/// Per-axis bins: the box and count of the primitives whose centroid falls in each.
#[derive(Clone)]
struct Bins {
    b: [[Aabb; BINS]; 3],
    n: [[u32; BINS]; 3],
}

impl Bins {
    fn new() -> Self {
        Bins { b: [[Aabb::EMPTY; BINS]; 3], n: [[0; BINS]; 3] }
    }

    /// Bins `prims` on all three axes in one pass into `nb` bins (`scale[a] == 0`
    /// for a flat axis).
    fn fill(mut self, prims: &[PrimRef], lo: &[f32; 3], scale: &[f32; 3], nb: usize) -> Self {
        for p in prims {
            for a in 0..3 {
                let k = bin_of(p.centroid(a), lo[a], scale[a], nb);
                self.b[a][k].grow(&p.b);
                self.n[a][k] += 1;
            }
        }
        self
    }

    fn merge(mut self, o: Self) -> Self {
        for a in 0..3 {
            for k in 0..BINS {
                self.b[a][k].grow(&o.b[a][k]);
                self.n[a][k] += o.n[a][k];
            }
        }
        self
    }
}

/// Best bin boundary over all three axes: `(axis, first right bin, A_L N_L + A_R N_R)`.
/// Large ranges are binned in parallel chunks (the top levels of the tree would
/// otherwise run on one thread).
fn best_split(prims: &[PrimRef], cb: &Aabb, ext: &[f32; 3]) -> Option<(usize, usize, f32)> {
    use rayon::prelude::*;
    let nb = bin_count(prims.len());
    let scale = ext.map(|e| if e > 0.0 { nb as f32 * (1.0 - 1e-6) / e } else { 0.0 });
    let bins = if prims.len() > PARALLEL_BINNING {
        prims
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|c| Bins::new().fill(c, &cb.lo, &scale, nb))
            .reduce(Bins::new, Bins::merge)
    } else {
        Bins::new().fill(prims, &cb.lo, &scale, nb)
    };
    let mut best: Option<(usize, usize, f32)> = None;
    for (axis, &e) in ext.iter().enumerate() {
        if e <= 0.0 {
            continue;
        }
        let (bb, cnt) = (&bins.b[axis], &bins.n[axis]);
        // Sweep from the right, then from the left (Wald 2007, section 3.2).
        let mut right_cost = [0f32; BINS];
        let mut acc = Aabb::EMPTY;
        let mut n = 0u32;
        for k in (1..nb).rev() {
            acc.grow(&bb[k]);
            n += cnt[k];
            right_cost[k] = acc.half_area() * n as f32;
        }
        let mut acc = Aabb::EMPTY;
        let mut n = 0u32;
        for k in 1..nb {
            acc.grow(&bb[k - 1]);
            n += cnt[k - 1];
            if n == 0 || n as usize == prims.len() {
                continue;
            }
            let cost = acc.half_area() * n as f32 + right_cost[k];
            if best.is_none_or(|b| cost < b.2) {
                best = Some((axis, k, cost));
            }
        }
    }
    best
}

/// In-place partition; returns the number of elements for which `left` holds and the
/// bounds of both sides (gathered in the same pass).
fn partition(v: &mut [PrimRef], left: impl Fn(&PrimRef) -> bool) -> (usize, [Bounds; 2]) {
    let mut side = [Bounds { b: Aabb::EMPTY, cb: Aabb::EMPTY }; 2];
    let mut i = 0;
    let mut j = v.len();
    while i < j {
        let p = v[i];
        let s = if left(&p) {
            i += 1;
            0
        } else {
            j -= 1;
            v.swap(i, j);
            1
        };
        side[s].b.grow(&p.b);
        side[s].cb.grow_point([p.centroid(0), p.centroid(1), p.centroid(2)]);
    }
    (i, side)
}

struct Collapse<'a, 'm, F: Fn(u32) -> (usize, usize)> {
    nodes: Vec<Node8>,
    blocks: Vec<Tri4>,
    prims: &'a [PrimRef],
    meshes: &'a [TriangleMesh<'m>],
    locate: &'a F,
    sah: f64,
    root_area: f32,
}

impl<F: Fn(u32) -> (usize, usize)> Collapse<'_, '_, F> {
    fn rel_area(&self, b: &Aabb) -> f64 {
        if self.root_area > 0.0 {
            (b.half_area() / self.root_area) as f64
        } else {
            1.0
        }
    }

    /// Emits an 8-wide node for binary inner node `n`; returns its index.
    fn inner(&mut self, n: &Node2) -> usize {
        // Open the child with the largest area until 8 children (or only leaves) remain.
        let mut kids: Vec<&Node2> = vec![n];
        loop {
            let pick = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| matches!(k, Node2::Inner { .. }))
                .max_by(|a, b| a.1.bounds().half_area().total_cmp(&b.1.bounds().half_area()))
                .map(|(i, _)| i);
            match pick {
                Some(i) if kids.len() < WIDTH => {
                    if let Node2::Inner { kids: k2, .. } = kids.swap_remove(i) {
                        kids.push(&k2[0]);
                        kids.push(&k2[1]);
                    }
                }
                _ => break,
            }
            if kids.len() >= WIDTH {
                break;
            }
        }
        let idx = self.nodes.len();
        self.nodes.push(Node8::empty());
        self.sah += C_TRAV as f64 * self.rel_area(n.bounds());
        for (c, k) in kids.iter().enumerate() {
            let r = self.child_ref(k);
            let b = k.bounds();
            self.nodes[idx].set(c, b.lo, b.hi, r);
        }
        idx
    }

    fn child_ref(&mut self, n: &Node2) -> ChildRef {
        match n {
            Node2::Inner { .. } => self.inner(n) as ChildRef,
            Node2::Leaf { b, start, count } => {
                self.sah += self.rel_area(b) * *count as f64;
                let mut blk = Tri4::empty();
                for (l, p) in self.prims[*start..*start + *count].iter().enumerate() {
                    let (m, t) = (self.locate)(p.id);
                    let mesh = &self.meshes[m];
                    let tri = mesh.indices[t];
                    for (v, &vi) in tri.iter().enumerate() {
                        let q = mesh.positions[vi as usize];
                        blk.p[v][0][l] = q.x;
                        blk.p[v][1][l] = q.y;
                        blk.p[v][2][l] = q.z;
                    }
                    blk.id[l] = p.id;
                }
                self.blocks.push(blk);
                leaf_ref(self.blocks.len() - 1, *count)
            }
        }
    }
}
