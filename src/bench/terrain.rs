//! The generated large benchmark scene: a displaced terrain of over 1.5 M triangles
//! seen from a flyover camera.
//!
//! A heightfield of fractal value noise (Musgrave's fBm: octaves of value noise at
//! doubling frequency and halving amplitude; Ebert et al., "Texturing and Modeling: A
//! Procedural Approach") over a square, tessellated into a regular grid and cut into
//! square chunks (one mesh each, so geometry ids vary). The camera looks over the terrain towards
//! the horizon: near slopes, distant sub-pixel triangles, mountains occluding valleys
//! and sky above the ridge line, so hits, misses and silhouettes all occur.
//! Everything is a pure function of the grid index: chunk borders are bit-identical,
//! so the surface is watertight and the scene is the same on every machine.

use crate::scene::{Aabb, Material, Mesh, Projection, Scene, SceneCamera};
use glam::{Vec2, Vec3};

/// Grid quads per side of the default large scene: 875^2 * 2 = 1,531,250 triangles.
pub const LARGE_QUADS: u32 = 875;

/// Chunks per side: the terrain is 5 x 5 = 25 meshes.
const CHUNKS: u32 = 5;

/// Side length of the terrain in world units (centred on the origin, in XZ).
const SIZE: f32 = 100.0;

/// Peak height of the noise in world units.
const HEIGHT: f32 = 14.0;

/// Grid quads per side for at least `triangles` triangles (at least 5 per side; at most
/// 65,535, i.e. 8.6 G triangles, which no limit lets through anyway).
pub fn terrain_quads(triangles: u64) -> u32 {
    let mut q = ((triangles as f64 / 2.0).sqrt() as u64).clamp(CHUNKS as u64, u16::MAX as u64);
    while 2 * q * q < triangles && q < u16::MAX as u64 {
        q += 1;
    }
    q as u32
}

/// Terrain scene with `quads` x `quads` grid cells (two triangles each), at least
/// `CHUNKS` (5) per side.
pub fn terrain_scene(quads: u32) -> Scene {
    let quads = quads.max(CHUNKS);
    let height = |i: u32, j: u32| {
        let p = Vec2::new(i as f32, j as f32) * (SIZE / quads as f32) - Vec2::splat(0.5 * SIZE);
        Vec3::new(p.x, HEIGHT * fbm(p / 25.0), p.y)
    };
    let mut meshes = Vec::new();
    let mut bounds = Aabb::EMPTY;
    for cj in 0..CHUNKS {
        for ci in 0..CHUNKS {
            let (i0, i1) = (ci * quads / CHUNKS, (ci + 1) * quads / CHUNKS);
            let (j0, j1) = (cj * quads / CHUNKS, (cj + 1) * quads / CHUNKS);
            let (nx, nz) = (i1 - i0 + 1, j1 - j0 + 1);
            let mut positions = Vec::with_capacity((nx * nz) as usize);
            let mut normals = Vec::with_capacity((nx * nz) as usize);
            let mut uvs = Vec::with_capacity((nx * nz) as usize);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let p = height(i, j);
                    bounds.grow(p);
                    positions.push(p);
                    // Central differences of the heightfield (one-sided at the border).
                    let (il, ir) = (i.saturating_sub(1), (i + 1).min(quads));
                    let (jl, jr) = (j.saturating_sub(1), (j + 1).min(quads));
                    let dx = height(ir, j) - height(il, j);
                    let dz = height(i, jr) - height(i, jl);
                    normals.push(dz.cross(dx).normalize_or(Vec3::Y));
                    uvs.push(Vec2::new(i as f32, j as f32) / quads as f32 * 8.0);
                }
            }
            let mut indices = Vec::with_capacity(2 * ((nx - 1) * (nz - 1)) as usize);
            for j in 0..nz - 1 {
                for i in 0..nx - 1 {
                    let a = j * nx + i;
                    let (b, c, d) = (a + 1, a + nx, a + nx + 1);
                    // Counter-clockwise seen from above (+Y).
                    indices.push([a, c, b]);
                    indices.push([b, c, d]);
                }
            }
            meshes.push(Mesh {
                name: format!("terrain chunk {ci},{cj}"),
                positions,
                normals,
                tangents: None,
                texcoords: [Some(uvs), None],
                colors: None,
                indices,
                material: 0,
            });
        }
    }
    let eye = Vec3::new(0.0, 28.0, 62.0);
    let target = Vec3::new(0.0, 0.0, -5.0);
    let camera = flyover_camera(eye, target);
    let material = Material {
        name: "terrain".into(),
        base_color_factor: glam::Vec4::new(0.35, 0.42, 0.25, 1.0),
        metallic_factor: 0.0,
        roughness_factor: 0.9,
        ..Material::default()
    };
    Scene {
        source: format!("<generated terrain {quads}x{quads}>"),
        meshes,
        materials: vec![material],
        cameras: vec![camera],
        bounds,
        ..Scene::default()
    }
}

