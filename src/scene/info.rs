//! A serialisable summary of a loaded scene, printed by `satrender info`.

use super::{AnimationInfo, ExtensionSupport, ExtensionUse, LightKind, Projection, Scene};
use crate::texture::{ColorSpace, Texels, WrapMode};
use serde::Serialize;
use std::fmt;
use std::time::Duration;

/// What a scene contains, in numbers.
#[derive(Clone, Debug, Serialize)]
pub struct SceneInfo {
    /// Where the scene came from.
    pub source: String,
    /// Total triangles.
    pub triangles: usize,
    /// Total vertices.
    pub vertices: usize,
    /// Meshes (geometry ids).
    pub meshes: usize,
    /// Instances placing the meshes (equals `meshes` for a flat scene).
    pub instances: usize,
    /// Triangles stored, each mesh once (`triangles` counts them once per instance).
    pub stored_triangles: usize,
    /// Materials, including an appended default material.
    pub materials: Vec<String>,
    /// Decoded textures.
    pub textures: Vec<TextureInfo>,
    /// Cameras of the file (`satrender info` also prints the camera `render` would use).
    pub cameras: Vec<CameraInfo>,
    /// Lights.
    pub lights: Vec<LightInfo>,
    /// World-space bounds, `None` for an empty scene.
    pub bounds: Option<BoundsInfo>,
    /// The file's `extensionsUsed`, each `supported` or `ignored` with what is done.
    pub extensions: Vec<ExtensionUse>,
    /// The file's animations (name, duration in seconds).
    pub animations: Vec<AnimationInfo>,
    /// Index of the animation applied, if any.
    pub animation: Option<usize>,
    /// Time at which it was evaluated, in seconds.
    pub time: f32,
    /// Wall-clock load time in milliseconds.
    pub load_time_ms: f64,
    /// Warnings met while loading.
    pub warnings: Vec<String>,
}

/// One texture.
#[derive(Clone, Debug, Serialize)]
pub struct TextureInfo {
    /// Image name or URI.
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels per texel.
    pub channels: u8,
    /// Storage of the decoded texels: `u8`, `u16` or `f32`.
    pub storage: &'static str,
    /// Colour space of the source image: `srgb` or `linear`.
    pub color_space: &'static str,
    /// Wrap along U (`wrapS`).
    pub wrap_s: &'static str,
    /// Wrap along V (`wrapT`).
    pub wrap_t: &'static str,
}

/// One camera.
#[derive(Clone, Debug, Serialize)]
pub struct CameraInfo {
    /// Name.
    pub name: String,
    /// `perspective` or `orthographic`.
    pub kind: &'static str,
    /// Vertical field of view in degrees (perspective) or half-height (orthographic).
    pub yfov_deg_or_ymag: f32,
    /// World-space position.
    pub position: [f32; 3],
}

/// One light.
#[derive(Clone, Debug, Serialize)]
pub struct LightInfo {
    /// Name.
    pub name: String,
    /// `directional`, `point` or `spot`.
    pub kind: &'static str,
    /// Intensity (lux or candela).
    pub intensity: f32,
    /// Linear RGB colour.
    pub color: [f32; 3],
}

/// Axis-aligned bounds.
#[derive(Clone, Debug, Serialize)]
pub struct BoundsInfo {
    /// Minimum corner.
    pub min: [f32; 3],
    /// Maximum corner.
    pub max: [f32; 3],
}

fn wrap_name(w: WrapMode) -> &'static str {
    match w {
        WrapMode::Repeat => "repeat",
        WrapMode::MirroredRepeat => "mirrored-repeat",
        WrapMode::ClampToEdge => "clamp-to-edge",
    }
}

