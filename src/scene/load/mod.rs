//! glTF 2.0 loading (`.gltf` with external or embedded resources, `.glb`).
//!
//! The `gltf` crate supplies the JSON document model; everything that touches bytes
//! or follows an index is done here with checks, because the crate's importer and
//! validation panic on some malformed inputs and its readers do not decode
//! `KHR_mesh_quantization`. One file per concept:
//!
//! - [`container`]: GLB chunks or plain JSON, version and required extensions;
//! - [`uri`] and [`buffers`]: `data:` URIs, percent-decoded relative files, buffer views;
//! - [`accessor`]: every component type, normalisation, stride and sparse accessors;
//! - [`nodes`], [`topology`], [`geometry`], [`tangents`]: world-space triangle meshes;
//! - [`materials`], [`images`], [`srgb`]: PBR materials and their decoded textures;
//! - [`cameras`], [`lights`]: the rest of the scene.

mod accessor;
mod buffers;
mod cameras;
mod container;
mod error;
mod extensions;
mod features;
mod geometry;
mod images;
mod instancing;
mod lights;
mod materials;
mod nodes;
mod srgb;
mod tangents;
mod topology;
mod uri;

pub use cameras::{framing_camera, DEFAULT_CAMERA_NAME};
pub use error::SceneError;

use super::{Aabb, Material, Scene};
use accessor::AccessorSource;
use error::Diag;
use geometry::{GeometryStats, PrimitiveJob};
use glam::Mat4;
use std::path::Path;

/// Default [`LoadOptions::max_triangles`]: 30 M world-space triangles, about 10 GB with
/// both accelerators built.
pub const DEFAULT_MAX_TRIANGLES: u64 = 30_000_000;

/// An upper bound of the world-space triangles `placed` nodes instance, from accessor
/// counts alone (index count / 3, or vertex count / 3 without indices, times the
/// node's EXT_mesh_gpu_instancing instance count), saturating.
fn triangle_estimate(root: &gltf::json::Root, placed: &[nodes::Placed]) -> u64 {
    let count = |i: gltf::json::Index<gltf::json::Accessor>| {
        root.accessors.get(i.value()).map_or(0, |a| a.count.0)
    };
    placed
        .iter()
        .filter_map(|p| {
            let mesh = root.nodes.get(p.node)?.mesh.and_then(|m| root.meshes.get(m.value()))?;
            Some((mesh, instancing::instance_count(root, p.node)))
        })
        .flat_map(|(mesh, copies)| mesh.primitives.iter().map(move |prim| (prim, copies)))
        .map(|(prim, copies)| {
            let n = match prim.indices {
                Some(i) => count(i),
                None => prim
                    .attributes
                    .get(&gltf::json::validation::Checked::Valid(gltf::Semantic::Positions))
                    .map_or(0, |&i| count(i)),
            };
            (n / 3).saturating_mul(copies)
        })
        .fold(0u64, u64::saturating_add)
}

/// Options that change how a file is loaded.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Turn every warning into an error.
    pub strict: bool,
    /// Scene to load, by index or name; `None` is the file's default scene.
    pub scene: Option<String>,
    /// Largest accepted buffer or decoded image, in bytes.
    pub max_bytes: u64,
    /// Largest accepted number of world-space triangles after instancing (a node graph
    /// can multiply a small mesh into billions; refused before anything is built).
    pub max_triangles: u64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            strict: false,
            scene: None,
            max_bytes: 1 << 30,
            max_triangles: DEFAULT_MAX_TRIANGLES,
        }
    }
}

/// Loads the scene in `path`. Relative URIs resolve against its directory.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let name = path.display().to_string();
    let diag = Diag::new(&name, options.strict);
    let bytes = uri::read_file(path, "scene", options.max_bytes, &diag)?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    load_from_slice(&bytes, &name, base, options)
}

