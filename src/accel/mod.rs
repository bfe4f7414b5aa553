//! Intersection backends behind one trait.
//!
//! The renderer and the benchmarks speak only [`Accel`]; Embree
//! ([`embree_backend`], feature `embree`) and the pure-Rust BVH ([`bvh`]) implement it,
//! and [`brute`] is a brute-force reference used by tests to check both.

pub mod brute;
pub mod bvh;
#[cfg(feature = "embree")]
pub mod embree_backend;
pub mod instance;
#[doc(hidden)] // The watertight test the backends share; internal.
pub mod triangle;

use crate::ray::{Hit, HitBlock, Ray, RayBlock, BLOCK_LANES};
use glam::Vec3;
pub use instance::MeshInstance;

/// Largest group of rays an [`Accel`] traces together (Embree's widest packet).
pub const MAX_PACKET: usize = 16;

/// A triangle mesh as handed to a backend: borrowed world-space positions and
/// triangles. Its index in the slice given to a builder is its geometry id.
#[derive(Clone, Copy, Debug)]
pub struct TriangleMesh<'a> {
    /// Vertex positions in world space.
    pub positions: &'a [Vec3],
    /// Triangles as vertex indices; each must be `< positions.len()`.
    pub indices: &'a [[u32; 3]],
}

/// Errors while building an acceleration structure.
#[derive(Debug, thiserror::Error)]
pub enum AccelError {
    /// A triangle refers to a vertex that does not exist.
    #[error("mesh {mesh}: triangle {triangle} uses vertex {index}, but the mesh has {vertex_count} vertices")]
    IndexOutOfRange {
        /// Geometry id.
        mesh: usize,
        /// Triangle index.
        triangle: usize,
        /// Offending vertex index.
        index: u32,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A vertex position is NaN or infinite.
    #[error("mesh {mesh}: vertex {vertex} has a non-finite position")]
    NonFiniteVertex {
        /// Geometry id.
        mesh: usize,
        /// Vertex index.
        vertex: usize,
    },
    /// An instance names a missing mesh or has an unusable transform.
    #[error("instance {instance}: {reason}")]
    BadInstance {
        /// Instance id.
        instance: usize,
        /// What is wrong.
        reason: String,
    },
    /// The scene is too large for this backend's id types.
    #[error("scene too large: {0}")]
    TooLarge(String),
    /// The Embree library reported an error.
    #[cfg(feature = "embree")]
    #[error(transparent)]
    Embree(#[from] crate::embree::EmbreeError),
}

/// Checks that every index of every mesh is in range and every position finite.
///
/// Backends call this before building: Embree does not bounds-check index buffers,
/// so an unchecked bad index would be undefined behaviour.
pub fn validate_meshes(meshes: &[TriangleMesh<'_>]) -> Result<(), AccelError> {
    if meshes.len() >= u32::MAX as usize {
        return Err(AccelError::TooLarge(format!("{} meshes", meshes.len())));
    }
    for (m, mesh) in meshes.iter().enumerate() {
        if mesh.indices.len() >= u32::MAX as usize || mesh.positions.len() >= u32::MAX as usize {
            return Err(AccelError::TooLarge(format!(
                "mesh {m} has too many triangles or vertices"
            )));
        }
        if let Some(v) = mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(AccelError::NonFiniteVertex { mesh: m, vertex: v });
        }
        let n = mesh.positions.len();
        for (t, tri) in mesh.indices.iter().enumerate() {
            for &i in tri {
                if i as usize >= n {
                    return Err(AccelError::IndexOutOfRange {
                        mesh: m,
                        triangle: t,
                        index: i,
                        vertex_count: n,
                    });
                }
            }
        }
    }
    Ok(())
}

/// Meshes in object space and their instances: what every backend's
/// `build_instanced` takes. A flat scene ([`instance::is_flat`]) is built single-level.
#[derive(Clone, Copy, Debug)]
pub struct InstancedScene<'a> {
    /// The meshes, each stored once; index = geometry id.
    pub meshes: &'a [TriangleMesh<'a>],
    /// Their placements; index = instance id.
    pub instances: &'a [MeshInstance],
}

/// Facts about a built structure, for `info` and the benchmark tables.
#[derive(Clone, Debug, Default)]
pub struct AccelStats {
    /// Backend name (`"embree"`, `"bvh"`, `"brute"`).
    pub backend: &'static str,
    /// Triangles in the structure, counted once per instance.
    pub triangles: usize,
    /// Instances in a two-level structure (0 for a flat one).
    pub instances: usize,
    /// Build time in seconds.
    pub build_seconds: f64,
    /// Bytes held by the structure (approximate for Embree: reported by its memory monitor).
    pub memory_bytes: usize,
    /// Surface-area-heuristic cost of the tree, where the backend can compute it.
    pub sah_cost: Option<f64>,
}

/// An intersection backend: immutable after build, shared by all render threads.
///
/// The packet calls take any number of rays and trace them in groups of `width`
/// consecutive rays (`1..=MAX_PACKET`): callers order rays so that a group is
/// coherent (a pixel bundle, a 4x4 block of the shared-corner grid). A backend maps
/// a group to its best native form (Embree: the smallest 4/8/16 packet that holds it,
/// with a valid mask; the BVH: one group traversal). Results never depend on `width`.
pub trait Accel: Send + Sync {
    /// Closest hit of one ray, if any.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;

    /// Whether anything blocks the ray within `[tnear, tfar]`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// Closest hits of `rays`, traced in groups of `width`; `hits.len() == rays.len()`.
    fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        let _ = width;
        for (r, h) in rays.iter().zip(hits.iter_mut()) {
            *h = self.intersect(r);
        }
    }

    /// Closest hits of 16-ray blocks (`hits.len() == rays.len()`), each block traced as
    /// one coherent group: the structure-of-arrays path of the shared-corner grid, with
    /// no per-ray conversion where the backend's packets are SoA too (Embree). Results
    /// equal [`Accel::intersect_packets`] at width 16 on the same rays.
    fn intersect_blocks(&self, rays: &[RayBlock], hits: &mut [HitBlock]) {
        let mut lanes = [Ray::INACTIVE; BLOCK_LANES];
        let mut out = [None; BLOCK_LANES];
        for (block, hit) in rays.iter().zip(hits.iter_mut()) {
            for (l, r) in lanes.iter_mut().enumerate() {
                *r = block.get(l);
            }
            self.intersect_packets(&lanes, &mut out, BLOCK_LANES);
            for (l, h) in out.iter().enumerate() {
                hit.set(l, *h);
            }
        }
    }

    /// Occlusion of `rays`, traced in groups of `width`; `out.len() == rays.len()`.
    fn occluded_packets(&self, rays: &[Ray], out: &mut [bool], width: usize) {
        let _ = width;
        for (r, o) in rays.iter().zip(out.iter_mut()) {
            *o = self.occluded(r);
        }
    }

    /// Build statistics.
    fn stats(&self) -> AccelStats;

    /// Moves the instances to new placements over the same meshes: `instances` places
    /// the meshes of the build, instance by instance (same count, same mesh each),
    /// with new transforms. Only what depends on the placements (the top level) is
    /// rebuilt, after which every query answers exactly as a fresh build over
    /// `instances` would. Returns `false` when this structure cannot (a single-level
    /// build, different meshes, an invalid transform, a backend without the
    /// operation); the structure must then be dropped and built anew.
    fn retransform(&mut self, instances: &[MeshInstance]) -> bool {
        let _ = instances;
        false
    }
}