impl SceneInfo {
    /// Summarises `scene`, which took `load_time` to load.
    pub fn new(scene: &Scene, load_time: Duration) -> Self {
        Self {
            source: scene.source.clone(),
            triangles: scene.triangle_count(),
            vertices: scene.meshes.iter().map(|m| m.positions.len()).sum(),
            meshes: scene.meshes.len(),
            instances: scene.instance_count(),
            stored_triangles: scene.stored_triangle_count(),
            materials: scene.materials.iter().map(|m| m.name.clone()).collect(),
            textures: scene
                .textures
                .iter()
                .map(|t| TextureInfo {
                    name: t.name.clone(),
                    width: t.image.width,
                    height: t.image.height,
                    channels: t.image.channels,
                    storage: match t.image.texels {
                        Texels::U8(_) => "u8",
                        Texels::U16(_) => "u16",
                        Texels::F32(_) => "f32",
                    },
                    color_space: match t.source_color_space {
                        ColorSpace::Srgb => "srgb",
                        ColorSpace::Linear => "linear",
                    },
                    wrap_s: wrap_name(t.sampler.wrap_s),
                    wrap_t: wrap_name(t.sampler.wrap_t),
                })
                .collect(),
            cameras: scene
                .cameras
                .iter()
                .map(|c| {
                    let (kind, v) = match c.projection {
                        Projection::Perspective { yfov, .. } => ("perspective", yfov.to_degrees()),
                        Projection::Orthographic { ymag, .. } => ("orthographic", ymag),
                    };
                    CameraInfo {
                        name: c.name.clone(),
                        kind,
                        yfov_deg_or_ymag: v,
                        position: c.camera_to_world.w_axis.truncate().to_array(),
                    }
                })
                .collect(),
            lights: scene
                .lights
                .iter()
                .map(|l| LightInfo {
                    name: l.name.clone(),
                    kind: match l.kind {
                        LightKind::Directional => "directional",
                        LightKind::Point => "point",
                        LightKind::Spot { .. } => "spot",
                    },
                    intensity: l.intensity,
                    color: l.color.to_array(),
                })
                .collect(),
            bounds: (!scene.bounds.is_empty()).then(|| BoundsInfo {
                min: scene.bounds.min.to_array(),
                max: scene.bounds.max.to_array(),
            }),
            extensions: scene.extensions.clone(),
            animations: scene.animations.clone(),
            animation: scene.animation,
            time: scene.time,
            load_time_ms: load_time.as_secs_f64() * 1e3,
            warnings: scene.warnings.clone(),
        }
    }
}

impl fmt::Display for SceneInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "scene:     {}", self.source)?;
        writeln!(f, "triangles: {}", self.triangles)?;
        writeln!(f, "vertices:  {}", self.vertices)?;
        writeln!(f, "meshes:    {}", self.meshes)?;
        if self.instances != self.meshes || self.stored_triangles != self.triangles {
            writeln!(
                f,
                "instances: {} ({} triangles stored, {} drawn)",
                self.instances, self.stored_triangles, self.triangles
            )?;
        }
        writeln!(f, "materials: {} ({})", self.materials.len(), self.materials.join(", "))?;
        writeln!(f, "textures:  {}", self.textures.len())?;
        for t in &self.textures {
            writeln!(
                f,
                "  {:>5} x {:<5} {}ch {:<3} {:<6} wrap {}/{}  {}",
                t.width, t.height, t.channels, t.storage, t.color_space, t.wrap_s, t.wrap_t, t.name
            )?;
        }
        writeln!(f, "cameras:   {}", self.cameras.len())?;
        for c in &self.cameras {
            let what = if c.kind == "perspective" { "yfov" } else { "ymag" };
            let [x, y, z] = c.position;
            writeln!(
                f,
                "  {} {} {what} {:.3} at ({x:.3}, {y:.3}, {z:.3})",
                c.name, c.kind, c.yfov_deg_or_ymag
            )?;
        }
        writeln!(f, "lights:    {}", self.lights.len())?;
        for l in &self.lights {
            writeln!(f, "  {} {} intensity {}", l.name, l.kind, l.intensity)?;
        }
        match &self.bounds {
            Some(b) => writeln!(
                f,
                "bounds:    ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4})",
                b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]
            )?,
            None => writeln!(f, "bounds:    empty")?,
        }
        writeln!(f, "extensions: {}", self.extensions.len())?;
        for e in &self.extensions {
            let support = match e.support {
                ExtensionSupport::Supported => "supported",
                ExtensionSupport::Ignored => "ignored",
            };
            writeln!(f, "  {support:<9} {}: {}", e.name, e.note)?;
        }
        writeln!(f, "animations: {}", self.animations.len())?;
        for (i, a) in self.animations.iter().enumerate() {
            let applied = if self.animation == Some(i) {
                format!("  (applied at {} s)", self.time)
            } else {
                String::new()
            };
            writeln!(f, "  {i} {} {:.3} s{applied}", a.name, a.duration)?;
        }
        writeln!(f, "warnings:  {}", self.warnings.len())?;
        write!(f, "load time: {:.1} ms", self.load_time_ms)
    }
}
