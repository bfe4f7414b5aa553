//! The integrators through the renderer: orientation of the environment (direct
//! view and mirror reflection) and the white furnace as an image.

use crate::accel::bvh::Bvh;
use crate::camera::{Camera, CameraModel};
use crate::environment::{uv_to_direction, Environment, Rotation};
use crate::integrator::path::tests::uv_sphere;
use crate::integrator::IntegratorKind;
use crate::render::{Background, RenderSettings, Renderer};
use crate::scene::{Material, Scene};
use crate::texture::FilterKind;
use glam::{Mat4, Vec2, Vec3, Vec4};

/// 256x128 black map with a bright patch around +X (u = 0.75, v = 0.5).
fn patch_env() -> Environment {
    let (w, h) = (256u32, 128u32);
    let mut t = vec![Vec3::ZERO; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            if (uv.x - 0.75).abs() < 0.02 && (uv.y - 0.5).abs() < 0.04 {
                t[(j * w + i) as usize] = Vec3::splat(100.0);
            }
        }
    }
    Environment::from_texels("patch", w, h, t, 1.0, Rotation::IDENTITY)
}

fn render(
    scene: &Scene,
    camera: &Camera,
    env: Environment,
    settings: &RenderSettings,
) -> Vec<Vec4> {
    let accel = Bvh::build(&scene.triangle_meshes()).unwrap();
    let mut r = Renderer::new(scene, &accel, FilterKind::Sat);
    r.set_environment(Some(env), settings.integrator);
    let (film, _) = r.render(camera, settings, &|_| {}).unwrap();
    film.pixels().map(|p| p.rgba).collect()
}

/// The brightness-weighted centroid of an image `w` pixels wide, in pixel indices.
fn centroid(img: &[Vec4], w: u32) -> Vec2 {
    let (mut c, mut wsum) = (Vec2::ZERO, 0.0);
    for (k, p) in img.iter().enumerate() {
        c += Vec2::new((k as u32 % w) as f32, (k as u32 / w) as f32) * p.x;
        wsum += p.x;
    }
    c / wsum
}

#[test]
fn patch_at_plus_x_is_seen_looking_along_plus_x_and_in_a_mirror() {
    let env = patch_env();
    assert!((uv_to_direction(Vec2::new(0.75, 0.5)) - Vec3::X).length() < 1e-6);
    let settings = RenderSettings { background: Background::Env, ..RenderSettings::default() };
    // Camera at the origin turned -90 degrees about +Y: looks along +X.
    let look_x = Camera::new(
        CameraModel::Perspective { tan_half_fov_y: 0.5 },
        Mat4::from_rotation_y(-std::f32::consts::FRAC_PI_2),
        33,
        33,
        0.01,
        f32::INFINITY,
    );
    let img = render(&Scene::default(), &look_x, env.clone(), &settings);
    let c = centroid(&img, 33);
    assert!((c - Vec2::splat(16.0)).abs().max_element() < 0.5, "{c}");
    assert!(img[16 * 33 + 16].x > 50.0 && img[0].x == 0.0);

    // A mirror sphere seen along -Z from (0, 0, 4): +X is reflected where the normal
    // bisects the view and +X, n = (1, 0, 1) / sqrt 2, right of centre.
    let scene = mirror_sphere(64, 128);
    let (n, tan) = (65u32, 0.3f32);
    let cam = Camera::new(
        CameraModel::Perspective { tan_half_fov_y: tan },
        Mat4::from_translation(Vec3::new(0.0, 0.0, 4.0)),
        n,
        n,
        0.01,
        f32::INFINITY,
    );
    let img = render(&scene, &cam, env, &RenderSettings { spp: 4, ..settings });
    // Predicted: solve for the sphere point whose reflection of the eye ray is +X.
    let (mut best, mut at) = (f32::MAX, (0, 0));
    for y in 0..n {
        for x in 0..n {
            let ndc = Vec2::new(
                (x as f32 + 0.5) / n as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / n as f32 * 2.0,
            );
            let d = Vec3::new(ndc.x * tan, ndc.y * tan, -1.0).normalize();
            let o = Vec3::new(0.0, 0.0, 4.0);
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            if disc <= 0.0 {
                continue;
            }
            let p = o + d * (-b - disc.sqrt());
            let r = d - 2.0 * d.dot(p) * p;
            let err = (r - Vec3::X).length();
            if err < best {
                (best, at) = (err, (x, y));
            }
        }
    }
    // Where the reflection is seen: the brightness-weighted centroid.
    let got = centroid(&img, n);
    assert!(at.0 > n / 2 + 5, "predicted {at:?} must be right of centre");
    let want = Vec2::new(at.0 as f32, at.1 as f32);
    assert!((got - want).abs().max_element() <= 1.0, "seen {got}, predicted {want}");
}

