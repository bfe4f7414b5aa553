//! `KHR_materials_transmission` / `_volume` through the renderer, against numbers from
//! the specifications and Fresnel/Beer-Lambert physics.
//!
//! The set-up isolates transmitted light: the camera looks along -Z at a slab (or a
//! box) in front of an emissive backdrop of radiance `LE`; the only light is
//! directional and shines along +Z, from behind, so it lights neither the slab's nor
//! the backdrop's front; there is no ambient term and the background is black. An
//! opaque slab is then black, and what is seen through a transmissive one is exactly
//! the backdrop times what the surfaces pass at normal incidence, `1 - F0` each with
//! `F0 = ((ior - 1) / (ior + 1))^2 = 0.04` (glTF appendix B, KHR_materials_ior).

use crate::accel::bvh::Bvh;
use crate::camera::{Camera, CameraModel};
use crate::integrator::IntegratorKind;
use crate::render::{Background, RenderSettings, Renderer};
use crate::scene::{Light, LightKind, Material, Mesh, Scene, Transmission, Volume};
use crate::texture::FilterKind;
use glam::{Mat4, Vec3, Vec4};

/// Backdrop radiance.
const LE: f32 = 2.0;
/// Image size (odd: the centre pixel's ray is the optical axis).
const N: u32 = 17;

/// A box from `lo` to `hi` with outward, counter-clockwise faces.
fn cuboid(lo: Vec3, hi: Vec3, material: usize) -> Mesh {
    let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let e = [Vec3::X, Vec3::Y, Vec3::Z];
    let (mut positions, mut indices) = (Vec::new(), Vec::new());
    for a in 0..3 {
        for s in [1.0f32, -1.0] {
            // u x v = s e_a: the quad winds counter-clockwise seen from outside.
            let (u, v) = (e[(a + 1) % 3] * h, e[(a + 2) % 3] * h * s);
            let fc = c + e[a] * h * s;
            let k = positions.len() as u32;
            positions.extend([fc - u - v, fc + u - v, fc + u + v, fc - u + v]);
            indices.extend([[k, k + 1, k + 2], [k, k + 2, k + 3]]);
        }
    }
    Mesh { name: "box".into(), positions, indices, material, ..Mesh::default() }
}

