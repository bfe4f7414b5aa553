//! A hit turned into what the integrator needs: position, frame, BRDF, emission,
//! with textures filtered over the ray cone's footprint.

use super::cone::{triangle_curvature, uv_footprint, RayCone};
use crate::footprint::UvFootprint;
use crate::ray::Hit;
use crate::render::surface::{interpolate, SurfacePoint};
use crate::scene::{AlphaMode, Material, Object, Scene};
use crate::shading::layers::coated_emission;
use crate::shading::{evaluate, normal_map, MetalRoughBrdf, SurfaceParams};
use crate::texture::PreparedTexture;
use glam::Vec3;

/// A point being shaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    /// World position.
    pub position: Vec3,
    /// Unit geometric normal on the side the light arrives from (towards the viewer).
    pub ng: Vec3,
    /// Unit shading normal (normal-mapped), same side as `ng`.
    pub n: Vec3,
    /// The BRDF at the point.
    pub brdf: MetalRoughBrdf,
    /// Surface curvature estimate (for the cone leaving it).
    pub curvature: f32,
    /// The absorbing medium behind the surface when it bounds a `KHR_materials_volume`.
    pub interior: Option<Interior>,
}

/// The inside of a `KHR_materials_volume` at a boundary point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interior {
    /// Unit geometric normal pointing out of the volume (the mesh's front side).
    pub outward: Vec3,
    /// Extinction coefficient per unit length (0: clear).
    pub sigma_t: Vec3,
}

impl Interior {
    /// The interior behind a hit of material inputs `p` whose viewer-side geometric
    /// normal is `ng` (`front`: the viewer is outside); `None` unless `p` is a volume.
    pub fn of(p: &SurfaceParams, ng: Vec3, front: bool) -> Option<Self> {
        (p.volume && p.transmission > 0.0)
            .then(|| Self { outward: if front { ng } else { -ng }, sigma_t: p.sigma_t })
    }

    /// Whether a ray leaving the boundary along unit `dir` travels inside.
    pub fn contains(&self, dir: Vec3) -> bool {
        self.outward.dot(dir) < 0.0
    }

    /// Beer-Lambert transmittance `exp(-sigma_t d)` over distance `d` inside
    /// (KHR_materials_volume, "Attenuation"); `d` infinite gives 0 where `sigma_t > 0`.
    pub fn transmittance(&self, d: f32) -> Vec3 {
        let s = self.sigma_t;
        let one = |x: f32| if x > 0.0 { (-x * d).exp() } else { 1.0 };
        Vec3::new(one(s.x), one(s.y), one(s.z))
    }
}

/// The BSDF of a hit with material inputs `p` seen from its `front` or back side:
/// [`brdf_for`], with the refraction inverted inside a volume.
pub fn brdf_facing(p: &SurfaceParams, lambertian: bool, coat: Vec3, front: bool) -> MetalRoughBrdf {
    let b = brdf_for(p, lambertian, coat);
    if front {
        b
    } else {
        b.seen_from_inside()
    }
}

/// The shading frame of a hit: `(ng, n)` facing the viewer along `v`, the shading
/// normal normal-mapped when the material has a map, and bent back to just above the
/// horizon where interpolation or the map made it face away (silhouettes).
pub fn shading_frame(
    sp: &SurfacePoint,
    material: &Material,
    params: &SurfaceParams,
    v: Vec3,
    front: bool,
) -> (Vec3, Vec3) {
    let map = material.normal_texture.as_ref();
    let n = mapped_normal(sp, params.normal_ts, map, v, front);
    (if front { sp.ng } else { -sp.ng }, n)
}

/// The `KHR_materials_clearcoat` normal `Nc` of a hit, oriented like [`shading_frame`]'s
/// `n`: the interpolated normal perturbed by `clearcoatNormalTexture` only (the
/// extension: without its own map the coat is not normal-mapped, even when the base
/// is). The interpolated normal for a material without a coat.
pub fn coat_normal(
    sp: &SurfacePoint,
    material: &Material,
    params: &SurfaceParams,
    v: Vec3,
    front: bool,
) -> Vec3 {
    let map = material.clearcoat.as_ref().and_then(|c| c.normal_texture.as_ref());
    mapped_normal(sp, params.clearcoat_normal_ts, map, v, front)
}

/// `sp.n` perturbed by the tangent-space normal `ts` of texture `map` (when both
/// exist), turned to the viewer's side and kept just above the horizon.
fn mapped_normal(
    sp: &SurfacePoint,
    ts: Option<Vec3>,
    map: Option<&crate::scene::TextureRef>,
    v: Vec3,
    front: bool,
) -> Vec3 {
    let mut n = sp.n;
    if let (Some(ts), Some(t)) = (ts, map.and_then(|t| sp.tangent_for(t.tex_coord))) {
        n = normal_map::perturb(n, t, ts);
    }
    let (ng, mut n) = if front { (sp.ng, n) } else { (-sp.ng, -n) };
    let nv = n.dot(v);
    if nv < 1e-3 {
        n = (n + v * (1e-3 - nv)).normalize_or(ng);
    }
    n
}

