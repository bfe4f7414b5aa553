//! Pure-Rust wide BVH backend (binned SAH build, SIMD packet traversal).
//!
//! - [`build`]: binned SAH over triangle boxes (Wald 2007), parallel with rayon,
//!   collapsed into 8-wide nodes; reports the SAH cost.
//! - [`node`]: 8-wide nodes with child boxes structure-of-arrays; leaves are one
//!   [`triangle::Tri4`] block of at most four triangles.
//! - [`triangle`]: the watertight test (Woop, Benthin, Wald 2013) on blocks, bit-identical
//!   to [`crate::accel::triangle`] and to the brute-force reference.
//! - [`lanes`]: a group of up to 16 rays in structure-of-arrays form (packet data).
//! - [`kernels`]: the box/triangle kernel trait the traversal loops are generic over,
//!   and the scalar reference kernels.
//! - [`traverse`]: single-ray ordered closest hit and any hit.
//! - [`packet`]: group traversal of up to 16 coherent rays.
//! - [`simd`]: run-time choice of kernel set ([`simd::Isa`]) and the entry points;
//!   `simd::avx2` and `simd::avx512` hold the intrinsics, the backend's only `unsafe`.
//! - [`InstancedBvh`] (`instanced`): the two-level structure for instanced scenes: one
//!   flat tree per mesh in object space, a top-level tree over instance boxes, rays
//!   mapped into object space per instance.
//!
//! Imports point one way: node, triangle, lanes <- kernels <- traverse <- packet <- simd
//! <- instanced.
//!
//! Ties between triangles at exactly the same `t` (shared edges and vertices) go to the
//! smaller (geometry id, primitive id): that makes every traversal order, packet width
//! and kernel set return the same hit, and the same hit as [`crate::accel::brute`].

// The tree's parts are hidden from the docs: public only because tests/bvh.rs and
// benches/bvh.rs check kernels and layouts against the scalar reference. Users see `Bvh`.
#[doc(hidden)]
pub mod build;
mod instanced;
#[doc(hidden)]
pub mod kernels;
#[doc(hidden)]
pub mod lanes;
#[doc(hidden)]
pub mod node;
#[doc(hidden)]
pub mod packet;
#[doc(hidden)]
pub mod simd;
#[doc(hidden)]
pub mod traverse;
#[doc(hidden)]
pub mod triangle;

use super::{
    validate_meshes, Accel, AccelError, AccelStats, InstancedScene, TriangleMesh, MAX_PACKET,
};
use crate::ray::{Hit, HitBlock, Ray, RayBlock, BLOCK_LANES};
pub use instanced::InstancedBvh;
use node::Node8;
use simd::Isa;
use traverse::Tree;
use triangle::{Best, Tri4, NO_TRIANGLE};

/// The pure-Rust BVH: immutable after [`Bvh::build`], shareable across threads.
pub struct Bvh {
    nodes: Vec<Node8>,
    blocks: Vec<Tri4>,
    /// First global triangle id of each mesh (meshes concatenated in order).
    offsets: Vec<u32>,
    isa: Isa,
    stats: AccelStats,
}

/// The BVH for `scene`: one flat [`Bvh`] over world-space meshes when the scene is flat
/// ([`super::instance::is_flat`]; the faster case), else the two-level [`InstancedBvh`].
pub fn build_scene(scene: InstancedScene<'_>) -> Result<Box<dyn Accel>, AccelError> {
    if super::instance::is_flat(scene.meshes, scene.instances) {
        Ok(Box::new(Bvh::build(scene.meshes)?))
    } else {
        Ok(Box::new(InstancedBvh::build(scene)?))
    }
}

