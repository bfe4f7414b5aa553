//! The pure-Rust BVH against the brute-force reference, its packet paths against its
//! single-ray path, and its SIMD kernels against the scalar reference kernels.

use glam::Vec3;
use satrender::accel::brute::BruteForce;
use satrender::accel::bvh::lanes::{Frustum, Packet, TriLanes};
use satrender::accel::bvh::node::{Node8, WIDTH};
use satrender::accel::bvh::simd::{self, Isa};
use satrender::accel::bvh::triangle::{intersect_lane, Best, RayPre, Tri4};
use satrender::accel::bvh::Bvh;
use satrender::accel::{Accel, TriangleMesh, MAX_PACKET};
use satrender::ray::{Hit, HitBlock, Ray, RayBlock};

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [-1, 1).
    fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 23) as f32 - 1.0
    }
    fn v(&mut self) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f())
    }
}

type Mesh = (Vec<Vec3>, Vec<[u32; 3]>);

/// A soup of `n` small random triangles in the box [-1, 1]^3.
fn soup(rng: &mut Rng, n: usize, size: f32) -> Mesh {
    let mut pos = Vec::new();
    let mut idx = Vec::new();
    for i in 0..n {
        let c = rng.v();
        for _ in 0..3 {
            pos.push(c + rng.v() * size);
        }
        let b = 3 * i as u32;
        idx.push([b, b + 1, b + 2]);
    }
    (pos, idx)
}

/// A `n x n` grid of quads (two triangles each) in the plane z = `z`, over [-1, 1]^2,
/// with shared vertices; slightly jittered so edges are not axis aligned.
fn grid(n: usize, z: f32, rng: &mut Rng) -> Mesh {
    let mut pos = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let jit = if i == 0 || j == 0 || i == n || j == n { 0.0 } else { 0.3 / n as f32 };
            pos.push(Vec3::new(
                -1.0 + 2.0 * i as f32 / n as f32 + jit * rng.f(),
                -1.0 + 2.0 * j as f32 / n as f32 + jit * rng.f(),
                z + 0.01 * rng.f(),
            ));
        }
    }
    let mut idx = Vec::new();
    let w = (n + 1) as u32;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * w + i;
            idx.push([a, a + 1, a + w + 1]);
            idx.push([a, a + w + 1, a + w]);
        }
    }
    (pos, idx)
}

fn views(meshes: &[Mesh]) -> Vec<TriangleMesh<'_>> {
    meshes.iter().map(|(p, i)| TriangleMesh { positions: p, indices: i }).collect()
}

fn random_rays(rng: &mut Rng, n: usize) -> Vec<Ray> {
    (0..n)
        .map(|i| {
            let org = rng.v() * 2.5;
            let target = rng.v() * 0.8;
            let mut r = Ray::new(org, target - org);
            if i % 7 == 3 {
                r.tnear = 0.3;
                r.tfar = 0.9;
            }
            r
        })
        .collect()
}

/// Coherent groups: a pinhole camera's rays, 4x4 pixel blocks consecutive.
fn camera_rays(w: usize, h: usize, eye: Vec3) -> Vec<Ray> {
    let mut rays = Vec::new();
    for by in (0..h).step_by(4) {
        for bx in (0..w).step_by(4) {
            for y in by..(by + 4).min(h) {
                for x in bx..(bx + 4).min(w) {
                    let px = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0;
                    let py = (y as f32 + 0.5) / h as f32 * 2.0 - 1.0;
                    let dir = Vec3::new(px, py, 0.0) * 0.9 - eye;
                    rays.push(Ray::new(eye, dir));
                }
            }
        }
    }
    rays
}

fn assert_hits_eq(a: &Option<Hit>, b: &Option<Hit>, what: &str, i: usize) {
    assert_eq!(a, b, "{what}: ray {i}");
}

