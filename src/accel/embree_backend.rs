//! The Embree backend of [`super::Accel`].
//!
//! One Embree device and top-level scene per backend. A flat scene's mesh `i` becomes
//! geometry `i`; in an instanced scene, instance `k` becomes top-level geometry `k`:
//! its mesh's triangles directly when the instance is the identity and the mesh's only
//! one, else an `RTC_GEOMETRY_TYPE_INSTANCE` over one committed scene per mesh (built
//! once, shared by all its instances: two-level). Hits are translated back to
//! (mesh, instance) with a world-space normal. Ray groups
//! from [`Accel::intersect_packets`] go to the smallest Embree packet (4, 8 or 16) that
//! holds them, with the unused lanes masked off.

use super::instance::{is_flat, is_valid_transform, validate_instances, InstanceXf};
use super::{
    validate_meshes, Accel, AccelError, AccelStats, InstancedScene, MeshInstance, TriangleMesh,
    MAX_PACKET,
};
use crate::embree::{
    BuildQuality, CommittedScene, Device, EmbreeError, InstanceGeometry, RayHitPacket16,
    RayHitPacket4, RayHitPacket8, RayPacket, Scene, SceneOptions, TriangleGeometry,
};
use crate::ray::{Hit, HitBlock, Ray, RayBlock, BLOCK_LANES};
use glam::{Mat3, Mat4};
use std::sync::Arc;
use std::time::Instant;

/// How [`EmbreeAccel`] builds and traces.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EmbreeOptions {
    /// BVH build quality.
    pub quality: BuildQuality,
    /// `RTC_SCENE_FLAG_ROBUST` (no missed hits on shared edges; a little slower).
    pub robust: bool,
    /// Pass Embree's COHERENT flag with ray groups (for primary pixel bundles; shadow
    /// and single rays are traced incoherent).
    pub coherent: bool,
    /// Embree device configuration string (`"threads=2"`, ...); unknown keys are errors.
    pub device_config: String,
}

impl Default for EmbreeOptions {
    fn default() -> Self {
        Self {
            quality: BuildQuality::Medium,
            robust: true,
            coherent: true,
            device_config: String::new(),
        }
    }
}

/// Embree-backed [`Accel`].
#[derive(Debug)]
pub struct EmbreeAccel {
    scene: Arc<CommittedScene>,
    coherent: bool,
    stats: AccelStats,
    /// Mesh of each instance (top-level geometry id).
    mesh_of: Vec<u32>,
    /// Per instance traced through an Embree instance: the cofactor matrix taking
    /// Embree's object-space `Ng` to world space (`None`: placed directly).
    cofactor: Vec<Option<Mat3>>,
    /// Whether any instance goes through an Embree instance.
    two_level: bool,
}

