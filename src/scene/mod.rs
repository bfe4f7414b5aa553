//! The scene as the renderer sees it: triangle meshes and their instances, glTF PBR
//! materials, textures with their samplers, cameras and lights.
//!
//! Meshes are stored once; [`Scene::instances`] places them ([`instance`]). A mesh
//! drawn once is stored in world space with the identity placement (the flat case the
//! single-level accelerators trace fastest); a mesh drawn several times is stored in its
//! own space and placed by one transform per instance.
//!
//! Everything here is immutable after loading and shared read-only by all threads.
//! Loading from glTF 2.0 lives in [`load`](mod@load); [`info`] summarises a loaded scene.

pub mod info;
pub mod instance;
pub mod load;

pub use instance::{Instance, Object, Placement};

pub use load::{
    load, load_from_slice, load_sequence, load_sequence_from_slice, AnimationInfo, LoadOptions,
    SceneError,
};

use crate::accel::{InstancedScene, MeshInstance, TriangleMesh};
use crate::texture::Texture;
use glam::{Mat4, Vec2, Vec3, Vec4};
use std::sync::Arc;

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    /// The empty box (grows from nothing).
    pub const EMPTY: Aabb =
        Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    /// Grows the box to contain `p`.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Whether the box contains nothing.
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Centre point.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Diagonal length.
    pub fn diagonal(&self) -> f32 {
        (self.max - self.min).length()
    }
}

/// One glTF triangle primitive: in world space when drawn once, else in its own space
/// (then placed by [`Scene::instances`]).
///
/// Its index in [`Scene::meshes`] is its geometry id in the accelerators.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Node and mesh name, for messages.
    pub name: String,
    /// Positions (world or object space, see the type).
    pub positions: Vec<Vec3>,
    /// Unit shading normals, one per vertex (generated when the file has none).
    pub normals: Vec<Vec3>,
    /// Tangents with handedness in `w` (glTF convention), present when a normal map
    /// needs them.
    pub tangents: Option<Vec<Vec4>>,
    /// TEXCOORD_0 and TEXCOORD_1, when present.
    pub texcoords: [Option<Vec<Vec2>>; 2],
    /// COLOR_0 as linear RGBA, when present.
    pub colors: Option<Vec<Vec4>>,
    /// Triangles, counter-clockwise front faces in the mesh's space (for a world-space
    /// mesh the winding is already flipped for negative-determinant node transforms;
    /// an instance's mirroring is applied by its [`Placement`]). Every index is in range.
    pub indices: Vec<[u32; 3]>,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

impl Mesh {
    /// The borrowed geometry an accelerator builds from.
    pub fn triangle_mesh(&self) -> TriangleMesh<'_> {
        TriangleMesh { positions: &self.positions, indices: &self.indices }
    }
}

/// glTF `alphaMode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AlphaMode {
    /// Alpha ignored.
    #[default]
    Opaque,
    /// Alpha compared with the material's cutoff; below it, the surface is not there.
    Mask,
    /// Alpha blended.
    Blend,
}

/// `KHR_texture_transform` (defined beside the footprints it transforms, which sit below
/// the scene in the module graph).
pub use crate::footprint::UvTransform;

/// A material's reference to a texture (glTF `textureInfo`).
#[derive(Clone, Debug)]
pub struct TextureRef {
    /// Index into [`Scene::textures`].
    pub texture: usize,
    /// Which TEXCOORD set (0 or 1) the texture reads.
    pub tex_coord: usize,
    /// `KHR_texture_transform`, identity when absent.
    pub transform: UvTransform,
}

