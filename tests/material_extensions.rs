//! KHR_materials_unlit / _specular on their Khronos feature models, checked against
//! values derived from each extension's specification and the file's JSON.

use glam::{Vec3, Vec4};
use satrender::accel::bvh::Bvh;
use satrender::camera::choose::{choose_camera, CameraRequest};
use satrender::render::{AaMode, Background, RenderSettings, Renderer};
use satrender::scene::{self, ExtensionSupport, LoadOptions, Scene};
use satrender::shading::{evaluate, MetalRoughBrdf};
use satrender::texture::FilterKind;
use std::f32::consts::PI;
use std::path::PathBuf;

mod common;

fn features() -> PathBuf {
    common::models("features/UnlitTest").join("features")
}

fn load(rel: &str) -> Scene {
    scene::load(&features().join(rel), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// `load`, asserting that every extension the file uses is supported and that loading
/// warned about nothing.
fn load_supported(rel: &str) -> Scene {
    let s = load(rel);
    assert!(s.extensions.iter().all(|e| e.support == ExtensionSupport::Supported));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    s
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
    let s = load_supported(rel);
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
    // Textured specular materials: their tables store the channels the spec reads
    // (strength in A, colour in RGB), so the lookups return data.
    use satrender::texture::ChannelMask;
    let (mut strength, mut colour) = (0, 0);
    for m in &s.materials {
        if let Some(t) = &m.specular.texture {
            assert!(s.textures[t.texture].channels_used.contains(ChannelMask::A), "{}", m.name);
            strength += 1;
        }
        if let Some(t) = &m.specular.color_texture {
            assert!(s.textures[t.texture].channels_used.contains(ChannelMask::RGB), "{}", m.name);
            colour += 1;
        }
    }
    assert!(strength > 0 && colour > 0, "{strength} {colour}");
}

/// Renders `s` with `cam` at 1 sample per pixel: no edge refinement, no specular
/// antialiasing, no shadows (so neighbouring test objects cannot shadow each other),
/// AOVs kept (the normal of each pixel).
fn render_plain(s: &Scene, cam: &satrender::camera::Camera) -> satrender::film::Film {
    let acc = Bvh::build(&s.triangle_meshes()).unwrap();
    let r = Renderer::new(s, &acc, FilterKind::Sat);
    let settings = RenderSettings {
        aa: AaMode::Off,
        specular_aa: false,
        shadows: false,
        aovs: true,
        ..RenderSettings::default()
    };
    r.render(cam, &settings, &|_| {}).unwrap().0
}

#[test]
fn clearcoat_column_is_the_base_under_the_coat_fresnel_plus_a_grey_coat() {
    use satrender::camera::{Camera, CameraModel};
    let rel = "ClearCoatTest/glTF-Binary/ClearCoatTest.glb";
    let mut s = load_supported(rel);
    // Every KHR_materials_clearcoat of the JSON is loaded with its factors and textures.
    let j = json(rel);
    let mut coated = 0;
    for m in j["materials"].as_array().unwrap() {
        let material = s.materials.iter().find(|x| Some(x.name.as_str()) == m["name"].as_str());
        let material = material.unwrap();
        let Some(ext) = m["extensions"].get("KHR_materials_clearcoat") else {
            assert!(material.clearcoat.is_none());
            continue;
        };
        let c = material.clearcoat.as_ref().unwrap();
        let num = |k: &str| ext.get(k).map_or(0.0, |v| v.as_f64().unwrap() as f32);
        assert_eq!(
            (c.factor, c.roughness_factor),
            (num("clearcoatFactor"), num("clearcoatRoughnessFactor"))
        );
        assert_eq!(c.texture.is_some(), ext.get("clearcoatTexture").is_some());
        assert_eq!(c.roughness_texture.is_some(), ext.get("clearcoatRoughnessTexture").is_some());
        assert_eq!(c.normal_texture.is_some(), ext.get("clearcoatNormalTexture").is_some());
        coated += 1;
    }
    assert_eq!(coated, 6);
    // One white directional light from the upper left front (a file with lights gets
    // no ambient sky, whose colour would tint the coat's reflection).
    let dir = glam::Vec3::new(0.4, -0.5, -0.75).normalize();
    s.lights.push(satrender::scene::Light {
        name: "white".into(),
        kind: satrender::scene::LightKind::Directional,
        color: Vec3::ONE,
        intensity: 3.0,
        range: None,
        position: Vec3::ZERO,
        direction: dir,
    });
    // Row "Simple coating" (y = 5.25): the base (x = -2.1) and the coated copy (x = 0)
    // share geometry and base material. An orthographic view along -Z with 0.05-unit
    // pixels puts the two 42 pixels apart. The extension: coated = base (1 - Fc) + coat,
    // Fc = 0.04 + 0.96 (1 - |V.Nc|)^5 (clearcoat 1), and the coat term has no colour,
    // so under white light `coated - (1 - Fc) base` is grey everywhere. A wrong
    // attenuation leaves the red of the base in it.
    let to_world = glam::Mat4::from_translation(glam::Vec3::new(-1.05, 5.25, 20.0));
    let cam = Camera::new(CameraModel::Orthographic { ymag: 1.05 }, to_world, 84, 42, 0.0, 100.0);
    let film = render_plain(&s, &cam);
    let v = Vec3::Z;
    let (mut pairs, mut strong, mut max_coat) = (0, 0, 0.0f32);
    for y in 0..42 {
        for x in 0..42 {
            let (b, c) = (film.get(x, y).unwrap(), film.get(x + 42, y).unwrap());
            let (nb, nc) = (b.surface.normal, c.surface.normal);
            // Away from the terminator: the two copies are separate meshes, whose
            // geometric normals (which also decide what is lit) may differ there.
            if nb == Vec3::ZERO || (nb - nc).length() > 1e-3 || nc.dot(-dir) < 0.2 {
                continue;
            }
            let fc = 0.04 + 0.96 * (1.0 - nc.z.abs()).powi(5);
            let base = b.rgba.truncate();
            let rest = c.rgba.truncate() - base * (1.0 - fc);
            let tol = 1e-4 + 1e-3 * c.rgba.truncate().max_element();
            assert!(
                rest.max_element() - rest.min_element() < tol && rest.min_element() > -tol,
                "pixel ({x}, {y}) N {nc}: coated {} base {base} Fc {fc}: rest {rest}",
                c.rgba
            );
            // And the grey is the coat's lobe (glTF appendix B specular with F = 1,
            // alpha = 0.03^2) x Fc x N.L x the light's 3 lux.
            let l = -dir;
            let h = (v + l).normalize();
            let a2 = (0.03f32 * 0.03).powi(2);
            let (n_l, n_v, n_h) = (nc.dot(l), nc.dot(v), nc.dot(h));
            let d = a2 / (PI * (n_h * n_h * (a2 - 1.0) + 1.0).powi(2));
            let vis = 1.0
                / ((n_l + (a2 + (1.0 - a2) * n_l * n_l).sqrt())
                    * (n_v + (a2 + (1.0 - a2) * n_v * n_v).sqrt()));
            let want = fc * d * vis * n_l * 3.0;
            assert!(
                (rest.y - want).abs() < tol + 1e-3 * want,
                "pixel ({x}, {y}): coat {} vs {want}",
                rest.y
            );
            pairs += 1;
            // Where the base is clearly red the check could catch a wrong Fc.
            strong += usize::from(base.x - base.y > 0.02);
            max_coat = max_coat.max(want);
        }
    }
    assert!(pairs > 600 && strong > 300, "{pairs} pairs, {strong} red");
    eprintln!("clearcoat: {pairs} pixel pairs, {strong} clearly red, largest coat term {max_coat}");
}

#[test]
fn sheen_cloth_gains_light_at_grazing_and_loses_at_most_the_albedo_scaling() {
    use satrender::shading::sheen;
    use satrender::texture::ColorSpace;
    let rel = "SheenCloth/glTF/SheenCloth.gltf";
    let s = load_supported(rel);
    // sheenColorFactor [1, 1, 1], roughness 1, both read from the same image: colour as
    // sRGB RGB, roughness as linear A.
    let sh = s.materials[0].sheen.as_ref().unwrap();
    assert_eq!((sh.color_factor, sh.roughness_factor), (Vec3::ONE, 1.0));
    let (ct, rt) = (sh.color_texture.as_ref().unwrap(), sh.roughness_texture.as_ref().unwrap());
    assert_eq!(s.textures[ct.texture].source_color_space, ColorSpace::Srgb);
    assert_eq!(s.textures[rt.texture].source_color_space, ColorSpace::Linear);
    use satrender::texture::ChannelMask;
    assert!(s.textures[ct.texture].channels_used.contains(ChannelMask::RGB));
    assert!(s.textures[rt.texture].channels_used.contains(ChannelMask::A));
    // The same view with and without the layer.
    let mut bare = s.clone();
    bare.materials[0].sheen = None;
    let request = CameraRequest { width: Some(96), height: Some(54), ..CameraRequest::default() };
    let cam = choose_camera(&s, &request).unwrap().camera;
    let (with, without) = (render_plain(&s, &cam), render_plain(&bare, &cam));
    // Spec: f = f_sheen + f_base min(1 - max3(c) E(N.V), 1 - max3(c) E(N.L)), f_sheen >= 0,
    // max3(c) <= 1: no pixel falls below (1 - max E) of its bare value.
    let e_max = (0..=20).map(|i| sheen::albedo(i as f32 / 20.0, 1.0)).fold(0.0f32, f32::max);
    let e_max =
        e_max.max((0..=20).map(|i| sheen::albedo(1.0, i as f32 / 20.0)).fold(0.0, f32::max));
    let (mut grazing, mut facing) = ((0.0f64, 0u32), (0.0f64, 0u32));
    for y in 0..cam.height {
        for x in 0..cam.width {
            let (a, b) = (with.get(x, y).unwrap(), without.get(x, y).unwrap());
            let n = a.surface.normal;
            if n == Vec3::ZERO || b.rgba.truncate().max_element() < 1e-3 {
                continue;
            }
            let (ra, rb) = (a.rgba.truncate(), b.rgba.truncate());
            assert!(
                (ra - rb * (1.0 - e_max)).min_element() > -1e-4,
                "pixel ({x}, {y}): {ra} below {rb} x (1 - {e_max})"
            );
            let v = -cam.ray(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5)).dir.normalize();
            let gain = f64::from(ra.dot(Vec3::ONE) / rb.dot(Vec3::ONE));
            let nv = n.dot(v);
            if nv < 0.35 {
                grazing = (grazing.0 + gain, grazing.1 + 1);
            } else if nv > 0.8 {
                facing = (facing.0 + gain, facing.1 + 1);
            }
        }
    }
    // The Charlie lobe lies at grazing angles: the layer brightens silhouettes relative
    // to faces seen head-on.
    let (g, f) = (grazing.0 / f64::from(grazing.1), facing.0 / f64::from(facing.1));
    assert!(grazing.1 > 20 && facing.1 > 20, "{grazing:?} {facing:?}");
    assert!(g > f && g > 1.0, "mean gain grazing {g}, facing {f}");
}

#[test]
fn transmission_spheres_show_the_backdrop_straight_through_times_one_minus_f_squared() {
    // KHR_materials_transmission, thin-walled (no KHR_materials_volume): the smooth
    // YellowTrans sphere (transmission 1, roughness 0, double-sided) passes the ray
    // straight through both walls, each transmitting (1 - F) baseColor; head-on
    // F = F0 = 0.04 (ior 1.5) and the far wall is met at the same angle (a chord of a
    // sphere), so the sphere shows the backdrop times (0.96 c)^2, with no refraction
    // offset: the backdrop along the same camera ray.
    let rel = "TransmissionTest/glTF-Binary/TransmissionTest.glb";
    let mut s = load(rel);
    for e in &s.extensions {
        if e.name == "KHR_materials_transmission" {
            assert_eq!(e.support, ExtensionSupport::Supported);
        }
    }
    assert!(s.warnings.iter().all(|w| !w.contains("transmission")), "{:?}", s.warnings);
    // Every KHR_materials_transmission of the JSON is loaded with its factor/texture.
    let j = json(rel);
    for m in j["materials"].as_array().unwrap() {
        let mat = s.materials.iter().find(|x| Some(x.name.as_str()) == m["name"].as_str()).unwrap();
        match m["extensions"].get("KHR_materials_transmission") {
            Some(ext) => {
                let t = mat.transmission.as_ref().unwrap();
                assert_eq!(t.factor, ext["transmissionFactor"].as_f64().unwrap() as f32);
                assert_eq!(t.texture.is_some(), ext.get("transmissionTexture").is_some());
            }
            None => assert!(mat.transmission.is_none()),
        }
    }
    let find = |s: &Scene, name: &str| s.materials.iter().position(|m| m.name == name).unwrap();
    let (yellow, backdrop) = (find(&s, "YellowTrans"), find(&s, "Cloth Backdrop"));
    let c = s.materials[yellow].base_color_factor.truncate();
    // The rough and metal yellow spheres share the base colour: tell them apart.
    for name in ["YellowTransRough", "YellowTransMetal"] {
        let k = find(&s, name);
        s.materials[k].base_color_factor = Vec4::new(0.5, 0.5, 0.5, 1.0);
    }
    let request = CameraRequest { width: Some(240), height: Some(180), ..CameraRequest::default() };
    let cam = choose_camera(&s, &request).unwrap().camera;
    // With the backdrop, with a black one, and with the sphere cut out (alpha 0
    // under MASK: the same camera rays meet the backdrop directly).
    let mut black = s.clone();
    black.materials[backdrop].base_color_factor = Vec4::new(0.0, 0.0, 0.0, 1.0);
    // No specular either (KHR_materials_specular strength 0: F0 = F90 = 0).
    black.materials[backdrop].specular.factor = 0.0;
    let mut gone = s.clone();
    gone.materials[yellow].alpha_mode = scene::AlphaMode::Mask;
    gone.materials[yellow].base_color_factor.w = 0.0;
    let mut opaque = s.clone();
    opaque.materials[yellow].transmission = None;
    let mut opaque_black = black.clone();
    opaque_black.materials[yellow].transmission = None;
    let with = render_plain(&s, &cam);
    let [without, behind, op, op_black] = [&black, &gone, &opaque, &opaque_black]
        .map(|s| render_plain(s, &cam).pixels().map(|p| p.rgba.truncate()).collect::<Vec<_>>());
    // Head-on pixels of the yellow sphere: albedo c and normal within 18 degrees of
    // the view (Schlick F there is 0.04 + 0.96 x 0.05^5, still 0.04).
    let (mut through, mut seen, mut opaque_diff, mut n) = (Vec3::ZERO, Vec3::ZERO, 0.0f32, 0);
    for (k, p) in with.pixels().enumerate() {
        if (p.surface.albedo - c).abs().max_element() > 1e-4 {
            continue;
        }
        let (x, y) = (k as u32 % 240, k as u32 / 240);
        let v = -cam.ray(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5)).dir.normalize();
        if p.surface.normal.dot(v) < 0.95 {
            continue;
        }
        through += p.rgba.truncate() - without[k];
        seen += behind[k];
        opaque_diff = opaque_diff.max((op[k] - op_black[k]).abs().max_element());
        n += 1;
    }
    assert!(n > 20, "{n} head-on pixels");
    let want = seen * (c * 0.96) * (c * 0.96);
    eprintln!("YellowTrans over {n} px: backdrop through the sphere {through}, (0.96 c)^2 x backdrop {want}");
    // Measured within 0.01% (the backdrop's texture is filtered over the camera
    // bundle's footprint directly and over the ray cone's through the sphere).
    for i in 0..3 {
        assert!(
            (through[i] - want[i]).abs() <= 0.005 * want[i],
            "channel {i}: {through} vs {want}"
        );
    }
    // The opaque base does not see the backdrop at all.
    assert!(opaque_diff < 1e-6, "{opaque_diff}");
}