impl EmbreeAccel {
    /// Builds with [`EmbreeOptions::default`].
    pub fn build(meshes: &[TriangleMesh<'_>]) -> Result<Self, AccelError> {
        Self::build_with(meshes, &EmbreeOptions::default())
    }

    /// Validates the meshes (indices in range, finite positions), then builds an Embree
    /// scene in which geometry id `i` is `meshes[i]`.
    pub fn build_with(
        meshes: &[TriangleMesh<'_>],
        options: &EmbreeOptions,
    ) -> Result<Self, AccelError> {
        let flat: Vec<_> = (0..meshes.len() as u32)
            .map(|mesh| MeshInstance { mesh, transform: Mat4::IDENTITY })
            .collect();
        Self::build_instanced_with(InstancedScene { meshes, instances: &flat }, options)
    }

    /// Builds an instanced scene with [`EmbreeOptions::default`].
    pub fn build_instanced(scene: InstancedScene<'_>) -> Result<Self, AccelError> {
        Self::build_instanced_with(scene, &EmbreeOptions::default())
    }

    /// Validates meshes and instances, then builds the two-level Embree scene: instance
    /// `k` is top-level geometry `k` (see the module documentation).
    pub fn build_instanced_with(
        scene: InstancedScene<'_>,
        options: &EmbreeOptions,
    ) -> Result<Self, AccelError> {
        let (meshes, instances) = (scene.meshes, scene.instances);
        validate_meshes(meshes)?;
        validate_instances(meshes, instances)?;
        let start = Instant::now();
        let device = Device::with_config(&options.device_config)?;
        let scene_options =
            SceneOptions { quality: options.quality, robust: options.robust, compact: false };
        let mut uses = vec![0usize; meshes.len()];
        for inst in instances {
            uses[inst.mesh as usize] += 1;
        }
        let mut top = Scene::new(&device, scene_options)?;
        top.reserve_instances(instances.len());
        let mut bottoms: Vec<Option<Arc<CommittedScene>>> = vec![None; meshes.len()];
        let mut buffer_bytes = 0;
        let mut cofactor = Vec::with_capacity(instances.len());
        for (k, inst) in instances.iter().enumerate() {
            let g = inst.mesh as usize;
            let mesh = &meshes[g];
            let direct = inst.transform == Mat4::IDENTITY && uses[g] == 1;
            let id = if direct {
                let geometry = TriangleGeometry::new(&device, mesh.positions, mesh.indices)?;
                buffer_bytes += 12 * geometry.vertex_count() + 4 + 12 * geometry.triangle_count();
                cofactor.push(None);
                top.attach(geometry)?
            } else {
                let bottom = match &bottoms[g] {
                    Some(b) => Arc::clone(b),
                    None => {
                        let mut s = Scene::new(&device, scene_options)?;
                        let geometry =
                            TriangleGeometry::new(&device, mesh.positions, mesh.indices)?;
                        buffer_bytes +=
                            12 * geometry.vertex_count() + 4 + 12 * geometry.triangle_count();
                        s.attach(geometry)?;
                        let b = Arc::new(s.commit()?);
                        bottoms[g] = Some(Arc::clone(&b));
                        b
                    }
                };
                cofactor.push(Some(InstanceXf::new(inst.transform).cofactor));
                top.attach_instance(InstanceGeometry::new(&device, bottom, inst.transform)?)?
            };
            if id as usize != k {
                return Err(EmbreeError::invalid_argument(format!(
                    "instance {k} got Embree geometry id {id}"
                ))
                .into());
            }
        }
        let scene = top.commit()?;
        let build_seconds = start.elapsed().as_secs_f64();
        let two_level = cofactor.iter().any(Option::is_some);
        let stats = AccelStats {
            backend: "embree",
            triangles: scene.triangle_count(),
            instances: if is_flat(meshes, instances) { 0 } else { instances.len() },
            build_seconds,
            memory_bytes: device.memory_in_use() + buffer_bytes,
            sah_cost: None,
        };
        let mesh_of = instances.iter().map(|i| i.mesh).collect();
        Ok(Self {
            scene: Arc::new(scene),
            coherent: options.coherent,
            stats,
            mesh_of,
            cofactor,
            two_level,
        })
    }

    /// The wrapper's raw hit (top-level geometry id, Embree's `instID[0]`) as the
    /// backend's: mesh in `geom_id`, instance in `inst_id`, world-space normal.
    #[inline]
    fn resolve(&self, h: Hit) -> Option<Hit> {
        if !self.two_level {
            return Some(Hit { inst_id: h.geom_id, ..h });
        }
        let inst = if h.inst_id == crate::ray::HitBlock::MISS { h.geom_id } else { h.inst_id };
        let geom_id = *self.mesh_of.get(inst as usize)?;
        let ng = match self.cofactor.get(inst as usize)? {
            Some(c) => *c * h.ng,
            None => h.ng,
        };
        Some(Hit { geom_id, inst_id: inst, ng, ..h })
    }

    /// The committed Embree scene.
    pub fn scene(&self) -> &CommittedScene {
        &self.scene
    }

    /// The raw-C baseline over the same committed scene (for `satrender bench`).
    pub fn c_baseline(&self) -> EmbreeCBaseline {
        EmbreeCBaseline { scene: Arc::clone(&self.scene), stats: self.stats.clone() }
    }

    /// Whether the scene is traced through Embree instances (the raw-C baseline then
    /// does not apply: it reports Embree's ids untranslated).
    pub fn is_two_level(&self) -> bool {
        self.two_level
    }

    fn intersect_groups<P: RayPacket>(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        let mut packet = P::new(self.coherent);
        for (group, out) in rays.chunks(width).zip(hits.chunks_mut(width)) {
            if group.len() < width {
                packet.clear();
            }
            for (lane, ray) in group.iter().enumerate() {
                packet.set(lane, ray);
            }
            self.scene.intersect_packet(&mut packet);
            for (lane, (hit, ray)) in out.iter_mut().zip(group).enumerate() {
                *hit = packet.hit(lane).and_then(|h| self.resolve(h));
                // Embree's packet and single-ray kernels may resolve a ray through a
                // shared edge to different triangles (same t; seen on DamagedHelmet's
                // symmetry seam). Re-tracing near-edge hits singly makes every packet
                // width return exactly the single-ray answer, at the cost of ~1e-4 of
                // the rays.
                if hit.is_some_and(near_edge) {
                    *hit = self.intersect(ray);
                }
            }
        }
    }

    fn occluded_groups<P: RayPacket>(&self, rays: &[Ray], out: &mut [bool], width: usize) {
        let mut packet = P::new(self.coherent);
        for (group, out) in rays.chunks(width).zip(out.chunks_mut(width)) {
            if group.len() < width {
                packet.clear();
            }
            for (lane, ray) in group.iter().enumerate() {
                packet.set(lane, ray);
            }
            self.scene.occluded_packet(&mut packet);
            for (lane, o) in out.iter_mut().enumerate() {
                *o = packet.occluded(lane);
            }
        }
    }
}

/// Barycentric distance to a triangle edge below which a hit counts as an edge tie.
const EDGE_TIE_BARYCENTRIC: f32 = 1e-5;

/// Whether `hit` lies on (or within round-off of) an edge of its triangle.
fn near_edge(hit: Hit) -> bool {
    hit.u.min(hit.v).min(1.0 - hit.u - hit.v) < EDGE_TIE_BARYCENTRIC
}

impl Accel for EmbreeAccel {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.scene.intersect(ray, false).and_then(|h| self.resolve(h))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded(ray, false)
    }

    fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        let n = rays.len().min(hits.len());
        let (rays, hits) = (&rays[..n], &mut hits[..n]);
        match width.clamp(1, MAX_PACKET) {
            1 => {
                for (r, h) in rays.iter().zip(hits.iter_mut()) {
                    *h = self.intersect(r);
                }
            }
            w @ 2..=4 => self.intersect_groups::<RayHitPacket4>(rays, hits, w),
            w @ 5..=8 => self.intersect_groups::<RayHitPacket8>(rays, hits, w),
            w => self.intersect_groups::<RayHitPacket16>(rays, hits, w),
        }
    }