fn check_against_brute(meshes: &[Mesh], rays: &[Ray]) -> usize {
    let v = views(meshes);
    let brute = BruteForce::build(&v).unwrap();
    let mut hits = 0;
    for isa in Isa::available() {
        let bvh = Bvh::build(&v).unwrap().with_isa(isa);
        assert_eq!(bvh.isa(), isa);
        for (i, r) in rays.iter().enumerate() {
            let want = brute.intersect(r);
            assert_hits_eq(&want, &bvh.intersect(r), isa.name(), i);
            assert_eq!(brute.occluded(r), bvh.occluded(r), "{} occlusion ray {i}", isa.name());
            hits += want.is_some() as usize;
        }
    }
    hits
}

#[test]
fn random_soups_match_brute_force() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for (n, size) in [(1, 0.5), (3, 0.4), (37, 0.3), (500, 0.15), (3000, 0.05)] {
        let meshes = vec![soup(&mut rng, n, size), soup(&mut rng, n / 2 + 1, size)];
        let rays = random_rays(&mut rng, 600);
        let hits = check_against_brute(&meshes, &rays);
        if n >= 37 {
            assert!(hits > 50, "n={n}: only {hits} hits, test too weak");
        }
    }
}

#[test]
fn stats_report_build_and_sah() {
    let mut rng = Rng(7);
    let meshes = vec![soup(&mut rng, 2000, 0.05)];
    let bvh = Bvh::build(&views(&meshes)).unwrap();
    let s = bvh.stats();
    assert_eq!(s.backend, "bvh");
    assert_eq!(s.triangles, 2000);
    assert!(s.memory_bytes >= 2000 * 36, "{}", s.memory_bytes);
    let sah = s.sah_cost.expect("sah");
    // A tree is at least as costly as visiting the root and one triangle, and a good
    // one is far cheaper than testing everything.
    assert!(sah > 1.0 && sah < 200.0, "sah {sah}");
    assert!(s.build_seconds >= 0.0);
}

#[test]
fn packets_equal_single_rays_for_every_width() {
    let mut rng = Rng(42);
    let meshes = vec![grid(24, 0.0, &mut rng), soup(&mut rng, 800, 0.1)];
    let v = views(&meshes);
    let mut rays = camera_rays(13, 11, Vec3::new(0.1, -0.2, 3.0));
    rays.extend(random_rays(&mut rng, 97));
    // Padding and a few inactive rays in the middle of groups.
    for i in (5..rays.len()).step_by(29) {
        rays[i] = Ray::INACTIVE;
    }
    for isa in Isa::available() {
        let bvh = Bvh::build(&v).unwrap().with_isa(isa);
        let single: Vec<Option<Hit>> = rays.iter().map(|r| bvh.intersect(r)).collect();
        let single_occ: Vec<bool> = rays.iter().map(|r| bvh.occluded(r)).collect();
        assert!(single.iter().filter(|h| h.is_some()).count() > rays.len() / 2);
        for (i, r) in rays.iter().enumerate() {
            if *r == Ray::INACTIVE {
                assert!(single[i].is_none() && !single_occ[i]);
            }
        }
        for width in 1..=MAX_PACKET {
            let mut hits = vec![None; rays.len()];
            bvh.intersect_packets(&rays, &mut hits, width);
            for i in 0..rays.len() {
                assert_hits_eq(&single[i], &hits[i], &format!("{} width {width}", isa.name()), i);
            }
            let mut occ = vec![false; rays.len()];
            bvh.occluded_packets(&rays, &mut occ, width);
            assert_eq!(single_occ, occ, "{} occlusion width {width}", isa.name());
        }
        // The structure-of-arrays block path gives the same hits.
        let mut blocks = vec![RayBlock::INACTIVE; rays.len().div_ceil(16)];
        for (k, r) in rays.iter().enumerate() {
            blocks[k / 16].set(k % 16, r);
        }
        let mut hits = vec![HitBlock::EMPTY; blocks.len()];
        bvh.intersect_blocks(&blocks, &mut hits);
        for i in 0..rays.len() {
            let h = hits[i / 16].get(i % 16);
            assert_hits_eq(&single[i], &h, &format!("{} blocks", isa.name()), i);
        }
    }
}

