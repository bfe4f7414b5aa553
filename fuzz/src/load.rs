//! Loading arbitrary bytes as glTF/GLB: never a panic, and a scene that loads keeps
//! the promises of `satrender::scene` (every index in range, attributes per vertex,
//! materials and textures that exist, finite positions, bounds that hold every triangle).

use satrender::accel::validate_meshes;
use satrender::scene::{load_from_slice, LoadOptions, Scene};

/// Largest buffer or image the fuzzed loader accepts: big enough for every seed,
/// small enough that libFuzzer's 2 GiB RSS limit is never the thing that stops it.
pub const MAX_BYTES: u64 = 64 << 20;

/// Loads `data` (no base directory: only embedded resources) and checks the result.
pub fn check(data: &[u8]) {
    let options = LoadOptions { max_bytes: MAX_BYTES, ..LoadOptions::default() };
    match load_from_slice(data, "fuzz.glb", None, &options) {
        Ok(scene) => check_scene(&scene),
        Err(e) => {
            let message = e.to_string();
            assert!(message.contains("fuzz.glb"), "error does not name the file: {message}");
        }
    }
}

/// The invariants of a loaded scene.
pub fn check_scene(scene: &Scene) {
    if let Err(e) = validate_meshes(&scene.triangle_meshes()) {
        panic!("loaded scene fails validation: {e}");
    }
    for (m, mesh) in scene.meshes.iter().enumerate() {
        let n = mesh.positions.len();
        assert_eq!(mesh.normals.len(), n, "mesh {m}: normals per vertex");
        assert!(mesh.normals.iter().all(|v| v.is_finite()), "mesh {m}: non-finite normal");
        if let Some(t) = &mesh.tangents {
            assert_eq!(t.len(), n, "mesh {m}: tangents per vertex");
        }
        for (set, uv) in mesh.texcoords.iter().enumerate() {
            if let Some(uv) = uv {
                assert_eq!(uv.len(), n, "mesh {m}: TEXCOORD_{set} per vertex");
            }
        }
        if let Some(c) = &mesh.colors {
            assert_eq!(c.len(), n, "mesh {m}: colours per vertex");
        }
        assert!(mesh.material < scene.materials.len(), "mesh {m}: material out of range");
        // Vertices no triangle uses (those of dropped triangles) may lie anywhere.
        for tri in &mesh.indices {
            for &i in tri {
                let p = mesh.positions[i as usize];
                let inside = p.cmpge(scene.bounds.min).all() && p.cmple(scene.bounds.max).all();
                assert!(inside, "mesh {m}: vertex {p} outside the scene bounds {:?}", scene.bounds);
            }
        }
    }
    for (i, mat) in scene.materials.iter().enumerate() {
        let refs = [
            &mat.base_color_texture,
            &mat.metallic_roughness_texture,
            &mat.normal_texture,
            &mat.occlusion_texture,
            &mat.emissive_texture,
        ];
        for r in refs.into_iter().flatten() {
            assert!(r.texture < scene.textures.len(), "material {i}: texture out of range");
            assert!(r.tex_coord < 2, "material {i}: texCoord {} kept", r.tex_coord);
        }
    }
    for (i, tex) in scene.textures.iter().enumerate() {
        let img = &tex.image;
        assert!(img.width >= 1 && img.height >= 1, "texture {i}: empty image kept");
        assert!((1..=4).contains(&img.channels), "texture {i}: {} channels", img.channels);
        let expected = img.width as usize * img.height as usize * img.channels as usize;
        let len = match &img.texels {
            satrender::texture::Texels::U8(v) => v.len(),
            satrender::texture::Texels::U16(v) => v.len(),
            satrender::texture::Texels::F32(v) => v.len(),
        };
        assert_eq!(len, expected, "texture {i}: texel count");
        let bytes = expected as u64 * 4;
        assert!(bytes <= 4 * MAX_BYTES, "texture {i}: {bytes} bytes past the limit");
    }
}