    fn intersect_blocks(&self, rays: &[RayBlock], hits: &mut [HitBlock]) {
        let mut packet = RayHitPacket16::new(self.coherent);
        for (block, out) in rays.iter().zip(hits.iter_mut()) {
            packet.load_block(block);
            self.scene.intersect_packet(&mut packet);
            packet.store_hits(out);
            if self.two_level {
                for l in 0..BLOCK_LANES {
                    if out.geom_id[l] != HitBlock::MISS {
                        out.set(l, out.get(l).and_then(|h| self.resolve(h)));
                    }
                }
            } else {
                out.inst_id = out.geom_id;
            }
            // Edge ties re-traced singly, as in `intersect_groups`; found branch-free.
            let mut ties = 0u32;
            for l in 0..BLOCK_LANES {
                let (u, v) = (out.u[l], out.v[l]);
                let tie = (out.geom_id[l] != HitBlock::MISS)
                    & (u.min(v).min(1.0 - u - v) < EDGE_TIE_BARYCENTRIC);
                ties |= u32::from(tie) << l;
            }
            while ties != 0 {
                let l = ties.trailing_zeros() as usize;
                ties &= ties - 1;
                out.set(l, self.intersect(&block.get(l)));
            }
        }
    }

    fn occluded_packets(&self, rays: &[Ray], out: &mut [bool], width: usize) {
        let n = rays.len().min(out.len());
        let (rays, out) = (&rays[..n], &mut out[..n]);
        match width.clamp(1, MAX_PACKET) {
            1 => {
                for (r, o) in rays.iter().zip(out.iter_mut()) {
                    *o = self.scene.occluded(r, self.coherent);
                }
            }
            w @ 2..=4 => self.occluded_groups::<RayHitPacket4>(rays, out, w),
            w @ 5..=8 => self.occluded_groups::<RayHitPacket8>(rays, out, w),
            w => self.occluded_groups::<RayHitPacket16>(rays, out, w),
        }
    }

    fn stats(&self) -> AccelStats {
        self.stats.clone()
    }