#[test]
fn simd_traversal_equals_scalar_traversal() {
    let mut rng = Rng(99);
    let meshes = vec![soup(&mut rng, 4000, 0.08), grid(16, 0.2, &mut rng)];
    let v = views(&meshes);
    let scalar = Bvh::build(&v).unwrap().with_isa(Isa::Scalar);
    let mut rays = random_rays(&mut rng, 2000);
    rays.extend(camera_rays(16, 16, Vec3::new(0.0, 0.0, 2.5)));
    let want: Vec<_> = rays.iter().map(|r| scalar.intersect(r)).collect();
    for isa in Isa::available() {
        let bvh = Bvh::build(&v).unwrap().with_isa(isa);
        for (i, r) in rays.iter().enumerate() {
            assert_hits_eq(&want[i], &bvh.intersect(r), isa.name(), i);
        }
        let mut hits = vec![None; rays.len()];
        bvh.intersect_packets(&rays, &mut hits, 16);
        assert_eq!(want, hits, "{} packets", isa.name());
    }
}

#[test]
fn simd_kernels_equal_scalar_kernels() {
    let mut rng = Rng(5);
    let isas = Isa::available();
    eprintln!("kernel sets on this CPU: {:?}", isas);
    let mut node_hits = 0;
    let mut tri_hits = 0;
    let mut box_hits = 0;
    let mut frustum_kept = 0;
    for _ in 0..3000 {
        // A node with a random number of random (sometimes flat) children.
        let mut n = Node8::empty();
        let k = 1 + (rng.next() % WIDTH as u64) as usize;
        for c in 0..k {
            let a = rng.v();
            let mut b = a + rng.v().abs() * 0.7;
            if c == 1 {
                b.y = a.y;
            }
            n.set(c, a.to_array(), b.to_array(), c as u32 + 1);
        }
        // Aimed near the first child (and so near the triangles) to get many hits.
        let org = rng.v() * 2.0;
        let (lo, _) = n.child_box(0);
        let mut ray = Ray::new(org, Vec3::from(lo) + rng.v() * 0.5 - org);
        if rng.next().is_multiple_of(5) {
            ray.dir.x = 0.0;
        }
        let pre = RayPre::new(&ray);
        let tfar = if rng.next().is_multiple_of(3) { 1.5 } else { f32::INFINITY };
        let want = simd::node_kernel(Isa::Scalar, &n, &pre, tfar);
        node_hits += want.0.count_ones();
        for &isa in &isas {
            let got = simd::node_kernel(isa, &n, &pre, tfar);
            assert_eq!(want.0, got.0, "{} node mask", isa.name());
            for c in 0..WIDTH {
                if want.0 & (1 << c) != 0 {
                    assert_eq!(want.1[c], got.1[c], "{} node dist", isa.name());
                }
            }
        }
        // A block of 1..=4 triangles, some sharing an edge with the first.
        let mut blk = Tri4::empty();
        let count = 1 + (rng.next() % 4) as usize;
        for l in 0..count {
            for vtx in 0..3 {
                let p =
                    if l > 0 && vtx < 2 { blk.vertex(vtx, 0) } else { ray.at(1.0) + rng.v() * 0.5 };
                for a in 0..3 {
                    blk.p[vtx][a][l] = p[a];
                }
            }
            blk.id[l] = l as u32 * 3;
        }
        let mut want = Best::new(ray.tfar);
        simd::block_kernel(Isa::Scalar, &blk, count, &pre, &mut want);
        tri_hits += (want.id != u32::MAX) as usize;
        for &isa in &isas {
            let mut got = Best::new(ray.tfar);
            simd::block_kernel(isa, &blk, count, &pre, &mut got);
            assert_eq!(want, got, "{} block", isa.name());
        }
        // A packet of up to 16 rays against one of the boxes.
        let m = 1 + (rng.next() % MAX_PACKET as u64) as usize;
        let base = rng.v() * 2.0;
        let (lo, hi) = n.child_box(0);
        let rays: Vec<Ray> = (0..m)
            .map(|i| {
                if i % 6 == 5 {
                    Ray::INACTIVE
                } else {
                    let o = base + rng.v() * 0.1;
                    Ray::new(o, Vec3::from(lo) + rng.v() * 0.3 - o)
                }
            })
            .collect();
        let (p, active) = Packet::new(&rays);
        let want = simd::packet_box_kernel(Isa::Scalar, &p, lo, hi, active);
        box_hits += want.count_ones();
        for &isa in &isas {
            for d in [0.5f32, 2.0, f32::INFINITY, f32::NAN] {
                let want = simd::open_lanes_kernel(Isa::Scalar, &p, d, active);
                assert_eq!(
                    want,
                    simd::open_lanes_kernel(isa, &p, d, active),
                    "{} open",
                    isa.name()
                );
            }
        }
        for &isa in &isas {
            assert_eq!(
                want,
                simd::packet_box_kernel(isa, &p, lo, hi, active),
                "{} packet box",
                isa.name()
            );
        }
        // The group (frustum) test: equal across kernels, and conservative: every child
        // some active ray hits on its own is kept for the group.
        if active != 0 {
            let f = Frustum::new(&p, active);
            let want = simd::frustum_kernel(Isa::Scalar, &n, &f, tfar);
            for &isa in &isas {
                assert_eq!(want, simd::frustum_kernel(isa, &n, &f, tfar), "{} frustum", isa.name());
            }
            for (l, r) in rays.iter().enumerate() {
                if active & (1 << l) != 0 {
                    let own = simd::node_kernel(Isa::Scalar, &n, &RayPre::new(r), tfar);
                    assert_eq!(own.0 & !want.0, 0, "frustum dropped a child ray {l} hits");
                    for c in 0..WIDTH {
                        if own.0 & (1 << c) != 0 {
                            assert!(want.1[c] <= own.1[c], "frustum entry not a lower bound");
                        }
                    }
                    frustum_kept += own.0.count_ones();
                }
            }
        }
    }
    assert!(
        node_hits > 500 && tri_hits > 300 && box_hits > 1000 && frustum_kept > 1000,
        "weak test: {node_hits} {tri_hits} {box_hits} {frustum_kept}"
    );
}

