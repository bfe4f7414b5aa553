//! Two-level BVH for instanced scenes (the structure Embree builds from
//! `RTC_GEOMETRY_TYPE_INSTANCE`): each mesh is one flat [`Bvh`] in object space, built
//! once however many instances place it; a top-level binary tree over the instances'
//! world boxes finds the instances a ray may meet, and the ray is mapped into each one's
//! object space ([`InstanceXf::ray_to_object`]; `t` and barycentrics carry over) to
//! traverse its mesh's tree with the same SIMD kernels as a flat scene.
//!
//! Memory is the meshes' trees plus `O(instances)` (a transform pair and a top-level
//! node or two per instance), so it grows with the number of meshes, not of instances.
//!
//! Ties at exactly equal `t` between instances go to the smaller instance id (within an
//! instance, the flat tree's smaller-primitive rule applies), so single rays and packets
//! agree whatever order the top level visits instances in.

use super::simd;
use super::triangle::{Best, NO_TRIANGLE};
use super::Bvh;
use crate::accel::instance::{
    is_valid_transform, mesh_bounds, validate_instances, world_box, InstanceXf,
};
use crate::accel::{
    validate_meshes, Accel, AccelError, AccelStats, InstancedScene, MeshInstance, MAX_PACKET,
};
use crate::ray::{Hit, Ray};
use glam::Vec3;

/// Instances per top-level leaf.
const TOP_LEAF: usize = 2;

/// A node of the top-level tree. Inner nodes have `count == 0`, their left child right
/// after them and the right child at `index`; leaves hold `order[index..index + count]`.
#[derive(Clone, Copy, Debug)]
struct TopNode {
    lo: Vec3,
    hi: Vec3,
    index: u32,
    count: u32,
}

/// One placed mesh.
struct Placed {
    mesh: u32,
    xf: InstanceXf,
}

/// The two-level BVH: immutable after [`InstancedBvh::build`], shareable across threads.
pub struct InstancedBvh {
    /// One flat tree per mesh (geometry id `g` is `bottoms[g]`).
    bottoms: Vec<Bvh>,
    instances: Vec<Placed>,
    top: Vec<TopNode>,
    /// Instance ids in top-level leaf order.
    order: Vec<u32>,
    /// Object-space box of each mesh (`None`: no triangles), for re-placing instances.
    object_boxes: Vec<Option<(Vec3, Vec3)>>,
    stats: AccelStats,
}

/// The top level over `instances` of meshes with `object_boxes`: per-instance
/// transforms, the tree and its leaf order.
fn place(
    instances: &[MeshInstance],
    object_boxes: &[Option<(Vec3, Vec3)>],
) -> (Vec<Placed>, Vec<TopNode>, Vec<u32>) {
    let placed: Vec<Placed> = instances
        .iter()
        .map(|i| Placed { mesh: i.mesh, xf: InstanceXf::new(i.transform) })
        .collect();
    // World boxes of the instances whose mesh has triangles.
    let mut items: Vec<(u32, Vec3, Vec3)> = instances
        .iter()
        .enumerate()
        .filter_map(|(k, inst)| {
            let (lo, hi) = object_boxes[inst.mesh as usize]?;
            let (lo, hi) = world_box(&inst.transform, lo, hi);
            Some((k as u32, lo, hi))
        })
        .collect();
    // Exactly the nodes the median split makes: no growth slack per instance.
    let mut top = Vec::with_capacity(top_nodes(items.len()));
    if !items.is_empty() {
        build_top(&mut items, 0, &mut top);
    }
    let order = items.iter().map(|i| i.0).collect();
    (placed, top, order)
}

/// The smallest float above `t` (for accepting a tie with a larger instance id).
fn next_up(t: f32) -> f32 {
    if t.is_finite() && t >= 0.0 {
        f32::from_bits(t.to_bits() + 1)
    } else {
        t
    }
}