/// A square in the plane `z` facing +Z.
fn quad(z: f32, half: f32, material: usize) -> Mesh {
    let p = |x: f32, y: f32| Vec3::new(x * half, y * half, z);
    Mesh {
        name: "quad".into(),
        positions: vec![p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        material,
        ..Mesh::default()
    }
}

/// The scene with `front` (material 0) as mesh 0, the backdrop behind it.
fn scene_with(front_material: Material, front: Mesh) -> Scene {
    let mut scene = Scene::default();
    let backdrop = Material {
        base_color_factor: Vec4::new(0.0, 0.0, 0.0, 1.0),
        metallic_factor: 0.0,
        emissive_factor: Vec3::ONE,
        emissive_strength: LE,
        ..Material::default()
    };
    scene.materials = vec![front_material, backdrop];
    scene.meshes = vec![front, quad(-8.0, 20.0, 1)];
    scene.lights.push(Light {
        name: "from behind".into(),
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: 3.0,
        range: None,
        position: Vec3::ZERO,
        direction: Vec3::Z,
    });
    scene
}

/// The mean of the central 5 x 5 pixels of `scene` seen from the origin along -Z (all
/// see the slab within 0.3 degrees of head-on).
fn centre(scene: &Scene, integrator: IntegratorKind, spp: u32) -> Vec3 {
    let cam = Camera::new(
        CameraModel::Perspective { tan_half_fov_y: 0.05 },
        Mat4::IDENTITY,
        N,
        N,
        0.01,
        f32::INFINITY,
    );
    let settings = RenderSettings {
        spp,
        integrator,
        background: Background::Black,
        ..RenderSettings::default()
    };
    let accel = Bvh::build(&scene.triangle_meshes()).unwrap();
    let mut r = Renderer::new(scene, &accel, FilterKind::Sat);
    r.set_environment(None, integrator);
    let (film, _) = r.render(&cam, &settings, &|_| {}).unwrap();
    let px: Vec<Vec4> = film.pixels().map(|p| p.rgba).collect();
    let mut sum = Vec3::ZERO;
    for y in N / 2 - 2..=N / 2 + 2 {
        for x in N / 2 - 2..=N / 2 + 2 {
            sum += px[(y * N + x) as usize].truncate();
        }
    }
    sum / 25.0
}

fn glass(base: Vec3, roughness: f32, volume: Option<Volume>) -> Material {
    Material {
        base_color_factor: base.extend(1.0),
        metallic_factor: 0.0,
        roughness_factor: roughness,
        double_sided: volume.is_none(),
        transmission: Some(Transmission { factor: 1.0, texture: None }),
        volume,
        ..Material::default()
    }
}

fn close(got: Vec3, want: Vec3, tol: f32) -> bool {
    (got - want).abs().max_element() <= tol * want.max_element().max(1e-3)
}

#[test]
fn a_smooth_thin_slab_transmits_one_minus_f_times_base_colour() {
    let base = Vec3::new(0.8, 0.4, 0.2);
    let slab = quad(-3.0, 2.0, 0);
    let want = base * (1.0 - 0.04) * LE;
    // Opaque: nothing lights the slab's front.
    let opaque =
        scene_with(Material { transmission: None, ..glass(base, 0.0, None) }, slab.clone());
    for kind in [IntegratorKind::Direct, IntegratorKind::Path] {
        let got = centre(&opaque, kind, 16);
        assert!(got.max_element() < 1e-3, "{kind:?} opaque slab: {got}");
    }
    let thin = scene_with(glass(base, 0.0, None), slab.clone());
    let direct = centre(&thin, IntegratorKind::Direct, 1);
    eprintln!("thin slab, direct: {direct}, want {want}");
    assert!(close(direct, want, 1e-3), "direct {direct} vs {want}");
    let path = centre(&thin, IntegratorKind::Path, 64);
    eprintln!("thin slab, path: {path}, want {want}");
    assert!(close(path, want, 0.01), "path {path} vs {want}");
    // Half transmission: half of it (the diffuse half is unlit).
    let mut half = glass(base, 0.0, None);
    half.transmission = Some(Transmission { factor: 0.5, texture: None });
    let got = centre(&scene_with(half, slab.clone()), IntegratorKind::Direct, 1);
    assert!(close(got, want * 0.5, 1e-3), "half {got} vs {}", want * 0.5);
    // A rough thin slab still passes (1 - F) of it on average around the axis; the
    // backdrop is uniform, so the blur does not change the centre much.
    let rough = centre(&scene_with(glass(base, 0.4, None), slab), IntegratorKind::Path, 256);
    eprintln!("rough thin slab, path: {rough}");
    assert!(close(rough, want, 0.06), "rough {rough} vs {want}");
}

#[test]
fn a_volume_attenuates_by_beer_lambert_over_its_thickness() {
    // A glass box of depth d = 0.5 (ior 1.5), attenuationColor c at distance 1:
    // sigma_t = -ln c, and head-on the light crosses two interfaces:
    // T = (1 - F)^2 exp(-sigma_t d) / (1 - F^2 exp(-2 sigma_t d)) (the series of
    // internal reflections; the direct integrator follows only the first term).
    let c = Vec3::new(0.1, 0.5, 0.9);
    let d = 0.5;
    let volume = Volume { thickness_factor: d, attenuation_color: c, attenuation_distance: 1.0 };
    let boxed = cuboid(Vec3::new(-2.0, -2.0, -3.5), Vec3::new(2.0, 2.0, -3.0), 0);
    let scene = scene_with(glass(Vec3::ONE, 0.0, Some(volume.clone())), boxed.clone());
    let f = 0.04f32;
    let e = Vec3::new(c.x.powf(d), c.y.powf(d), c.z.powf(d));
    let first = e * ((1.0 - f) * (1.0 - f) * LE);
    let series = first / (Vec3::ONE - e * e * (f * f));
    let direct = centre(&scene, IntegratorKind::Direct, 1);
    eprintln!("volume box, direct: {direct}, want {first}");
    assert!(close(direct, first, 2e-3), "direct {direct} vs {first}");
    let path = centre(&scene, IntegratorKind::Path, 64);
    eprintln!("volume box, path: {path}, want {series}");
    assert!(close(path, series, 0.01), "path {path} vs {series}");
    // No attenuation (infinite distance): only the two Fresnel losses.
    let clear = Volume { attenuation_distance: f32::INFINITY, ..volume };
    let got =
        centre(&scene_with(glass(Vec3::ONE, 0.0, Some(clear)), boxed), IntegratorKind::Direct, 1);
    let want = Vec3::splat((1.0 - f) * (1.0 - f) * LE);
    assert!(close(got, want, 2e-3), "clear {got} vs {want}");
}