#[test]
fn lane_range_kernels_equal_the_scalar_reduction() {
    // Masked min/max over 16 lanes (the frustum set-up and the packet's far bound):
    // NaN lanes are skipped, empty masks give (+inf, -inf), every kernel set agrees.
    let mut rng = Rng(21);
    for it in 0..2000 {
        let mut x = [0f32; MAX_PACKET];
        for (l, v) in x.iter_mut().enumerate() {
            *v = match (it + l) % 13 {
                0 => f32::NAN,
                1 => f32::INFINITY,
                2 => -0.0,
                _ => rng.f() * 100.0,
            };
        }
        let mask = match it % 5 {
            0 => 0,
            1 => u16::MAX,
            _ => rng.next() as u16,
        };
        let want = simd::lane_range_kernel(Isa::Scalar, &x, mask);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (l, &v) in x.iter().enumerate() {
            if mask & (1 << l) != 0 && !v.is_nan() {
                (lo, hi) = (lo.min(v), hi.max(v));
            }
        }
        assert_eq!(want, (lo, hi), "scalar reference, mask {mask:#06x}");
        for isa in Isa::available() {
            assert_eq!(simd::lane_range_kernel(isa, &x, mask), want, "{}", isa.name());
        }
    }
}

#[test]
fn packet_triangle_kernel_equals_single_ray_test() {
    // One triangle against up to 16 rays at once must give, lane by lane, exactly the
    // single-ray watertight result (edge lanes are flagged for the per-ray fallback).
    let mut rng = Rng(11);
    let isas = Isa::available();
    let (mut hits, mut edges, mut shared) = (0, 0, 0);
    for it in 0..3000 {
        let mut blk = Tri4::empty();
        let count = 1 + (rng.next() % 4) as usize;
        let centre = rng.v();
        for l in 0..count {
            for vtx in 0..3 {
                // Lanes after the first share an edge with it; some triangles are tiny.
                let p = if l > 0 && vtx < 2 {
                    blk.vertex(vtx, 0)
                } else {
                    centre + rng.v() * if it % 7 == 0 { 1e-3 } else { 0.5 }
                };
                for a in 0..3 {
                    blk.p[vtx][a][l] = p[a];
                }
            }
            blk.id[l] = l as u32;
        }
        // A coherent group: one origin (or nearby origins), directions spread over the
        // block; some aimed exactly at a vertex or an edge midpoint.
        let m = 1 + (rng.next() % MAX_PACKET as u64) as usize;
        let eye = centre + rng.v().normalize_or(Vec3::Z) * 3.0;
        let shared_origin = it % 2 == 0;
        let rays: Vec<Ray> = (0..m)
            .map(|i| {
                let o = if shared_origin { eye } else { eye + rng.v() * 0.05 };
                let aim = match i % 5 {
                    0 => blk.vertex(0, 0),
                    1 => (blk.vertex(0, 0) + blk.vertex(1, 0)) * 0.5,
                    _ => centre + rng.v() * 0.4,
                };
                let mut r = Ray::new(o, aim - o);
                if it % 11 == 0 && i % 3 == 1 {
                    r.dir = rng.v();
                    r.dir.y = 0.0;
                }
                if i % 4 == 3 {
                    r.tfar = 3.0;
                }
                if i % 9 == 8 {
                    r = Ray::INACTIVE;
                }
                r
            })
            .collect();
        let (p, active) = Packet::new(&rays);
        let pres: Vec<RayPre> = rays.iter().map(RayPre::new).collect();
        // The packet's lane-parallel setup equals the single-ray one.
        let mut perms = Vec::new();
        for (l, pre) in pres.iter().enumerate() {
            if active & (1 << l) != 0 {
                let w = &pre.w;
                assert_eq!([0, 1, 2].map(|a| p.inv[a][l]), pre.inv, "lane {l} inv");
                assert_eq!([p.shear[0][l], p.shear[1][l], p.shear[2][l]], [w.sx, w.sy, w.sz]);
                perms.push([w.kx, w.ky, w.kz]);
            }
        }
        perms.dedup();
        assert_eq!(p.perm.is_some(), perms.len() == 1, "uniform permutation flag");
        let Some(perm) = p.perm else { continue };
        assert_eq!(perm, perms[0]);
        shared += 1;
        for tri in 0..count {
            let mut want = TriLanes::new();
            let w = simd::packet_tri_kernel(Isa::Scalar, &blk, tri, &p, perm, active, &mut want);
            assert_eq!(w.0 & w.1, 0, "a lane is both hit and edge");
            assert_eq!((w.0 | w.1) & !active, 0, "inactive lane reported");
            for (l, pre) in pres.iter().enumerate() {
                if active & (1 << l) == 0 {
                    continue;
                }
                let single = intersect_lane(&blk, tri, pre, rays[l].tfar);
                if w.1 & (1 << l) != 0 {
                    edges += 1;
                    continue;
                }
                let got = (w.0 & (1 << l) != 0).then(|| (want.t[l], want.u[l], want.v[l]));
                assert_eq!(single.map(|h| (h.t, h.u, h.v)), got, "lane {l} vs single ray");
                hits += got.is_some() as usize;
            }
            for &isa in &isas {
                let mut out = TriLanes::new();
                let g = simd::packet_tri_kernel(isa, &blk, tri, &p, perm, active, &mut out);
                assert_eq!(w, g, "{} packet triangle masks", isa.name());
                for l in 0..MAX_PACKET {
                    if w.0 & (1 << l) != 0 {
                        let a = (want.t[l], want.u[l], want.v[l]);
                        assert_eq!(a, (out.t[l], out.u[l], out.v[l]), "{} lane {l}", isa.name());
                    }
                }
            }
        }
    }
    assert!(hits > 2000 && edges > 20 && shared > 1500, "weak test: {hits} {edges} {shared}");
}