    fn retransform(&mut self, instances: &[MeshInstance]) -> bool {
        // Directly placed meshes (cofactor `None`) are triangle geometries in world
        // space: they must stay where they are.
        let fits = self.two_level
            && instances.len() == self.mesh_of.len()
            && instances.iter().zip(&self.mesh_of).zip(&self.cofactor).all(|((i, &m), c)| {
                i.mesh == m
                    && is_valid_transform(&i.transform)
                    && (c.is_some() || i.transform == Mat4::IDENTITY)
            });
        // The raw-C baseline may share the scene: then it cannot change.
        let Some(scene) = Arc::get_mut(&mut self.scene).filter(|_| fits) else { return false };
        let start = Instant::now();
        let moved: Vec<Mat4> = instances
            .iter()
            .zip(&self.cofactor)
            .filter(|(_, c)| c.is_some())
            .map(|(i, _)| i.transform)
            .collect();
        if scene.retransform_instances(&moved).is_err() {
            return false;
        }
        for (c, i) in self.cofactor.iter_mut().zip(instances) {
            if let Some(c) = c {
                *c = InstanceXf::new(i.transform).cofactor;
            }
        }
        self.stats.build_seconds = start.elapsed().as_secs_f64();
        true
    }
}

/// Embree traced by the raw-C baseline (`crate::embree::baseline`): `satrender
/// bench`'s `embree-c` row. Only [`Accel::intersect_blocks`] goes through the C code;
/// everything else is the wrapper's. Not for rendering: it does not re-trace edge
/// ties singly, so its hits may depend on the packet width.
#[derive(Debug)]
pub struct EmbreeCBaseline {
    scene: Arc<CommittedScene>,
    stats: AccelStats,
}