#[test]
fn white_furnace_image_and_exact_background() {
    let mut scene = Scene::default();
    scene.materials.push(Material {
        base_color_factor: Vec4::ONE,
        metallic_factor: 0.0,
        roughness_factor: 0.5,
        ..Material::default()
    });
    scene.meshes.push(uv_sphere(Vec3::ZERO, 1.0, 24, 48, 0));
    let cam = Camera::new(
        CameraModel::Perspective { tan_half_fov_y: 0.35 },
        Mat4::from_translation(Vec3::new(0.0, 0.0, 4.0)),
        16,
        16,
        0.01,
        f32::INFINITY,
    );
    for lambertian in [false, true] {
        let settings = RenderSettings {
            spp: 64,
            integrator: IntegratorKind::Path,
            background: Background::Env,
            lambertian_dielectrics: lambertian,
            ..RenderSettings::default()
        };
        let accel = Bvh::build(&scene.triangle_meshes()).unwrap();
        let mut r = Renderer::new(&scene, &accel, FilterKind::Sat);
        r.set_environment(Some(Environment::uniform(Vec3::ONE)), IntegratorKind::Path);
        let (film, _) = r.render(&cam, &settings, &|_| {}).unwrap();
        let (mut sum, mut count, mut max) = (0.0f64, 0, 0.0f32);
        for p in film.pixels() {
            if p.surface.depth < crate::film::BACKGROUND_DEPTH {
                // Fully covered pixels only (edge pixels mix in background).
                if p.rgba.w >= 1.0 {
                    let v = p.rgba.truncate().dot(Vec3::splat(1.0 / 3.0));
                    sum += f64::from(v);
                    count += 1;
                    max = max.max(v);
                }
            } else {
                assert_eq!(p.rgba, Vec4::ONE, "background must be exactly 1");
            }
        }
        let mean = sum / f64::from(count);
        eprintln!(
            "furnace image lambertian={lambertian}: mean {mean:.4}, max {max:.4}, {count} px"
        );
        assert!(count > 50);
        // Measured 1.082 for the glTF sphere (16x16, 64 spp; see the notes): noise on
        // top of an albedo that itself exceeds 1 slightly at grazing views.
        assert!(max <= 1.10, "{max}");
        if lambertian {
            assert!((mean - 1.0).abs() <= 0.005, "{mean}");
        } else {
            assert!((0.90..=1.02).contains(&mean), "{mean}");
        }
    }
}

/// A perfect mirror (white metal, roughness 0) unit sphere at the origin, material 0.
fn mirror_sphere(stacks: u32, slices: u32) -> Scene {
    let mut scene = Scene::default();
    scene.materials.push(Material {
        base_color_factor: Vec4::ONE,
        metallic_factor: 1.0,
        roughness_factor: 0.0,
        ..Material::default()
    });
    scene.meshes.push(uv_sphere(Vec3::ZERO, 1.0, stacks, slices, 0));
    scene
}