#[test]
fn shared_edges_never_leak() {
    // Rays aimed exactly at grid vertices and edge midpoints of a closed-looking grid:
    // the watertight test must report a hit for every one (Woop et al. 2013).
    let mut rng = Rng(3);
    let n = 32;
    let meshes = vec![grid(n, 0.0, &mut rng)];
    let v = views(&meshes);
    let bvh = Bvh::build(&v).unwrap();
    let brute = BruteForce::build(&v).unwrap();
    let (pos, idx) = &meshes[0];
    let mut rays = Vec::new();
    for tri in idx {
        let (a, b, c) = (pos[tri[0] as usize], pos[tri[1] as usize], pos[tri[2] as usize]);
        for target in [a, (a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5, b * 0.25 + c * 0.75] {
            // Skip the outer boundary, where there is genuinely nothing on the far side.
            if target.x.abs() >= 0.999 || target.y.abs() >= 0.999 {
                continue;
            }
            for eye in [Vec3::new(0.3, 0.2, 2.0), Vec3::new(-1.7, 0.9, 1.1)] {
                rays.push(Ray::new(eye, target - eye));
            }
        }
    }
    assert!(rays.len() > 10000);
    let mut hits = vec![None; rays.len()];
    bvh.intersect_packets(&rays, &mut hits, 16);
    for (i, r) in rays.iter().enumerate() {
        let h = bvh.intersect(r);
        assert!(h.is_some(), "ray {i} leaked through a shared edge: {r:?}");
        assert_eq!(h, hits[i]);
        assert_eq!(h, brute.intersect(r), "ray {i}");
        assert!(bvh.occluded(r));
    }
}

#[test]
fn degenerate_and_empty_meshes() {
    let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
    // No meshes, an empty mesh, and meshes of only degenerate triangles.
    let line = vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
    let point = vec![Vec3::ONE; 3];
    let cases: Vec<Vec<TriangleMesh<'_>>> = vec![
        vec![],
        vec![TriangleMesh { positions: &[], indices: &[] }],
        vec![TriangleMesh { positions: &line, indices: &[[0, 1, 2]] }],
        vec![TriangleMesh { positions: &point, indices: &[[0, 1, 2], [2, 1, 0], [0, 0, 0]] }],
    ];
    for (k, meshes) in cases.iter().enumerate() {
        let bvh = Bvh::build(meshes).unwrap();
        assert!(bvh.intersect(&ray).is_none(), "case {k}");
        assert!(!bvh.occluded(&ray), "case {k}");
        let rays = vec![ray; 7];
        let mut hits = vec![
            Some(Hit {
                t: 0.0,
                geom_id: 0,
                inst_id: 0,
                prim_id: 0,
                u: 0.0,
                v: 0.0,
                ng: Vec3::ZERO
            });
            7
        ];
        bvh.intersect_packets(&rays, &mut hits, 5);
        assert!(hits.iter().all(|h| h.is_none()), "case {k}");
    }
    // Degenerate triangles next to a real one: the real one is still found, with the
    // right ids (geometry 2, primitive 1) and barycentrics.
    let tri = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let meshes = vec![
        TriangleMesh { positions: &[], indices: &[] },
        TriangleMesh { positions: &point, indices: &[[0, 1, 2]] },
        TriangleMesh { positions: &tri, indices: &[[0, 0, 1], [0, 1, 2]] },
    ];
    let bvh = Bvh::build(&meshes).unwrap();
    let h = bvh.intersect(&ray).expect("hit");
    assert_eq!((h.geom_id, h.prim_id, h.t, h.u, h.v), (2, 1, 1.0, 0.25, 0.5));
    assert_eq!(h.ng, Vec3::Z);
    // Invalid input is an error, not a panic.
    let bad = [TriangleMesh { positions: &tri, indices: &[[0, 1, 9]] }];
    assert!(Bvh::build(&bad).is_err());
    let nan = vec![Vec3::NAN, Vec3::X, Vec3::Y];
    assert!(Bvh::build(&[TriangleMesh { positions: &nan, indices: &[[0, 1, 2]] }]).is_err());
}