/// glTF metallic-roughness material (spec section 3.9 and appendix B).
#[derive(Clone, Debug)]
pub struct Material {
    /// Name, for messages.
    pub name: String,
    /// Linear RGBA factor.
    pub base_color_factor: Vec4,
    /// sRGB-encoded base colour texture (decoded to linear on load).
    pub base_color_texture: Option<TextureRef>,
    /// Metalness factor.
    pub metallic_factor: f32,
    /// Perceptual roughness factor.
    pub roughness_factor: f32,
    /// Roughness in G, metalness in B (linear).
    pub metallic_roughness_texture: Option<TextureRef>,
    /// Tangent-space normal map (linear).
    pub normal_texture: Option<TextureRef>,
    /// `normalTexture.scale`.
    pub normal_scale: f32,
    /// Ambient occlusion in R (linear).
    pub occlusion_texture: Option<TextureRef>,
    /// `occlusionTexture.strength`.
    pub occlusion_strength: f32,
    /// Linear RGB emissive factor.
    pub emissive_factor: Vec3,
    /// `KHR_materials_emissive_strength`, 1 when absent.
    pub emissive_strength: f32,
    /// sRGB-encoded emissive texture (decoded to linear on load).
    pub emissive_texture: Option<TextureRef>,
    /// Alpha mode.
    pub alpha_mode: AlphaMode,
    /// Alpha cutoff for [`AlphaMode::Mask`].
    pub alpha_cutoff: f32,
    /// Whether back faces are shaded as front faces.
    pub double_sided: bool,
    /// `KHR_materials_unlit`: the base colour is the emitted radiance; no lighting.
    pub unlit: bool,
    /// `KHR_materials_ior`: index of refraction of the dielectric part (1.5 when absent).
    pub ior: f32,
    /// `KHR_materials_specular`: dielectric specular layer strength and F0 tint.
    pub specular: Specular,
    /// `KHR_materials_pbrSpecularGlossiness`, converted to metallic-roughness per point
    /// at shading time; its diffuse texture is in [`Material::base_color_texture`].
    pub specular_glossiness: Option<SpecularGlossiness>,
    /// `KHR_materials_clearcoat`, `None` when absent or `clearcoatFactor` is 0 (the
    /// extension: a zero factor disables the layer).
    pub clearcoat: Option<Clearcoat>,
    /// `KHR_materials_sheen`, `None` when absent or `sheenColorFactor` is black (the
    /// extension: a zero colour disables the layer).
    pub sheen: Option<Sheen>,
    /// `KHR_materials_transmission`, `None` when absent or `transmissionFactor` is 0
    /// (a zero factor scales any texture to zero: no transmission).
    pub transmission: Option<Transmission>,
    /// `KHR_materials_volume`, `None` when absent or `thicknessFactor` is 0 (the
    /// extension: thickness 0 means thin-walled).
    pub volume: Option<Volume>,
}

impl Material {
    /// Every texture the material reads, core and extension slots alike.
    pub fn textures(&self) -> impl Iterator<Item = &TextureRef> {
        [
            &self.base_color_texture,
            &self.metallic_roughness_texture,
            &self.normal_texture,
            &self.occlusion_texture,
            &self.emissive_texture,
            &self.specular.texture,
            &self.specular.color_texture,
        ]
        .into_iter()
        .chain(self.specular_glossiness.as_ref().map(|sg| &sg.texture))
        .chain(
            self.clearcoat
                .iter()
                .flat_map(|c| [&c.texture, &c.roughness_texture, &c.normal_texture]),
        )
        .chain(self.sheen.iter().flat_map(|s| [&s.color_texture, &s.roughness_texture]))
        .chain(self.transmission.iter().map(|t| &t.texture))
        .flatten()
    }

    /// Every texture slot, mutable (the loader points draft references at scene
    /// textures through it).
    pub fn texture_slots_mut(&mut self) -> impl Iterator<Item = &mut Option<TextureRef>> {
        let sg = self.specular_glossiness.as_mut().map(|sg| &mut sg.texture);
        let cc = self
            .clearcoat
            .as_mut()
            .map(|c| [&mut c.texture, &mut c.roughness_texture, &mut c.normal_texture]);
        let sh = self.sheen.as_mut().map(|s| [&mut s.color_texture, &mut s.roughness_texture]);
        let tr = self.transmission.as_mut().map(|t| &mut t.texture);
        [
            &mut self.base_color_texture,
            &mut self.metallic_roughness_texture,
            &mut self.normal_texture,
            &mut self.occlusion_texture,
            &mut self.emissive_texture,
            &mut self.specular.texture,
            &mut self.specular.color_texture,
        ]
        .into_iter()
        .chain(sg)
        .chain(cc.into_iter().flatten())
        .chain(sh.into_iter().flatten())
        .chain(tr)
    }
}