/// Fractal sum of 6 octaves of value noise, roughly in [-1, 1].
fn fbm(p: Vec2) -> f32 {
    let (mut sum, mut amp, mut freq) = (0.0, 0.5, 1.0);
    for octave in 0..6u32 {
        sum += amp * (2.0 * value_noise(p * freq, octave) - 1.0);
        amp *= 0.5;
        freq *= 2.03;
    }
    sum
}

/// Value noise in [0, 1]: hashed lattice values, smoothstep-interpolated.
fn value_noise(p: Vec2, seed: u32) -> f32 {
    let cell = p.floor();
    let f = p - cell;
    let s = f * f * (Vec2::splat(3.0) - 2.0 * f);
    let (x, y) = (cell.x as i32, cell.y as i32);
    let v = |dx: i32, dy: i32| lattice(x.wrapping_add(dx), y.wrapping_add(dy), seed);
    let top = v(0, 0) + (v(1, 0) - v(0, 0)) * s.x;
    let bottom = v(0, 1) + (v(1, 1) - v(0, 1)) * s.x;
    top + (bottom - top) * s.y
}

/// A lattice point's value in [0, 1] from an integer hash (a murmur3-style finaliser).
fn lattice(x: i32, y: i32, seed: u32) -> f32 {
    let mut h = (x as u32)
        .wrapping_mul(0x8da6_b343)
        .wrapping_add((y as u32).wrapping_mul(0xd816_3841))
        .wrapping_add(seed.wrapping_mul(0xcb1a_b31f));
    h ^= h >> 16;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h = h.wrapping_mul(0xc2b2_ae35);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// The generated scenes' camera: a 50-degree perspective at `eye` looking at `target`,
/// +Y up.
pub(crate) fn flyover_camera(eye: Vec3, target: Vec3) -> SceneCamera {
    SceneCamera {
        name: "flyover".into(),
        projection: Projection::Perspective {
            yfov: 50f32.to_radians(),
            aspect_ratio: None,
            znear: 0.1,
            zfar: None,
        },
        camera_to_world: glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Y).inverse(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::validate_meshes;

    #[test]
    fn large_scene_has_over_1_5_million_valid_triangles() {
        let quads = LARGE_QUADS;
        assert!(2 * quads * quads >= 1_500_000);
        let s = terrain_scene(40);
        assert_eq!(s.triangle_count(), 2 * 40 * 40);
        assert_eq!(s.meshes.len(), 25);
        validate_meshes(&s.triangle_meshes()).unwrap();
        assert!(s.bounds.max.y > s.bounds.min.y + 1.0, "{:?}", s.bounds);
        assert!(s.meshes.iter().all(|m| m.normals.len() == m.positions.len()));
        assert!(s.meshes.iter().flat_map(|m| &m.normals).all(|n| n.y > 0.0 && n.is_normalized()));
    }

    #[test]
    fn terrain_quads_reach_the_asked_triangle_count() {
        assert_eq!(terrain_quads(10_000_000), 2237); // 10,008,338 triangles
        assert_eq!(terrain_quads(2 * 875 * 875), 875);
        assert_eq!(terrain_quads(0), CHUNKS);
        for t in [51, 1000, 1_234_567] {
            let q = terrain_quads(t) as u64;
            assert!(2 * q * q >= t && 2 * (q - 1) * (q - 1) < t, "{t}: {q}");
        }
    }

    #[test]
    fn chunk_borders_share_identical_vertices() {
        let s = terrain_scene(10);
        // Chunk (0,0) right column equals chunk (1,0) left column.
        let (a, b) = (&s.meshes[0], &s.meshes[1]);
        let nx_a = 3; // 10 quads / 5 chunks = 2 quads, 3 vertices per row
        for j in 0..3 {
            assert_eq!(a.positions[j * nx_a + 2], b.positions[j * 3]);
        }
    }
}