/// A diffuse floor (y = -1) under a mirror sphere, lit by the bright +X patch: the
/// floor's caustic (floor -> sphere -> patch) is found only by BSDF samples.
fn caustic_scene() -> Scene {
    let mut scene = mirror_sphere(32, 64);
    scene.materials.push(Material {
        base_color_factor: Vec4::new(0.8, 0.8, 0.8, 1.0),
        metallic_factor: 0.0,
        roughness_factor: 1.0,
        ..Material::default()
    });
    let s = 6.0;
    scene.meshes.push(crate::scene::Mesh {
        name: "floor".into(),
        positions: vec![
            Vec3::new(-s, -1.0, -s),
            Vec3::new(s, -1.0, -s),
            Vec3::new(s, -1.0, s),
            Vec3::new(-s, -1.0, s),
        ],
        normals: vec![Vec3::Y; 4],
        indices: vec![[0, 2, 1], [0, 3, 2]],
        material: 1,
        ..crate::scene::Mesh::default()
    });
    scene
}

#[test]
fn regularisation_tames_caustics_and_leaves_the_camera_view_alone() {
    // A camera above and in front, looking down at the sphere and the floor.
    let cam = Camera::new(
        CameraModel::Perspective { tan_half_fov_y: 0.6 },
        Mat4::from_translation(Vec3::new(0.0, 3.0, 5.0)) * Mat4::from_rotation_x(-0.61),
        24,
        24,
        0.01,
        f32::INFINITY,
    );
    let settings = |regularize: bool, seed: u64, spp: u32| RenderSettings {
        spp,
        seed,
        integrator: IntegratorKind::Path,
        background: Background::Env,
        regularize,
        ..RenderSettings::default()
    };
    // The sphere alone: every path is camera -> sphere -> sky, nothing after a bounce
    // to widen, so the image is bit-identical either way.
    let mut alone = caustic_scene();
    alone.meshes.truncate(1);
    let on = render(&alone, &cam, patch_env(), &settings(true, 3, 4));
    let off = render(&alone, &cam, patch_env(), &settings(false, 3, 4));
    assert_eq!(on, off);

    // Pixels that do not see the sphere (its coverage is 0 with a transparent sky).
    let cover = render(
        &alone,
        &cam,
        patch_env(),
        &RenderSettings { background: Background::Transparent, ..settings(true, 3, 1) },
    );
    let floor: Vec<usize> = (0..cover.len()).filter(|&k| cover[k].w == 0.0).collect();
    assert!(floor.len() > 200, "{}", floor.len());
    // On those floor pixels: at 4 spp (6 seeds pooled, i.e. 24 samples per pixel) the
    // regularised estimate is already close to where it converges, the plain one
    // misses the caustic's rare samples and is far from its own limit; the price is a
    // bias on the caustic (measured -10% of the floor's light in this extreme case: a
    // perfect mirror turned into a rough one after the diffuse floor).
    let scene = caustic_scene();
    let floor_total = |img: &[Vec4]| floor.iter().map(|&k| f64::from(img[k].x)).sum::<f64>();
    let low = |regularize: bool| {
        (0..6)
            .map(|seed| {
                floor_total(&render(&scene, &cam, patch_env(), &settings(regularize, seed, 4)))
            })
            .sum::<f64>()
            / 6.0
    };
    let limit = |regularize: bool| {
        floor_total(&render(&scene, &cam, patch_env(), &settings(regularize, 99, 256)))
    };
    let (low_off, lim_off) = (low(false), limit(false));
    let (low_on, lim_on) = (low(true), limit(true));
    let (err_off, err_on) = ((low_off / lim_off - 1.0).abs(), (low_on / lim_on - 1.0).abs());
    eprintln!(
        "floor light: plain 4 spp {low_off:.2} vs 256 spp {lim_off:.2}, \
         regularised {low_on:.2} vs {lim_on:.2}"
    );
    // Measured: regularised 7% off its limit, plain 38%; bias -10%.
    assert!(err_on < 0.1, "regularised 4 spp off its limit by {err_on}");
    assert!(err_on < err_off / 3.0, "{err_on} vs {err_off}");
    assert!((lim_on / lim_off - 1.0).abs() < 0.15, "bias {lim_on} vs {lim_off}");
}