/// `KHR_materials_specular` (strength in the texture's A channel, colour in RGB).
#[derive(Clone, Debug)]
pub struct Specular {
    /// `specularFactor`.
    pub factor: f32,
    /// `specularTexture` (linear; alpha channel used).
    pub texture: Option<TextureRef>,
    /// `specularColorFactor` (linear RGB).
    pub color_factor: Vec3,
    /// `specularColorTexture` (sRGB-encoded, decoded to linear).
    pub color_texture: Option<TextureRef>,
}

impl Default for Specular {
    fn default() -> Self {
        Self { factor: 1.0, texture: None, color_factor: Vec3::ONE, color_texture: None }
    }
}

/// `KHR_materials_clearcoat`: a specular GGX layer (F0 0.04) over the material.
#[derive(Clone, Debug)]
pub struct Clearcoat {
    /// `clearcoatFactor`.
    pub factor: f32,
    /// `clearcoatTexture` (linear; R channel used).
    pub texture: Option<TextureRef>,
    /// `clearcoatRoughnessFactor` (perceptual roughness of the coat).
    pub roughness_factor: f32,
    /// `clearcoatRoughnessTexture` (linear; G channel used).
    pub roughness_texture: Option<TextureRef>,
    /// `clearcoatNormalTexture` (linear RGB); without it the coat is not normal-mapped,
    /// even when the base is.
    pub normal_texture: Option<TextureRef>,
    /// `clearcoatNormalTexture.scale`.
    pub normal_scale: f32,
}

/// `KHR_materials_transmission`: the share of light passing through the dielectric
/// surface (a specular BTDF instead of the diffuse lobe).
#[derive(Clone, Debug)]
pub struct Transmission {
    /// `transmissionFactor`.
    pub factor: f32,
    /// `transmissionTexture` (linear; R channel used).
    pub texture: Option<TextureRef>,
}

/// `KHR_materials_volume`: the mesh bounds a homogeneous refractive, absorbing medium.
#[derive(Clone, Debug)]
pub struct Volume {
    /// `thicknessFactor` (mesh units; > 0 here). Only rasterizers need its value (and
    /// `thicknessTexture`'s, which is not read): a ray tracer measures the distance
    /// travelled inside.
    pub thickness_factor: f32,
    /// `attenuationColor` (linear RGB): the colour white light turns into after
    /// `attenuation_distance`.
    pub attenuation_color: Vec3,
    /// `attenuationDistance` (+inf: no attenuation).
    pub attenuation_distance: f32,
}

impl Volume {
    /// The extinction coefficient `sigma_t = -ln(attenuationColor) / attenuationDistance`
    /// (KHR_materials_volume, "Attenuation"); 0 (no attenuation) for an infinite
    /// distance, per channel.
    pub fn sigma_t(&self) -> Vec3 {
        let d = self.attenuation_distance;
        if !(d.is_finite() && d > 0.0) {
            return Vec3::ZERO;
        }
        let c = self.attenuation_color.clamp(Vec3::splat(1e-30), Vec3::ONE);
        Vec3::new(-c.x.ln(), -c.y.ln(), -c.z.ln()) / d
    }
}

/// `KHR_materials_sheen`: a Charlie sheen layer (Estevez & Kulla 2017) over the material.
#[derive(Clone, Debug)]
pub struct Sheen {
    /// `sheenColorFactor` (linear RGB).
    pub color_factor: Vec3,
    /// `sheenColorTexture` (sRGB-encoded, decoded to linear; RGB used).
    pub color_texture: Option<TextureRef>,
    /// `sheenRoughnessFactor`.
    pub roughness_factor: f32,
    /// `sheenRoughnessTexture` (linear; A channel used).
    pub roughness_texture: Option<TextureRef>,
}