/// Slab test of `lo..hi` against `org + t dir` (`inv = 1 / dir`) over `[tnear, tfar]`,
/// widened by a few ulps so that rounding never drops an instance the ray meets.
#[inline]
fn slab(lo: Vec3, hi: Vec3, org: Vec3, inv: Vec3, tnear: f32, tfar: f32) -> Option<f32> {
    let t0 = (lo - org) * inv;
    let t1 = (hi - org) * inv;
    // `f32::max`/`min` drop a NaN operand (0 * inf for an axis-parallel ray on a slab).
    let tmin = t0.min(t1).max_element().max(tnear);
    let tmax = t0.max(t1).min_element().min(tfar) * 1.000_001;
    (tmin <= tmax).then_some(tmin)
}

impl InstancedBvh {
    /// Validates meshes and instances, builds one tree per mesh and the top level.
    pub fn build(scene: InstancedScene<'_>) -> Result<Self, AccelError> {
        let start = std::time::Instant::now();
        validate_meshes(scene.meshes)?;
        validate_instances(scene.meshes, scene.instances)?;
        let bottoms = scene
            .meshes
            .iter()
            .map(|m| Bvh::build(std::slice::from_ref(m)))
            .collect::<Result<Vec<_>, _>>()?;
        let object_boxes: Vec<_> = scene.meshes.iter().map(mesh_bounds).collect();
        let (instances, top, order) = place(scene.instances, &object_boxes);
        let triangles = instances.iter().map(|p| scene.meshes[p.mesh as usize].indices.len()).sum();
        let memory_bytes = bottoms.iter().map(|b| b.stats.memory_bytes).sum::<usize>()
            + top.len() * std::mem::size_of::<TopNode>()
            + order.len() * 4
            + instances.len() * std::mem::size_of::<Placed>();
        let stats = AccelStats {
            backend: "bvh",
            triangles,
            instances: instances.len(),
            build_seconds: start.elapsed().as_secs_f64(),
            memory_bytes,
            sah_cost: None,
        };
        Ok(Self { bottoms, instances, top, order, object_boxes, stats })
    }