/// The BRDF of material inputs `p` with its layers (`coat`: the clear-coat normal,
/// [`coat_normal`]); with `lambertian_dielectrics`, a non-metal (`metallic` 0) is a
/// pure Lambertian reflector of its base colour instead (the white-furnace and Mitsuba
/// cross-check reference, no layers; metals keep their GGX lobe).
pub fn brdf_for(p: &SurfaceParams, lambertian_dielectrics: bool, coat: Vec3) -> MetalRoughBrdf {
    let base = p.base_color.truncate();
    if lambertian_dielectrics && p.metallic <= 0.0 {
        MetalRoughBrdf::lambertian(base)
    } else if lambertian_dielectrics {
        MetalRoughBrdf::new(base, p.metallic, p.roughness)
    } else {
        MetalRoughBrdf::for_point(p, coat)
    }
}

/// Curvature of the hit triangle from its world-space vertex normals (0 without
/// normals).
pub fn hit_curvature(obj: &Object<'_>, prim: u32) -> f32 {
    let Some(t) = obj.indices(prim) else { return 0.0 };
    match obj.normals(t) {
        Some(n) => triangle_curvature(obj.positions(t), n),
        None => 0.0,
    }
}

/// A secondary hit evaluated with the cone's footprint.
#[derive(Clone, Copy, Debug)]
pub struct EvaluatedHit<'s> {
    /// Interpolated attributes.
    pub sp: SurfacePoint,
    /// The instance hit (mesh + placement).
    pub mesh: Object<'s>,
    /// Material.
    pub material: &'s Material,
    /// Material inputs after the texture lookups.
    pub params: SurfaceParams,
    /// Whether the ray hit the front face.
    pub front: bool,
}

/// Looks up instance `inst`'s mesh and material (the default for a missing index).
pub fn material_of<'s>(
    scene: &'s Scene,
    default: &'s Material,
    inst: u32,
) -> Option<(Object<'s>, &'s Material)> {
    let obj = scene.object(inst)?;
    Some((obj, scene.materials.get(obj.material).unwrap_or(default)))
}

/// Evaluates the material at `hit` of a ray with unit direction `dir` whose cone has
/// width `cone.width` at the hit.
pub fn evaluate_hit<'s>(
    scene: &'s Scene,
    default: &'s Material,
    textures: &[PreparedTexture],
    hit: &Hit,
    dir: Vec3,
    cone: RayCone,
) -> Option<EvaluatedHit<'s>> {
    let (mesh, material) = material_of(scene, default, hit.inst_id)?;
    let sp = interpolate(&mesh, hit)?;
    let front = sp.ng.dot(dir) < 0.0;
    let fps: [Option<UvFootprint>; 2] = std::array::from_fn(|set| {
        let uv = sp.uv[set]?;
        let (dpdu, dpdv) = sp.dpduv[set]?;
        Some(uv_footprint(cone.width, dir, uv, sp.ng, dpdu, dpdv))
    });
    let params = evaluate(material, sp.color, |t| {
        let fp = fps.get(t.tex_coord).copied().flatten()?;
        Some(textures.get(t.texture)?.sample(&fp.transformed(&t.transform)))
    });
    Some(EvaluatedHit { sp, mesh, material, params, front })
}

impl EvaluatedHit<'_> {
    /// The shading point seen along unit `dir` (`lambertian`: see [`brdf_for`]).
    pub fn shading_point(&self, dir: Vec3, lambertian: bool) -> ShadingPoint {
        let v = -dir;
        let (ng, n) = shading_frame(&self.sp, self.material, &self.params, v, self.front);
        let p = &self.params;
        let coat = coat_normal(&self.sp, self.material, p, v, self.front);
        ShadingPoint {
            position: self.sp.position,
            ng,
            n,
            brdf: brdf_facing(p, lambertian, coat, self.front),
            curvature: hit_curvature(&self.mesh, self.sp.prim_id),
            interior: Interior::of(p, ng, self.front),
        }
    }

    /// Emitted radiance towards the viewer of a ray along unit `dir` (front faces, and
    /// back faces of double-sided materials), under the clear coat if any.
    pub fn emission(&self, dir: Vec3) -> Vec3 {
        if self.front || self.material.double_sided {
            let v = -dir;
            coated_emission(
                &self.params,
                coat_normal(&self.sp, self.material, &self.params, v, self.front),
                v,
            )
        } else {
            Vec3::ZERO
        }
    }

    /// Whether a ray meeting this hit passes it: a single-sided material's back face
    /// (culled, glTF 3.9.2) unless the material bounds a volume (a ray inside it must
    /// meet its boundary), a cut-out (`MASK`), or a blend drawn as absent (`pick`, a
    /// uniform number, at or above alpha).
    pub fn passes(&self, pick: impl FnOnce() -> f32) -> bool {
        let m = self.material;
        if !self.front && !m.double_sided && !self.is_volume() {
            return true;
        }
        match m.alpha_mode {
            AlphaMode::Opaque => false,
            AlphaMode::Mask => self.alpha() < m.alpha_cutoff,
            AlphaMode::Blend => pick() >= self.alpha().clamp(0.0, 1.0),
        }
    }

    /// Whether the material bounds a refracting `KHR_materials_volume`.
    pub fn is_volume(&self) -> bool {
        self.params.volume && self.params.transmission > 0.0
    }

    /// Base-colour alpha.
    pub fn alpha(&self) -> f32 {
        self.params.base_color.w
    }
}