/// `KHR_materials_pbrSpecularGlossiness` factors and its specular-glossiness texture.
#[derive(Clone, Debug)]
pub struct SpecularGlossiness {
    /// `diffuseFactor` (linear RGBA).
    pub diffuse_factor: Vec4,
    /// `specularFactor` (linear RGB).
    pub specular_factor: Vec3,
    /// `glossinessFactor`.
    pub glossiness_factor: f32,
    /// `specularGlossinessTexture`: sRGB specular in RGB, linear glossiness in A.
    pub texture: Option<TextureRef>,
}

impl Default for Material {
    /// The glTF default material: white, metallic 1, roughness 1, single-sided.
    fn default() -> Self {
        Self {
            name: "default".into(),
            base_color_factor: Vec4::ONE,
            base_color_texture: None,
            metallic_factor: 1.0,
            roughness_factor: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            emissive_factor: Vec3::ZERO,
            emissive_strength: 1.0,
            emissive_texture: None,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            double_sided: false,
            unlit: false,
            ior: 1.5,
            specular: Specular::default(),
            specular_glossiness: None,
            clearcoat: None,
            sheen: None,
            transmission: None,
            volume: None,
        }
    }
}

/// Camera projection (glTF `camera`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with vertical field of view `yfov` (radians).
    Perspective {
        /// Vertical field of view in radians.
        yfov: f32,
        /// Width / height, when the file fixes it.
        aspect_ratio: Option<f32>,
        /// Near plane distance.
        znear: f32,
        /// Far plane distance; `None` is infinite.
        zfar: Option<f32>,
    },
    /// Orthographic with half-extents `xmag`, `ymag`.
    Orthographic {
        /// Half width of the view volume.
        xmag: f32,
        /// Half height of the view volume.
        ymag: f32,
        /// Near plane distance.
        znear: f32,
        /// Far plane distance.
        zfar: f32,
    },
}

/// A camera placed in the world. glTF cameras look down their local -Z with +Y up.
#[derive(Clone, Debug)]
pub struct SceneCamera {
    /// Camera (or node) name.
    pub name: String,
    /// Projection.
    pub projection: Projection,
    /// Camera-to-world transform (rigid; scale removed).
    pub camera_to_world: Mat4,
}

/// `KHR_lights_punctual` light type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Parallel light along `direction`; intensity in lux.
    Directional,
    /// Point light at `position`; intensity in candela.
    Point,
    /// Spot light at `position` along `direction`; intensity in candela.
    Spot {
        /// Inner cone angle (radians).
        inner_cone_angle: f32,
        /// Outer cone angle (radians).
        outer_cone_angle: f32,
    },
}

/// A punctual light in world space.
#[derive(Clone, Debug)]
pub struct Light {
    /// Name, for messages.
    pub name: String,
    /// Type.
    pub kind: LightKind,
    /// Linear RGB colour.
    pub color: Vec3,
    /// Intensity (lux for directional, candela otherwise).
    pub intensity: f32,
    /// Range cut-off, `None` for infinite.
    pub range: Option<f32>,
    /// World-space position (unused for directional lights).
    pub position: Vec3,
    /// Unit world-space direction the light travels (node's -Z).
    pub direction: Vec3,
}

/// Whether the renderer implements a glTF extension the file uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExtensionSupport {
    /// The extension's meaning is implemented.
    Supported,
    /// The extension's data is not used; [`ExtensionUse::note`] says what is done instead.
    Ignored,
}

/// One entry of the file's `extensionsUsed`, with what the renderer does with it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ExtensionUse {
    /// Extension name, e.g. `KHR_materials_clearcoat`.
    pub name: String,
    /// Supported or ignored.
    pub support: ExtensionSupport,
    /// What is done with it (for an ignored one: what is done instead).
    pub note: String,
}