    /// Visits, near to far by box entry, every instance whose world box `ray` meets
    /// before `limit()`; `visit` gets the instance id.
    #[inline]
    fn walk(&self, ray: &Ray, limit: impl Fn() -> f32, mut visit: impl FnMut(u32) -> bool) {
        if self.top.is_empty() || !super::traverse::ray_is_live(ray) {
            return;
        }
        let inv = ray.dir.recip();
        // The flat traversal's inline stack: no allocation per ray.
        let mut stack = super::traverse::Stack::new((0u32, 0f32));
        let mut cur = 0u32;
        loop {
            let n = &self.top[cur as usize];
            if n.count > 0 {
                for &k in &self.order[n.index as usize..(n.index + n.count) as usize] {
                    if !visit(k) {
                        return;
                    }
                }
            } else {
                let (l, r) = (cur + 1, n.index);
                let (nl, nr) = (&self.top[l as usize], &self.top[r as usize]);
                let tf = limit();
                let dl = slab(nl.lo, nl.hi, ray.org, inv, ray.tnear, tf);
                let dr = slab(nr.lo, nr.hi, ray.org, inv, ray.tnear, tf);
                match (dl, dr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b { ((l, a), (r, b)) } else { ((r, b), (l, a)) };
                        stack.push(far);
                        cur = near.0;
                        continue;
                    }
                    (Some(_), None) => {
                        cur = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        cur = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            loop {
                let Some((c, d)) = stack.pop() else { return };
                if d <= limit() * 1.000_001 {
                    cur = c;
                    break;
                }
            }
        }
    }

    /// The hit of `best` in instance `k`.
    fn hit(&self, k: u32, best: &Best) -> Option<Hit> {
        let p = self.instances.get(k as usize)?;
        let h = self.bottoms.get(p.mesh as usize)?.hit(best)?;
        Some(Hit { geom_id: p.mesh, inst_id: k, ng: p.xf.ng_to_world(h.ng), ..h })
    }

    /// Closest `(instance, best)` of one world-space ray.
    fn closest(&self, ray: &Ray) -> (u32, Best) {
        let best = std::cell::Cell::new((u32::MAX, Best::new(ray.tfar)));
        self.walk(
            ray,
            || best.get().1.t,
            |k| {
                let p = &self.instances[k as usize];
                let bottom = &self.bottoms[p.mesh as usize];
                let (bk, bb) = best.get();
                let mut r = p.xf.ray_to_object(ray);
                // A tie with a smaller instance id must still be found.
                r.tfar = if bb.id != NO_TRIANGLE && k < bk { next_up(bb.t) } else { bb.t };
                let b = simd::closest(bottom.isa, bottom.tree(), &r);
                if b.id != NO_TRIANGLE
                    && (b.t < bb.t || (b.t == bb.t && k < bk) || bb.id == NO_TRIANGLE)
                {
                    best.set((k, b));
                }
                true
            },
        );
        best.get()
    }
}

/// Nodes [`build_top`] makes over `n` items: a leaf for up to [`TOP_LEAF`], else an
/// inner node over the halves `n / 2` and `n - n / 2`.
fn top_nodes(n: usize) -> usize {
    match n {
        0 => 0,
        n if n <= TOP_LEAF => 1,
        n => 1 + top_nodes(n / 2) + top_nodes(n - n / 2),
    }
}

/// Builds the top-level subtree over `items` (instance id, world box) at node index
/// `top.len()`: splits at the median of the box centres along the widest centre axis.
fn build_top(items: &mut [(u32, Vec3, Vec3)], base: u32, top: &mut Vec<TopNode>) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for &(_, l, h) in items.iter() {
        lo = lo.min(l);
        hi = hi.max(h);
        let c = (l + h) * 0.5;
        clo = clo.min(c);
        chi = chi.max(c);
    }
    let me = top.len();
    top.push(TopNode { lo, hi, index: base, count: items.len() as u32 });
    if items.len() <= TOP_LEAF {
        return;
    }
    let ext = chi - clo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| {
        let (ca, cb) = (a.1[axis] + a.2[axis], b.1[axis] + b.2[axis]);
        ca.total_cmp(&cb)
    });
    let (left, right) = items.split_at_mut(mid);
    build_top(left, base, top);
    let r = top.len() as u32;
    build_top(right, base + mid as u32, top);
    top[me].index = r;
    top[me].count = 0;
}

impl Accel for InstancedBvh {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let (k, b) = self.closest(ray);
        if b.id == NO_TRIANGLE {
            return None;
        }
        self.hit(k, &b)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let mut blocked = false;
        self.walk(
            ray,
            || ray.tfar,
            |k| {
                let p = &self.instances[k as usize];
                let bottom = &self.bottoms[p.mesh as usize];
                blocked = simd::any_hit(bottom.isa, bottom.tree(), &p.xf.ray_to_object(ray));
                !blocked
            },
        );
        blocked
    }

    fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], width: usize) {
        let width = width.clamp(1, MAX_PACKET);
        for (rs, hs) in rays.chunks(width).zip(hits.chunks_mut(width)) {
            self.intersect_group(rs, hs);
        }
    }

    fn retransform(&mut self, instances: &[MeshInstance]) -> bool {
        let same_meshes = instances.len() == self.instances.len()
            && instances.iter().zip(&self.instances).all(|(n, p)| n.mesh == p.mesh);
        if !same_meshes || !instances.iter().all(|i| is_valid_transform(&i.transform)) {
            return false;
        }
        let start = std::time::Instant::now();
        (self.instances, self.top, self.order) = place(instances, &self.object_boxes);
        self.stats.build_seconds = start.elapsed().as_secs_f64();
        true
    }

    fn stats(&self) -> AccelStats {
        self.stats.clone()
    }
}

