//! KHR_materials_unlit / _specular on their Khronos feature models, checked against
//! values derived from each extension's specification and the file's JSON.

use glam::{Vec3, Vec4};
use satrender::accel::bvh::Bvh;
use satrender::camera::choose::{choose_camera, CameraRequest};
use satrender::render::{AaMode, Background, RenderSettings, Renderer};
use satrender::scene::{self, ExtensionSupport, LoadOptions, Scene};
use satrender::shading::{evaluate, MetalRoughBrdf};
use satrender::texture::FilterKind;
use std::path::PathBuf;

mod common;

fn features() -> PathBuf {
    common::models("features/UnlitTest").join("features")
}

fn load(rel: &str) -> Scene {
    scene::load(&features().join(rel), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The file's JSON (GLB chunk 0).
fn json(rel: &str) -> serde_json::Value {
    let b = std::fs::read(features().join(rel)).unwrap();
    let jl = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&b[20..20 + jl]).unwrap()
}

#[test]
fn unlit_pixels_are_the_base_colour() {
    let rel = "UnlitTest/glTF-Binary/UnlitTest.glb";
    let s = load(rel);
    assert!(s.extensions.iter().all(|e| e.support == ExtensionSupport::Supported));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // baseColorFactor of the two materials, from the JSON.
    let j = json(rel);
    let colours: Vec<Vec3> = j["materials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            let c = &m["pbrMetallicRoughness"]["baseColorFactor"];
            Vec3::new(
                c[0].as_f64().unwrap() as f32,
                c[1].as_f64().unwrap() as f32,
                c[2].as_f64().unwrap() as f32,
            )
        })
        .collect();
    assert!(s.materials.iter().filter(|m| m.unlit).count() == 2);
    let acc = Bvh::build(&s.triangle_meshes()).unwrap();
    let request = CameraRequest { width: Some(96), height: Some(54), ..CameraRequest::default() };
    let cam = choose_camera(&s, &request).unwrap().camera;
    let r = Renderer::new(&s, &acc, FilterKind::Sat);
    // A transparent background: covered pixels are exactly those with alpha 1. No edge
    // refinement: pixels on the boundary between the two materials would blend them.
    let settings = RenderSettings {
        background: Background::Transparent,
        aa: AaMode::Off,
        ..RenderSettings::default()
    };
    let (film, _) = r.render(&cam, &settings, &|_| {}).unwrap();
    // Every fully covered pixel is exactly one material's base colour (no shading, no
    // lighting, no ambient), and both colours appear.
    let mut seen = [0usize; 2];
    for p in film.pixels().filter(|p| p.rgba.w == 1.0) {
        let k = colours
            .iter()
            .position(|c| (p.rgba.truncate() - *c).abs().max_element() < 1e-5)
            .unwrap_or_else(|| panic!("pixel {} is not a base colour {colours:?}", p.rgba));
        seen[k] += 1;
    }
    assert!(seen.iter().all(|&n| n > 20), "{seen:?}");
}

#[test]
fn specular_factor_scales_the_dielectric_fresnel_as_the_spec_says() {
    let rel = "SpecularTest/glTF-Binary/SpecularTest.glb";
    let s = load(rel);
    let j = json(rel);
    let mut checked = 0;
    for (i, m) in j["materials"].as_array().unwrap().iter().enumerate() {
        let Some(ext) = m["extensions"].get("KHR_materials_specular") else { continue };
        if ext.get("specularTexture").is_some() || ext.get("specularColorTexture").is_some() {
            continue;
        }
        let factor = ext.get("specularFactor").map_or(1.0, |v| v.as_f64().unwrap() as f32);
        let color = ext.get("specularColorFactor").map_or(Vec3::ONE, |c| {
            Vec3::new(
                c[0].as_f64().unwrap() as f32,
                c[1].as_f64().unwrap() as f32,
                c[2].as_f64().unwrap() as f32,
            )
        });
        let metallic = m["pbrMetallicRoughness"]
            .get("metallicFactor")
            .map_or(1.0, |v| v.as_f64().unwrap() as f32);
        // Spec: F0 = min(0.04 * specularColor, 1) * specular (ior 1.5), F90 = specular,
        // for the dielectric part; mixed with the metal by metallic.
        let material =
            s.materials.iter().find(|x| Some(x.name.as_str()) == m["name"].as_str()).unwrap();
        let params = evaluate(material, Vec4::ONE, |_| None);
        let b = MetalRoughBrdf::for_surface(&params);
        let bc = params.base_color.truncate();
        let want_f0 = ((color * 0.04).min(Vec3::ONE) * factor).lerp(bc, metallic);
        let want_f90 = Vec3::splat(factor).lerp(Vec3::ONE, metallic);
        assert!(
            (b.f0 - want_f0).abs().max_element() < 1e-6,
            "materials[{i}] F0 {} vs {want_f0}",
            b.f0
        );
        assert!((b.f90 - want_f90).abs().max_element() < 1e-6, "materials[{i}] F90 {}", b.f90);
        checked += 1;
    }
    assert!(checked >= 5, "{checked}");
    // specularFactor 0 on a black dielectric: no reflection at all, at any angle.
    let zero = s.materials.iter().find(|m| m.name == "M1.1_specFac").unwrap();
    let b = MetalRoughBrdf::for_surface(&evaluate(zero, Vec4::ONE, |_| None));
    let l = Vec3::new(0.6, 0.0, 0.8);
    assert_eq!(b.eval(Vec3::Z, Vec3::new(-0.6, 0.0, 0.8), l), Vec3::ZERO);
    let one = s.materials.iter().find(|m| m.name == "M1.5_specFac").unwrap();
    let b1 = MetalRoughBrdf::for_surface(&evaluate(one, Vec4::ONE, |_| None));
    assert!(b1.eval(Vec3::Z, Vec3::new(-0.6, 0.0, 0.8), l).x > 0.0);
}