/// A loaded scene.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Where it came from (file path or `<built-in>`), for messages.
    pub source: String,
    /// Meshes, each stored once; index = geometry id.
    pub meshes: Vec<Mesh>,
    /// Placements of the meshes; index = instance id. Empty means flat: mesh `i` is
    /// drawn once, in world space, as instance `i`.
    pub instances: Vec<Instance>,
    /// Materials; meshes without one use an appended default.
    pub materials: Vec<Material>,
    /// Decoded textures, shared by every material that uses them.
    pub textures: Vec<Arc<Texture>>,
    /// Cameras from the file, in the order their nodes are visited (empty when it has
    /// none: `crate::camera::choose` then makes the default view).
    pub cameras: Vec<SceneCamera>,
    /// Lights from the file.
    pub lights: Vec<Light>,
    /// World-space bounds of all instances.
    pub bounds: Aabb,
    /// The file's `extensionsUsed`, each marked supported or ignored.
    pub extensions: Vec<ExtensionUse>,
    /// The file's animations.
    pub animations: Vec<AnimationInfo>,
    /// Index into [`Scene::animations`] of the animation applied, if any.
    pub animation: Option<usize>,
    /// Time in seconds at which the animation was evaluated.
    pub time: f32,
    /// Non-fatal problems met while loading (also printed by the CLI).
    pub warnings: Vec<String>,
}

impl Scene {
    /// Total triangle count, once per instance (what is drawn).
    pub fn triangle_count(&self) -> usize {
        if self.instances.is_empty() {
            return self.stored_triangle_count();
        }
        self.instances.iter().map(|i| self.meshes.get(i.mesh).map_or(0, |m| m.indices.len())).sum()
    }

    /// Triangles stored (each mesh once, however many instances place it).
    pub fn stored_triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.indices.len()).sum()
    }

    /// Number of instances (the mesh count for a flat scene).
    pub fn instance_count(&self) -> usize {
        if self.instances.is_empty() {
            self.meshes.len()
        } else {
            self.instances.len()
        }
    }

    /// Instance `inst_id` (a hit's [`crate::ray::Hit::inst_id`]) as mesh + placement.
    pub fn object(&self, inst_id: u32) -> Option<Object<'_>> {
        if self.instances.is_empty() {
            let mesh = self.meshes.get(inst_id as usize)?;
            return Some(Object { mesh, placement: &Placement::IDENTITY });
        }
        let inst = self.instances.get(inst_id as usize)?;
        Some(Object { mesh: self.meshes.get(inst.mesh)?, placement: &inst.placement })
    }

    /// The mesh index of instance `inst_id`.
    pub fn mesh_index(&self, inst_id: u32) -> Option<u32> {
        if self.instances.is_empty() {
            return ((inst_id as usize) < self.meshes.len()).then_some(inst_id);
        }
        self.instances.get(inst_id as usize).map(|i| i.mesh as u32)
    }

    /// The geometry the accelerators build from (geometry id = mesh index).
    pub fn triangle_meshes(&self) -> Vec<TriangleMesh<'_>> {
        self.meshes.iter().map(Mesh::triangle_mesh).collect()
    }

    /// The instances the accelerators build from (instance id = index); identity
    /// placements of every mesh for a flat scene.
    pub fn mesh_instances(&self) -> Vec<MeshInstance> {
        if self.instances.is_empty() {
            return (0..self.meshes.len())
                .map(|m| Instance { mesh: m, placement: Placement::IDENTITY }.accel())
                .collect();
        }
        self.instances.iter().map(Instance::accel).collect()
    }

    /// Builds an accelerator over `meshes` + `instances` with `build`, a backend's
    /// `build_instanced` (the borrowed views live only for the call).
    pub fn with_instanced<T>(&self, build: impl FnOnce(InstancedScene<'_>) -> T) -> T {
        let meshes = self.triangle_meshes();
        let instances = self.mesh_instances();
        build(InstancedScene { meshes: &meshes, instances: &instances })
    }

    /// The file camera chosen by `selector`: an index into [`Scene::cameras`] or a
    /// camera name; `None` picks the first. `crate::camera::choose::choose_camera` is
    /// the one place that decides which camera renders (with aimed and default views).
    pub fn camera(&self, selector: Option<&str>) -> Option<&SceneCamera> {
        match selector {
            None => self.cameras.first(),
            Some(s) => s
                .parse::<usize>()
                .ok()
                .and_then(|i| self.cameras.get(i))
                .or_else(|| self.cameras.iter().find(|c| c.name == s)),
        }
    }
}