impl InstancedBvh {
    /// Closest hits of a group of up to 16 rays: every instance that some ray of the
    /// group reaches is traced with one packet of the rays that reach it (mapped into its
    /// object space), so the bottom levels run the flat trees' packet kernels. The
    /// result of each ray equals its single-ray answer (same tie rules).
    fn intersect_group(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        let n = rays.len().min(MAX_PACKET);
        let mut best = [(u32::MAX, Best::new(0.0)); MAX_PACKET];
        for (b, r) in best.iter_mut().zip(&rays[..n]) {
            *b = (u32::MAX, Best::new(r.tfar));
        }
        // Instances each ray's top-level walk reaches, in first-reached order; a packet
        // per instance then traces all rays that reach it.
        let mut reach: Vec<(u32, u16)> = Vec::new();
        for (l, r) in rays[..n].iter().enumerate() {
            self.walk(
                r,
                || r.tfar,
                |k| {
                    match reach.iter_mut().find(|e| e.0 == k) {
                        Some(e) => e.1 |= 1 << l,
                        None => reach.push((k, 1 << l)),
                    }
                    true
                },
            );
        }
        let mut obj = [Ray::INACTIVE; MAX_PACKET];
        let mut out = [Best::new(0.0); MAX_PACKET];
        for &(k, lanes) in &reach {
            let p = &self.instances[k as usize];
            let bottom = &self.bottoms[p.mesh as usize];
            for l in 0..n {
                obj[l] = if lanes & (1 << l) != 0 {
                    let (bk, bb) = best[l];
                    let mut r = p.xf.ray_to_object(&rays[l]);
                    r.tfar = if bb.id != NO_TRIANGLE && k < bk { next_up(bb.t) } else { bb.t };
                    r
                } else {
                    Ray::INACTIVE
                };
            }
            simd::packet_closest(bottom.isa, bottom.tree(), &obj[..n], &mut out);
            for l in 0..n {
                let (bk, bb) = best[l];
                let b = out[l];
                if lanes & (1 << l) != 0
                    && b.id != NO_TRIANGLE
                    && (bb.id == NO_TRIANGLE || b.t < bb.t || (b.t == bb.t && k < bk))
                {
                    best[l] = (k, b);
                }
            }
        }
        for (h, &(k, b)) in hits.iter_mut().zip(&best[..n]) {
            *h = if b.id == NO_TRIANGLE { None } else { self.hit(k, &b) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::brute::BruteForce;
    use crate::accel::{MeshInstance, TriangleMesh};
    use glam::{Mat4, Quat};

    /// A unit cube (12 triangles) placed by a grid of rotated, scaled and mirrored
    /// instances; the BVH must give the brute-force hit for random rays.
    #[test]
    fn top_level_reserves_exactly_the_nodes_it_builds() {
        // By hand: 3 items split 1 | 2 (three nodes), 5 split 2 | 3 (1 + 1 + 3).
        assert_eq!([0, 1, 2, 3, 5].map(top_nodes), [0, 1, 1, 3, 5]);
        for n in [1usize, 2, 3, 5, 27, 1000, 1023, 10_000] {
            let mut items: Vec<(u32, Vec3, Vec3)> = (0..n)
                .map(|k| (k as u32, Vec3::splat(k as f32), Vec3::splat(k as f32 + 1.0)))
                .collect();
            let mut top = Vec::with_capacity(top_nodes(n));
            build_top(&mut items, 0, &mut top);
            assert_eq!((top.len(), top.capacity()), (top_nodes(n), top_nodes(n)), "{n}");
        }
    }

    /// The unit cube's 8 corners and 12 outward triangles.
    fn unit_cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let pos = (0..8)
            .map(|c| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32))
            .collect();
        let idx = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        (pos, idx)
    }

    /// 27 instances of mesh 0 on a 3x3x3 grid shifted by `shift`, turned, some mirrored.
    fn cube_field(shift: Vec3) -> Vec<MeshInstance> {
        (0..27u32)
            .map(|i| {
                let (x, y, z) = ((i % 3) as f32, ((i / 3) % 3) as f32, (i / 9) as f32);
                let s = if i % 4 == 0 { Vec3::new(-0.5, 0.7, 0.6) } else { Vec3::splat(0.6) };
                let m = Mat4::from_scale_rotation_translation(
                    s,
                    Quat::from_rotation_y(0.3 * i as f32),
                    Vec3::new(2.0 * x, 2.0 * y, 2.0 * z) + shift * i as f32,
                );
                MeshInstance { mesh: 0, transform: m }
            })
            .collect()
    }

    /// `n` rays from the plane z = -4 towards the field (xorshift, fixed seed).
    fn random_rays(n: usize) -> Vec<Ray> {
        let mut state = 12345u32;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        };
        (0..n)
            .map(|_| {
                let org = Vec3::new(rnd() * 12.0 - 3.0, rnd() * 12.0 - 3.0, -4.0);
                let to = Vec3::new(rnd() * 6.0, rnd() * 6.0, rnd() * 6.0);
                Ray::new(org, to - org)
            })
            .collect()
    }