impl Accel for EmbreeCBaseline {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.scene.intersect(ray, false)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded(ray, false)
    }

    fn intersect_blocks(&self, rays: &[RayBlock], hits: &mut [HitBlock]) {
        crate::embree::baseline::trace_blocks(&self.scene, rays, hits);
    }

    fn stats(&self) -> AccelStats {
        AccelStats { backend: "embree-c", ..self.stats.clone() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// Two unit quads (4 triangles, 2 meshes) stacked along z.
    fn two_quads() -> (Vec<Vec3>, Vec<[u32; 3]>, Vec<Vec3>) {
        let quad = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let lifted = quad.iter().map(|p| *p + Vec3::Z).collect();
        (quad, vec![[0, 1, 2], [0, 2, 3]], lifted)
    }

    #[test]
    fn geometry_ids_are_mesh_indices_and_stats_are_filled() {
        let (low, idx, high) = two_quads();
        let meshes = [
            TriangleMesh { positions: &high, indices: &idx },
            TriangleMesh { positions: &low, indices: &idx },
        ];
        let acc = EmbreeAccel::build(&meshes).unwrap();
        let down = Ray::new(Vec3::new(0.7, 0.2, 5.0), -Vec3::Z);
        let up = Ray::new(Vec3::new(0.2, 0.7, -5.0), Vec3::Z);
        // Distances up to Embree's rounding (one ulp off on some CPUs' kernels).
        let h = acc.intersect(&down).unwrap();
        assert_eq!((h.geom_id, h.prim_id), (0, 0));
        assert!((h.t - 4.0).abs() < 4e-6, "{}", h.t);
        let h = acc.intersect(&up).unwrap();
        assert_eq!((h.geom_id, h.prim_id), (1, 1));
        assert!((h.t - 5.0).abs() < 4e-6, "{}", h.t);
        let s = acc.stats();
        assert_eq!((s.backend, s.triangles), ("embree", 4));
        assert!(s.memory_bytes > 2 * (4 * 12 + 4 + 2 * 12), "{s:?}");
        assert!(s.build_seconds > 0.0);
    }

    #[test]
    fn results_do_not_depend_on_width() {
        let (low, idx, high) = two_quads();
        let meshes = [
            TriangleMesh { positions: &low, indices: &idx },
            TriangleMesh { positions: &high, indices: &idx },
        ];
        let acc = EmbreeAccel::build(&meshes).unwrap();
        let rays: Vec<Ray> = (0..37)
            .map(|i| {
                let x = (i % 7) as f32 * 0.2 - 0.1;
                let y = (i / 7) as f32 * 0.2 - 0.1;
                Ray::new(Vec3::new(x, y, 3.0), Vec3::new(0.01 * i as f32, 0.0, -1.0))
            })
            .collect();
        let mut reference = vec![None; rays.len()];
        acc.intersect_packets(&rays, &mut reference, 1);
        assert!(reference.iter().flatten().count() > 10);
        let mut blocked_ref = vec![false; rays.len()];
        acc.occluded_packets(&rays, &mut blocked_ref, 1);
        for width in [2, 3, 4, 5, 7, 8, 9, 13, 16, 40] {
            let mut hits = vec![None; rays.len()];
            acc.intersect_packets(&rays, &mut hits, width);
            assert_eq!(hits, reference, "width {width}");
            let mut blocked = vec![false; rays.len()];
            acc.occluded_packets(&rays, &mut blocked, width);
            assert_eq!(blocked, blocked_ref, "width {width}");
        }
    }

    #[test]
    fn blocks_give_the_packet_results_and_bad_lanes_miss() {
        let (low, idx, high) = two_quads();
        let meshes = [
            TriangleMesh { positions: &low, indices: &idx },
            TriangleMesh { positions: &high, indices: &idx },
        ];
        let acc = EmbreeAccel::build(&meshes).unwrap();
        let mut rays: Vec<Ray> = (0..48)
            .map(|i| {
                // No ray through an edge (the C baseline does not re-trace edge ties).
                let (x, y) = ((i % 8) as f32 * 0.13 - 0.05, (i / 8) as f32 * 0.19 - 0.02);
                Ray::new(Vec3::new(x, y, 3.0), Vec3::new(0.0, 0.0, -1.0))
            })
            .collect();
        rays[3].dir.x = f32::NAN;
        rays[17].org.y = f32::INFINITY;
        rays[20].tnear = -1.0;
        rays[33] = Ray::INACTIVE;
        let mut expected = vec![None; rays.len()];
        acc.intersect_packets(&rays, &mut expected, 16);
        assert!(expected.iter().flatten().count() > 20);
        assert_eq!(
            (expected[3], expected[17], expected[20], expected[33]),
            (None, None, None, None)
        );
        let mut blocks = vec![RayBlock::INACTIVE; 3];
        for (k, r) in rays.iter().enumerate() {
            blocks[k / 16].set(k % 16, r);
        }
        for accel in [&acc as &dyn Accel, &acc.c_baseline()] {
            let mut hits = vec![HitBlock::EMPTY; 3];
            accel.intersect_blocks(&blocks, &mut hits);
            let got: Vec<_> = (0..rays.len()).map(|k| hits[k / 16].get(k % 16)).collect();
            assert_eq!(got, expected, "{}", accel.stats().backend);
        }
    }

    /// Mesh 1 placed directly (identity, drawn once), mesh 0 twice through instances
    /// (one mirroring), those two shifted by `shift`.
    fn three_placements(shift: Vec3) -> [MeshInstance; 3] {
        let mirror = Mat4::from_scale_rotation_translation(
            Vec3::new(-1.5, 1.0, 0.5),
            glam::Quat::from_rotation_y(0.4),
            Vec3::new(3.0, 0.0, 0.0) + shift,
        );
        [
            MeshInstance { mesh: 1, transform: Mat4::IDENTITY },
            MeshInstance {
                mesh: 0,
                transform: Mat4::from_translation(Vec3::new(-3.0, 0.0, 0.0) - shift),
            },
            MeshInstance { mesh: 0, transform: mirror },
        ]
    }

    #[test]
    fn retransformed_instances_answer_as_a_fresh_build() {
        let (low, idx, high) = two_quads();
        let meshes = [
            TriangleMesh { positions: &low, indices: &idx },
            TriangleMesh { positions: &high, indices: &idx },
        ];
        let (before, after) =
            (three_placements(Vec3::ZERO), three_placements(Vec3::new(0.3, 0.1, 0.0)));
        let mut moved =
            EmbreeAccel::build_instanced(InstancedScene { meshes: &meshes, instances: &before })
                .unwrap();
        assert!(moved.retransform(&after));
        let fresh =
            EmbreeAccel::build_instanced(InstancedScene { meshes: &meshes, instances: &after })
                .unwrap();
        let rays: Vec<Ray> = (0..300)
            .map(|k| {
                let x = -4.0 + 8.0 * (k as f32 + 0.37) / 300.0;
                Ray::new(Vec3::new(x, 0.43, 4.0), Vec3::new(0.05, 0.01, -1.0))
            })
            .collect();
        let hits = |a: &EmbreeAccel| rays.iter().map(|r| a.intersect(r)).collect::<Vec<_>>();
        let (a, b) = (hits(&moved), hits(&fresh));
        assert_eq!(a, b);
        assert_ne!(
            a,
            hits(
                &EmbreeAccel::build_instanced(InstancedScene {
                    meshes: &meshes,
                    instances: &before
                })
                .unwrap()
            )
        );
        // The directly placed mesh cannot move; a scene the raw-C baseline shares cannot
        // change.
        let mut direct_moved = after;
        direct_moved[0].transform = Mat4::from_translation(Vec3::X);
        assert!(!moved.retransform(&direct_moved));
        let mut shared = fresh;
        let baseline = shared.c_baseline();
        assert!(!shared.retransform(&before));
        drop(baseline);
        assert!(shared.retransform(&before));
    }

    #[test]
    fn instanced_hits_name_mesh_and_instance_with_world_normals() {
        use crate::accel::brute::BruteForce;
        let (low, idx, high) = two_quads();
        let meshes = [
            TriangleMesh { positions: &low, indices: &idx },
            TriangleMesh { positions: &high, indices: &idx },
        ];
        let instances = three_placements(Vec3::ZERO);
        let scene = InstancedScene { meshes: &meshes, instances: &instances };
        let acc = EmbreeAccel::build_instanced(scene).unwrap();
        let brute = BruteForce::build_instanced(scene).unwrap();
        assert!(acc.is_two_level());
        assert_eq!((acc.stats().triangles, acc.stats().instances), (6, 3));
        let mut seen = [0; 3];
        for k in 0..300 {
            let x = -4.0 + 8.0 * (k as f32 + 0.37) / 300.0;
            let ray = Ray::new(Vec3::new(x, 0.43, 4.0), Vec3::new(0.05, 0.01, -1.0));
            let (a, b) = (acc.intersect(&ray), brute.intersect(&ray));
            assert_eq!(a.map(|h| (h.geom_id, h.inst_id)), b.map(|h| (h.geom_id, h.inst_id)));
            if let (Some(a), Some(b)) = (a, b) {
                seen[a.inst_id as usize] += 1;
                assert!(
                    (a.t - b.t).abs() < 1e-5 * b.t && (a.ng - b.ng).length() < 1e-4,
                    "{a:?} {b:?}"
                );
            }
        }
        assert!(seen.iter().all(|&n| n > 10), "{seen:?}");
    }

    #[test]
    fn bad_index_is_an_accel_error() {
        let pos = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let err = EmbreeAccel::build(&[TriangleMesh { positions: &pos, indices: &[[0, 1, 9]] }])
            .unwrap_err();
        assert!(matches!(err, AccelError::IndexOutOfRange { index: 9, .. }), "{err}");
    }

    #[test]
    fn rays_through_shared_edges_give_the_single_ray_triangle_at_every_width() {
        // A 16x16 grid of quads split along their diagonals, rays aimed exactly at
        // the diagonals and the grid lines: the edge ties where packet kernels and the
        // single-ray kernel may disagree.
        let n = 16;
        let mut pos = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                pos.push(Vec3::new(i as f32 / n as f32, j as f32 / n as f32, 0.0));
            }
        }
        let mut idx = Vec::new();
        let v = |i: u32, j: u32| j * (n + 1) + i;
        for j in 0..n {
            for i in 0..n {
                idx.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                idx.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        let acc = EmbreeAccel::build(&[TriangleMesh { positions: &pos, indices: &idx }]).unwrap();
        let eye = Vec3::new(0.37, 0.41, 3.0);
        let rays: Vec<Ray> = (0..1024)
            .map(|k| {
                let t = k as f32 / 1024.0;
                let target = if k % 2 == 0 { Vec3::new(t, t, 0.0) } else { Vec3::new(t, 0.5, 0.0) };
                Ray::new(eye, target - eye)
            })
            .collect();
        let single: Vec<_> = rays.iter().map(|r| acc.intersect(r)).collect();
        assert!(single.iter().all(Option::is_some));
        for width in [4, 5, 8, 15, 16] {
            let mut hits = vec![None; rays.len()];
            acc.intersect_packets(&rays, &mut hits, width);
            assert_eq!(hits, single, "width {width}");
        }
    }
}
