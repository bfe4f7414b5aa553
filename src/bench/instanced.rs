//! The generated instanced benchmark scene: one bumpy "boulder" mesh placed 10,000 times
//! (a 100 x 100 field, each instance turned, scaled and every third one mirrored), seen
//! from a flyover camera: the two-level structures' throughput row of `satrender bench`.
//!
//! The boulder is a latitude-longitude sphere whose radius is modulated by a few fixed
//! sine harmonics, so the scene is a pure function of its parameters and the same on
//! every machine; the placements come from a fixed integer hash.

use crate::scene::{Aabb, Instance, Material, Mesh, Scene};
use glam::{Mat4, Quat, Vec3};

/// Instances per side of the default instanced scene (100 x 100 = 10,000).
pub const FIELD_SIDE: u32 = 100;

/// Latitude rings of the boulder (its longitude count is twice this): 2 * 48 * 96
/// = 9,216 triangles, minus the poles' degenerate ones.
const RINGS: u32 = 48;

/// Distance between neighbouring instances.
const SPACING: f32 = 3.0;

/// The boulder: a unit sphere bumped by fixed harmonics (radius in 0.8..1.2).
fn boulder() -> Mesh {
    let (nlat, nlon) = (RINGS, 2 * RINGS);
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..=nlat {
        let theta = std::f32::consts::PI * i as f32 / nlat as f32;
        for j in 0..nlon {
            let phi = std::f32::consts::TAU * j as f32 / nlon as f32;
            let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            let r =
                1.0 + 0.12 * (3.0 * phi).sin() * (2.0 * theta).sin() + 0.08 * (5.0 * theta).cos();
            positions.push(d * r);
            normals.push(d);
        }
    }
    let mut indices = Vec::new();
    let v = |i: u32, j: u32| i * nlon + j % nlon;
    for i in 0..nlat {
        for j in 0..nlon {
            let (a, b, c, d) = (v(i, j), v(i, j + 1), v(i + 1, j + 1), v(i + 1, j));
            if i > 0 {
                indices.push([a, b, d]);
            }
            if i + 1 < nlat {
                indices.push([b, c, d]);
            }
        }
    }
    Mesh { name: "boulder".into(), positions, normals, indices, material: 0, ..Mesh::default() }
}

/// A fixed integer hash to `[0, 1)` (Wang-style mixing).
fn hash(mut x: u32) -> f32 {
    x = (x ^ 61) ^ (x >> 16);
    x = x.wrapping_add(x << 3);
    x ^= x >> 4;
    x = x.wrapping_mul(0x27d4_eb2d);
    x ^= x >> 15;
    (x >> 8) as f32 / (1u32 << 24) as f32
}

/// The field with `side` x `side` instances of the boulder.
pub fn instanced_scene(side: u32) -> Scene {
    let mesh = boulder();
    let half = 0.5 * SPACING * side as f32;
    let mut instances = Vec::with_capacity((side * side) as usize);
    let mut bounds = Aabb::EMPTY;
    for k in 0..side * side {
        let (i, j) = (k % side, k / side);
        let s = 0.6 + 0.6 * hash(3 * k);
        let scale = if k % 3 == 0 { Vec3::new(-s, s, s) } else { Vec3::splat(s) };
        let rot = Quat::from_rotation_y(std::f32::consts::TAU * hash(3 * k + 1))
            * Quat::from_rotation_x(0.5 * hash(3 * k + 2));
        let at = Vec3::new(i as f32 * SPACING - half, 0.0, j as f32 * SPACING - half);
        let transform = Mat4::from_scale_rotation_translation(scale, rot, at);
        // Bounds of the radius-1.2 sphere around each placement.
        bounds.grow(at - Vec3::splat(1.2 * s));
        bounds.grow(at + Vec3::splat(1.2 * s));
        instances.push(Instance::new(0, transform));
    }
    let material = Material {
        name: "boulder".into(),
        base_color_factor: glam::Vec4::new(0.55, 0.5, 0.45, 1.0),
        metallic_factor: 0.0,
        roughness_factor: 0.8,
        ..Material::default()
    };
    let eye = Vec3::new(-0.2 * half, 0.35 * half, -1.15 * half);
    let target = Vec3::new(0.1 * half, 0.0, 0.2 * half);
    let camera = super::terrain::flyover_camera(eye, target);
    Scene {
        source: format!("<generated boulder field {side}x{side}>"),
        meshes: vec![mesh],
        instances,
        materials: vec![material],
        cameras: vec![camera],
        bounds,
        ..Scene::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_mesh_many_instances() {
        let s = instanced_scene(4);
        assert_eq!((s.meshes.len(), s.instances.len()), (1, 16));
        let tris = s.meshes[0].indices.len();
        assert_eq!(tris, (2 * RINGS * (2 * RINGS) - 2 * (2 * RINGS)) as usize);
        assert_eq!(s.triangle_count(), 16 * tris);
        assert!(s.instances.iter().filter(|i| i.placement.mirrored).count() >= 5);
        crate::accel::validate_meshes(&s.triangle_meshes()).unwrap();
    }
}
