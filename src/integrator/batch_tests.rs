//! Paths in bulk ([`super::batch`]) change no pixel: a scene with cut-outs, a blend,
//! a glass volume, an emitter, a punctual light and an environment renders bit for bit
//! the same one path at a time (`path_batch = 1`, the oracle) and in batches, on 1 and
//! 2 threads, cropped or whole, with the same ray counts.

use crate::accel::bvh::Bvh;
use crate::camera::{Camera, CameraModel};
use crate::environment::{Environment, Rotation};
use crate::integrator::path::tests::uv_sphere;
use crate::integrator::IntegratorKind;
use crate::raster::PixelRect;
use crate::render::{AaMode, Background, RenderSettings, RenderStats, Renderer};
use crate::scene::{AlphaMode, Light, LightKind, Material, Mesh, Scene, Transmission, Volume};
use crate::texture::FilterKind;
use glam::{Mat4, Vec2, Vec3, Vec4};

const W: u32 = 24;
const H: u32 = 20;

/// A square of half-size `half` at `c` in the plane spanned by `u` and `v` (front
/// towards `u x v`), with per-corner vertex alpha `alpha`.
fn square(c: Vec3, u: Vec3, v: Vec3, alpha: [f32; 4], material: usize) -> Mesh {
    let positions = vec![c - u - v, c + u - v, c + u + v, c - u + v];
    let colors = alpha.iter().map(|&a| Vec4::new(1.0, 1.0, 1.0, a)).collect();
    Mesh {
        name: "square".into(),
        positions,
        normals: vec![u.cross(v).normalize(); 4],
        texcoords: [Some(vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]), None],
        colors: Some(colors),
        indices: vec![[0, 1, 2], [0, 2, 3]],
        material,
        ..Mesh::default()
    }
}

/// Floor, glass ball, a diagonal cut-out (MASK on vertex alpha), a half-transparent
/// blend, an emissive panel and a point light.
fn scene() -> Scene {
    let mut s = Scene::default();
    let plain = |rgb: Vec3, rough: f32| Material {
        base_color_factor: rgb.extend(1.0),
        metallic_factor: 0.0,
        roughness_factor: rough,
        double_sided: true,
        ..Material::default()
    };
    s.materials.push(plain(Vec3::new(0.7, 0.6, 0.5), 0.8));
    s.materials.push(Material {
        roughness_factor: 0.15,
        double_sided: false,
        transmission: Some(Transmission { factor: 1.0, texture: None }),
        volume: Some(Volume {
            thickness_factor: 1.0,
            attenuation_color: Vec3::new(0.9, 0.6, 0.4),
            attenuation_distance: 1.5,
        }),
        ..plain(Vec3::ONE, 0.15)
    });
    s.materials.push(Material {
        alpha_mode: AlphaMode::Mask,
        alpha_cutoff: 0.5,
        ..plain(Vec3::new(0.2, 0.8, 0.3), 0.4)
    });
    s.materials.push(Material {
        alpha_mode: AlphaMode::Blend,
        base_color_factor: Vec4::new(0.3, 0.3, 0.9, 0.5),
        ..plain(Vec3::ONE, 0.3)
    });
    s.materials.push(Material {
        emissive_factor: Vec3::new(1.0, 0.9, 0.7),
        emissive_strength: 4.0,
        ..plain(Vec3::ZERO, 1.0)
    });
    s.meshes.push(square(Vec3::new(0.0, -1.0, 0.0), Vec3::X * 4.0, -Vec3::Z * 4.0, [1.0; 4], 0));
    s.meshes.push(uv_sphere(Vec3::new(0.3, -0.2, -0.5), 0.7, 12, 24, 1));
    let cut = [0.0, 1.0, 1.0, 0.0];
    s.meshes.push(square(Vec3::new(-0.9, 0.0, 0.6), Vec3::X * 0.6, Vec3::Y * 0.8, cut, 2));
    s.meshes.push(square(Vec3::new(1.1, 0.1, 0.8), Vec3::X * 0.5, Vec3::Y * 0.6, [1.0; 4], 3));
    s.meshes.push(square(Vec3::new(0.0, 2.0, -1.0), Vec3::X * 0.8, Vec3::Z * 0.5, [1.0; 4], 4));
    s.lights.push(Light {
        name: "point".into(),
        kind: LightKind::Point,
        color: Vec3::ONE,
        intensity: 6.0,
        range: None,
        position: Vec3::new(-1.5, 1.5, 1.5),
        direction: -Vec3::Z,
    });
    s
}

/// A sky gradient with a sun, so environment sampling matters.
fn sky() -> Environment {
    let (w, h) = (64u32, 32u32);
    let mut t = vec![Vec3::ZERO; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            let up = 1.0 - j as f32 / h as f32;
            let sun = (i == 40 && j == 8) as u32 as f32 * 300.0;
            t[(j * w + i) as usize] = Vec3::new(0.3, 0.5, 0.9) * up + Vec3::splat(sun);
        }
    }
    Environment::from_texels("sky", w, h, t, 1.0, Rotation::IDENTITY)
}