#[test]
fn many_identical_triangles_build_shallow_and_tie_break_by_id() {
    // 10k copies of one triangle: no SAH split exists; the builder must still terminate
    // with a bounded depth, and the hit is the smallest id (as brute force reports).
    let pos = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let idx = vec![[0u32, 1, 2]; 10_000];
    let meshes = [TriangleMesh { positions: &pos, indices: &idx }];
    let bvh = Bvh::build(&meshes).unwrap();
    let ray = Ray::new(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z);
    let h = bvh.intersect(&ray).unwrap();
    assert_eq!((h.geom_id, h.prim_id), (0, 0));
    let mut hits = vec![None; 16];
    bvh.intersect_packets(&[ray; 16], &mut hits, 16);
    assert!(hits.iter().all(|x| *x == Some(h)));
}

/// Agreement with Embree (robust mode) on primary rays: the same (geometry, primitive)
/// for at least 99.99% of rays, and every disagreement an edge tie (both backends hit
/// at the same distance, or one ray grazes an edge within float precision).
#[cfg(feature = "embree")]
mod embree_agreement {
    use super::*;
    use satrender::accel::embree_backend::EmbreeAccel;
    use std::path::PathBuf;

    fn models_dir() -> PathBuf {
        std::env::var_os("SATRENDER_MODELS")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models"))
    }