/// Loads a scene from in-memory `.glb` or `.gltf` bytes; relative URIs resolve
/// against `base` (none: only embedded resources are available). `name` is used in
/// messages; when it ends in `.glb` the bytes must be a GLB container.
pub fn load_from_slice(
    bytes: &[u8],
    name: &str,
    base: Option<&Path>,
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let mut diag = Diag::new(name, options.strict);
    let expect_glb = Path::new(name).extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let parts = container::split(bytes, expect_glb, &diag)?;
    let root = container::parse_json(parts.json, &diag)?;
    let extensions = extensions::classify(&root, &mut diag)?;
    features::warn_ignored(&root, &mut diag)?;
    let buffers = buffers::Buffers::load(&root, parts.bin, base, options.max_bytes, &diag)?;

    // Materials first: they decide which images are decoded and in which colour
    // space, and which meshes need tangents.
    let (mut materials, table) = materials::parse(&root, &mut diag)?;
    let loaded =
        images::load_textures(&root, &buffers, &table.keys, base, options.max_bytes, &mut diag)?;
    let mut textures = Vec::new();
    let resolved: Vec<Option<usize>> = loaded
        .into_iter()
        .map(|t| {
            t.map(|t| {
                textures.push(t);
                textures.len() - 1
            })
        })
        .collect();
    materials::resolve(&mut materials, &resolved);

    let roots = nodes::scene_roots(&root, options.scene.as_deref(), &diag)?;
    let placed = nodes::walk(&root, &roots, &diag)?;
    let estimate = triangle_estimate(&root, &placed);
    if estimate > options.max_triangles {
        return Err(diag.too_many_triangles(estimate, options.max_triangles));
    }
    let src = AccessorSource { root: &root, buffers: &buffers, max_bytes: options.max_bytes };
    let quantization = container::uses_extension(&root, "KHR_mesh_quantization");
    let mut stats = GeometryStats::default();
    let mut default_material = None;
    let mut meshes = Vec::new();
    for p in &placed {
        let node = &root.nodes[p.node];
        let Some(m) = node.mesh.map(|m| m.value()) else { continue };
        let copies = instancing::transforms(&src, p.node, quantization, &diag)?;
        let gltf_mesh = root.meshes.get(m).ok_or_else(|| {
            diag.json(
                format!("nodes[{}].mesh", p.node),
                format!("mesh {m} does not exist ({} meshes)", root.meshes.len()),
            )
        })?;
        for (k, prim) in gltf_mesh.primitives.iter().enumerate() {
            let material = match prim.material.map(|i| i.value()) {
                // Compared with the file's count: a default material may follow them.
                Some(i) if i < root.materials.len() => i,
                Some(i) => {
                    return Err(diag.json(
                        format!("meshes[{m}].primitives[{k}].material"),
                        format!("material {i} does not exist ({} materials)", root.materials.len()),
                    ))
                }
                None => *default_material.get_or_insert_with(|| {
                    materials.push(Material::default());
                    materials.len() - 1
                }),
            };
            let name = format!(
                "{}/{}[{k}]",
                node.name.as_deref().unwrap_or(&format!("nodes[{}]", p.node)),
                gltf_mesh.name.as_deref().unwrap_or(&format!("meshes[{m}]")),
            );
            let normal_map_set = materials[material].normal_texture.as_ref().map(|t| t.tex_coord);
            let worlds: Vec<(Mat4, String)> = match &copies {
                None => vec![(p.world, name)],
                Some(instances) => instances
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (p.world * *t, format!("{name}#{i}")))
                    .collect(),
            };
            for (world, name) in worlds {
                let job = PrimitiveJob {
                    mesh: m,
                    primitive: k,
                    world,
                    name,
                    material,
                    normal_map_set,
                };
                if let Some(mesh) = geometry::build(&src, &job, quantization, &mut stats, &diag)? {
                    meshes.push(mesh);
                }
            }
        }
    }
    report(&stats, &mut diag)?;

    let mut bounds = Aabb::EMPTY;
    for p in meshes.iter().flat_map(|m| &m.positions) {
        bounds.grow(*p);
    }
    let mut cameras = cameras::cameras(&root, &placed, &diag)?;
    if cameras.is_empty() {
        cameras.push(framing_camera(&bounds));
    }
    let lights = lights::lights(&root, &placed, &diag)?;
    Ok(Scene {
        source: name.to_owned(),
        meshes,
        materials,
        textures,
        cameras,
        lights,
        bounds,
        extensions,
        warnings: diag.warnings,
    })
}

/// One warning per kind of thing dropped while building geometry.
fn report(stats: &GeometryStats, diag: &mut Diag) -> Result<(), SceneError> {
    if stats.non_finite > 0 {
        diag.warn(format!(
            "dropped {} triangles with NaN or infinite vertex positions",
            stats.non_finite
        ))?;
    }
    if stats.degenerate > 0 {
        diag.warn(format!("dropped {} degenerate (zero-area) triangles", stats.degenerate))?;
    }
    if stats.skipped_primitives > 0 {
        diag.warn(format!(
            "skipped {} point or line primitives (only triangles are rendered)",
            stats.skipped_primitives
        ))?;
    }
    if stats.leftover_indices > 0 {
        diag.warn(format!(
            "ignored {} trailing indices of triangle lists whose length is not a multiple of 3",
            stats.leftover_indices
        ))?;
    }
    if stats.tangent_failures > 0 {
        diag.warn(format!(
            "{} meshes have a normal map but no tangents could be generated (missing texture coordinates)",
            stats.tangent_failures
        ))?;
    }
    Ok(())
}