impl Bvh {
    /// Validates `meshes` and builds the tree with the best kernels this CPU supports.
    pub fn build(meshes: &[TriangleMesh<'_>]) -> Result<Self, AccelError> {
        let start = std::time::Instant::now();
        validate_meshes(meshes)?;
        let built = build::build(meshes)?;
        let mut offsets = Vec::with_capacity(meshes.len());
        let mut acc = 0u32;
        for m in meshes {
            offsets.push(acc);
            acc += m.indices.len() as u32;
        }
        let memory_bytes = built.nodes.len() * std::mem::size_of::<Node8>()
            + built.blocks.len() * std::mem::size_of::<Tri4>()
            + offsets.len() * 4;
        let stats = AccelStats {
            backend: "bvh",
            triangles: acc as usize,
            instances: 0,
            build_seconds: start.elapsed().as_secs_f64(),
            memory_bytes,
            sah_cost: Some(built.sah_cost),
        };
        Ok(Self { nodes: built.nodes, blocks: built.blocks, offsets, isa: Isa::detect(), stats })
    }

    /// The kernel set in use.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// The same tree with kernel set `isa` (for tests and benchmarks comparing kernels);
    /// a set the CPU lacks falls back to scalar.
    pub fn with_isa(mut self, isa: Isa) -> Self {
        self.isa = if Isa::available().contains(&isa) { isa } else { Isa::Scalar };
        self
    }

    /// Number of 8-wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    fn tree(&self) -> Tree<'_> {
        Tree { nodes: &self.nodes, blocks: &self.blocks }
    }

    /// Turns the winning `(t, id)` into an Embree-convention hit.
    fn hit(&self, b: &Best) -> Option<Hit> {
        if b.id == NO_TRIANGLE {
            return None;
        }
        let g = self.offsets.partition_point(|&o| o <= b.id) - 1;
        // The vertices are in the winning leaf block: no copy of the meshes is kept.
        let blk = self.blocks.get(b.block as usize)?;
        let l = blk.id.iter().position(|&i| i == b.id)?;
        let (p0, p1, p2) = (blk.vertex(0, l), blk.vertex(1, l), blk.vertex(2, l));
        Some(Hit {
            t: b.t,
            geom_id: g as u32,
            inst_id: g as u32,
            prim_id: b.id - self.offsets[g],
            u: b.u,
            v: b.v,
            ng: (p1 - p0).cross(p2 - p0),
        })
    }
}

impl Accel for Bvh {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.hit(&simd::closest(self.isa, self.tree(), ray))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        simd::any_hit(self.isa, self.tree(), ray)
    }

    fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        let width = width.clamp(1, MAX_PACKET);
        if width == 1 {
            for (r, h) in rays.iter().zip(hits.iter_mut()) {
                *h = self.intersect(r);
            }
            return;
        }
        let mut best = [Best::new(0.0); MAX_PACKET];
        for (rs, hs) in rays.chunks(width).zip(hits.chunks_mut(width)) {
            simd::packet_closest(self.isa, self.tree(), rs, &mut best);
            for (h, b) in hs.iter_mut().zip(&best) {
                *h = self.hit(b);
            }
        }
    }

    fn intersect_blocks(&self, rays: &[RayBlock], hits: &mut [HitBlock]) {
        let mut best = [Best::new(0.0); BLOCK_LANES];
        for (block, out) in rays.iter().zip(hits.iter_mut()) {
            simd::packet_closest_block(self.isa, self.tree(), block, &mut best);
            for (l, b) in best.iter().enumerate() {
                match self.hit(b) {
                    Some(h) => out.set(l, Some(h)),
                    None => out.geom_id[l] = HitBlock::MISS,
                }
            }
        }
    }

    fn occluded_packets(&self, rays: &[Ray], out: &mut [bool], width: usize) {
        let width = width.clamp(1, MAX_PACKET);
        if width == 1 {
            for (r, o) in rays.iter().zip(out.iter_mut()) {
                *o = self.occluded(r);
            }
            return;
        }
        for (rs, os) in rays.chunks(width).zip(out.chunks_mut(width)) {
            simd::packet_any_hit(self.isa, self.tree(), rs, os);
        }
    }

    fn stats(&self) -> AccelStats {
        self.stats.clone()
    }
}