    fn near_edge(h: &Hit) -> bool {
        h.u.min(h.v).min(1.0 - h.u - h.v) < 1e-3
    }

    /// Traces a pinhole view of `meshes` with both backends; returns (rays, agreeing).
    fn compare(meshes: &[TriangleMesh<'_>], res: usize) -> (usize, usize) {
        let bvh = Bvh::build(meshes).expect("bvh");
        let emb = EmbreeAccel::build(meshes).expect("embree");
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for m in meshes {
            for &p in m.positions {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let (c, r) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
        let eye = c + Vec3::new(0.3, 0.2, 1.0).normalize() * 1.6 * r;
        let fwd = (c - eye).normalize();
        let right = fwd.cross(Vec3::Y).normalize();
        let up = right.cross(fwd);
        let mut rays = Vec::new();
        for y in 0..res {
            for x in 0..res {
                let px = (x as f32 + 0.5) / res as f32 * 2.0 - 1.0;
                let py = (y as f32 + 0.5) / res as f32 * 2.0 - 1.0;
                rays.push(Ray::new(eye, fwd + (right * px - up * py) * 0.5));
            }
        }
        let mut ours = vec![None; rays.len()];
        bvh.intersect_packets(&rays, &mut ours, 16);
        let mut theirs = vec![None; rays.len()];
        emb.intersect_packets(&rays, &mut theirs, 16);
        let mut agree = 0;
        let mut hits = 0;
        for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
            match (a, b) {
                (None, None) => agree += 1,
                (Some(a), Some(b)) if (a.geom_id, a.prim_id) == (b.geom_id, b.prim_id) => {
                    assert!((a.t - b.t).abs() <= 1e-4 * a.t.abs().max(1.0), "ray {i}: {a:?} {b:?}");
                    agree += 1;
                    hits += 1;
                }
                (Some(a), Some(b)) => {
                    let tie = (a.t - b.t).abs() <= 1e-4 * a.t.abs().max(1.0)
                        && (near_edge(a) || near_edge(b));
                    assert!(tie, "ray {i}: not an edge tie: bvh {a:?} embree {b:?}");
                }
                (Some(h), None) | (None, Some(h)) => {
                    assert!(near_edge(h), "ray {i}: one backend missed a non-edge hit {h:?}");
                }
            }
        }
        assert!(hits > rays.len() / 10, "too few hits ({hits}) to mean anything");
        (rays.len(), agree)
    }

    #[test]
    fn bvh_and_embree_agree_on_damaged_helmet() {
        let path = models_dir().join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb");
        assert!(
            path.exists(),
            "DamagedHelmet not found at {} (set SATRENDER_MODELS)",
            path.display()
        );
        let scene = satrender::scene::load::load(&path, &Default::default()).expect("load");
        let meshes = scene.triangle_meshes();
        let (n, agree) = compare(&meshes, 300);
        eprintln!("DamagedHelmet: {agree} of {n} rays agree");
        assert!(agree as f64 >= 0.9999 * n as f64, "{agree} of {n}");
    }

    #[test]
    fn bvh_and_embree_agree_on_grids_and_soups() {
        let mut rng = Rng(11);
        let owned =
            vec![grid(40, 0.0, &mut rng), soup(&mut rng, 3000, 0.05), grid(8, 0.5, &mut rng)];
        let (n, agree) = compare(&views(&owned), 256);
        eprintln!("grids and soups: {agree} of {n} rays agree");
        assert!(agree as f64 >= 0.9999 * n as f64, "{agree} of {n}");
    }
}