fn camera() -> Camera {
    // At (0, 0.6, 4), looking along -Z tilted 0.2 rad down.
    let to_world = Mat4::from_translation(Vec3::new(0.0, 0.6, 4.0)) * Mat4::from_rotation_x(-0.2);
    Camera::new(
        CameraModel::Perspective { tan_half_fov_y: 0.45 },
        to_world,
        W,
        H,
        0.01,
        f32::INFINITY,
    )
}

/// Every pixel's RGBA bits (whole image; zero outside a crop) and the stats.
fn render(settings: &RenderSettings) -> (Vec<[u32; 4]>, RenderStats) {
    let scene = scene();
    let accel = Bvh::build(&scene.triangle_meshes()).unwrap();
    let mut r = Renderer::new(&scene, &accel, FilterKind::Sat);
    r.set_environment(Some(sky()), settings.integrator);
    let (film, stats) = r.render(&camera(), settings, &|_| {}).unwrap();
    let mut px = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let p = film.get(x, y).map_or(Vec4::ZERO, |p| p.rgba);
            px.push(p.to_array().map(f32::to_bits));
        }
    }
    (px, stats)
}

fn settings(integrator: IntegratorKind, spp: u32, path_batch: usize) -> RenderSettings {
    RenderSettings {
        spp,
        integrator,
        path_batch,
        max_depth: 6,
        background: Background::Env,
        tile_size: 8,
        threads: Some(1),
        ..RenderSettings::default()
    }
}

fn assert_same(a: &(Vec<[u32; 4]>, RenderStats), b: &(Vec<[u32; 4]>, RenderStats), what: &str) {
    let diff = a.0.iter().zip(&b.0).filter(|(p, q)| p != q).count();
    assert_eq!(diff, 0, "{what}: {diff} pixels differ");
    assert_eq!(a.1.camera_rays, b.1.camera_rays, "{what}: camera + bounce rays");
    assert_eq!(a.1.shadow_rays, b.1.shadow_rays, "{what}: shadow rays");
    assert_eq!(a.1.paths, b.1.paths, "{what}: paths");
}

#[test]
fn batched_paths_equal_one_path_at_a_time() {
    for (kind, spp) in [(IntegratorKind::Path, 3), (IntegratorKind::Direct, 2)] {
        let one = render(&settings(kind, spp, 1));
        // The scene must exercise what batching reorders: paths, bounce continuations
        // past the cut-out and the blend, shadow rays through them, a lit image.
        assert!(one.1.paths as u32 >= W * H * spp / 2, "{kind:?}: {} paths", one.1.paths);
        assert!(one.1.shadow_rays > one.1.paths && one.1.camera_rays > one.1.paths);
        let lit = one.0.iter().filter(|p| f32::from_bits(p[0]) > 0.01).count();
        assert!(lit as u32 > W * H / 2, "{kind:?}: {lit} lit pixels");
        for batch in [7, 256] {
            let many = render(&settings(kind, spp, batch));
            assert_same(&one, &many, &format!("{kind:?} spp {spp}, batch {batch}"));
        }
    }
}

#[test]
fn refined_pixels_and_threads_and_crops_do_not_change_batched_paths() {
    // One sample per pixel with adaptive refinement: leaves and corners go through the
    // same batch.
    let base = RenderSettings {
        aa: AaMode::Adaptive { depth: 2 },
        ..settings(IntegratorKind::Path, 1, 256)
    };
    let one = render(&RenderSettings { path_batch: 1, ..base.clone() });
    assert!(one.1.refined_pixels > 0);
    let batched = render(&base);
    assert_same(&one, &batched, "refined, batch 256 vs 1");
    let two = render(&RenderSettings { threads: Some(2), ..base.clone() });
    assert_same(&batched, &two, "2 threads vs 1");
    let crop = PixelRect { x0: 5, y0: 3, x1: 19, y1: 17 };
    let (part, _) = render(&RenderSettings { crop: Some(crop), ..base.clone() });
    for y in crop.y0..crop.y1 {
        for x in crop.x0..crop.x1 {
            let i = (y * W + x) as usize;
            assert_eq!(part[i], batched.0[i], "crop pixel {x},{y}");
        }
    }
}

#[test]
fn supersampled_tiles_flushed_part_way_give_the_same_pixels() {
    // 128 spp: an 8x8 tile's samples are traced and resolved every 32 pixels
    // (`render::FLUSH_SAMPLES`), a 4x4 tile's all at once; a crop moves the tile grid.
    let base = RenderSettings { max_depth: 3, ..settings(IntegratorKind::Path, 128, 256) };
    let whole = render(&base);
    assert!(whole.1.paths as u32 >= W * H * 64, "{} paths", whole.1.paths);
    let small = render(&RenderSettings { tile_size: 4, ..base.clone() });
    assert_same(&whole, &small, "8x8 tiles flushed part way vs 4x4 tiles");
    let crop = PixelRect { x0: 3, y0: 1, x1: 21, y1: 19 };
    let (part, _) = render(&RenderSettings { crop: Some(crop), ..base.clone() });
    for y in crop.y0..crop.y1 {
        for x in crop.x0..crop.x1 {
            let i = (y * W + x) as usize;
            assert_eq!(part[i], whole.0[i], "crop pixel {x},{y}");
        }
    }
}