    #[test]
    fn retransformed_instances_answer_as_a_fresh_build() {
        let (pos, idx) = unit_cube();
        let meshes = [TriangleMesh { positions: &pos, indices: &idx }];
        let (before, after) = (cube_field(Vec3::ZERO), cube_field(Vec3::new(0.05, -0.03, 0.02)));
        let mut moved =
            InstancedBvh::build(InstancedScene { meshes: &meshes, instances: &before }).unwrap();
        assert!(moved.retransform(&after));
        let fresh =
            InstancedBvh::build(InstancedScene { meshes: &meshes, instances: &after }).unwrap();
        let rays = random_rays(600);
        let (mut a, mut b) = (vec![None; rays.len()], vec![None; rays.len()]);
        moved.intersect_packets(&rays, &mut a, 16);
        fresh.intersect_packets(&rays, &mut b, 16);
        assert_eq!(a, b);
        assert!(a.iter().filter(|h| h.is_some()).count() > 100);
        assert!(rays.iter().all(|r| moved.occluded(r) == fresh.occluded(r)));
        // Another mesh, a count change or a singular transform: refused.
        let mut other = after.clone();
        other[3].mesh = 1;
        let mut flat = after.clone();
        flat[0].transform = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0));
        for bad in [other, flat, after[1..].to_vec()] {
            assert!(!moved.retransform(&bad));
        }
    }

    #[test]
    fn two_level_hits_equal_brute_force_through_instances() {
        let (pos, idx) = unit_cube();
        let meshes = [TriangleMesh { positions: &pos, indices: &idx }];
        let instances = cube_field(Vec3::ZERO);
        let scene = InstancedScene { meshes: &meshes, instances: &instances };
        let bvh = InstancedBvh::build(scene).unwrap();
        let brute = BruteForce::build_instanced(scene).unwrap();
        assert_eq!((bvh.stats().triangles, bvh.stats().instances), (27 * 12, 27));
        let rays = random_rays(600);
        let mut packets = vec![None; rays.len()];
        bvh.intersect_packets(&rays, &mut packets, 16);
        let mut hits = 0;
        for (r, p) in rays.iter().zip(&packets) {
            let (a, b) = (bvh.intersect(r), brute.intersect(r));
            assert_eq!(a.map(|h| (h.inst_id, h.prim_id)), b.map(|h| (h.inst_id, h.prim_id)));
            assert_eq!(*p, a);
            if let (Some(a), Some(b)) = (a, b) {
                assert!((a.t - b.t).abs() <= 1e-5 * b.t, "{a:?} {b:?}");
                assert!((a.ng - b.ng).length() <= 1e-4 * b.ng.length());
                hits += 1;
            }
            assert_eq!(bvh.occluded(r), brute.occluded(r));
        }
        assert!(hits > 100, "{hits}");
    }
}
