//! One sample: a traced bundle -> surface -> footprints -> material -> lights -> value.
//!
//! Alpha (glTF 2.0 specification, section 3.9.4):
//! - `MASK`: where alpha (base colour factor x texture x COLOR_0, filtered over the
//!   footprint) is below `alphaCutoff` the surface is not there: the centre ray
//!   continues past it, and so does every corner ray that hit the same instance, so the
//!   surface behind gets a proper footprint. Shadow rays pass cut-outs too.
//! - `BLEND`: the surface is composited over what lies behind it with its alpha
//!   (`C = a C_front + (1 - a) C_behind`, front to back, at most [`MAX_LAYERS`]
//!   layers); it casts a shadow of opacity alpha. AOVs come from the first surface.
//! - Single-sided materials are back-face culled, as the specification asks
//!   (`doubleSided: false` enables culling): camera rays pass through their back faces.
//!   For light the same holds from the light's side: a single-sided surface stops
//!   light only when the light is in front of it, so a shadow ray (surface point to
//!   light) passes a single-sided face it meets on the face's front side. That is what a
//!   rasterizer's culled shadow map does (Blender EEVEE with back-face culling for
//!   camera and shadows); a face the camera cannot see because it turns away from a
//!   light behind the camera then darkens nothing. Closed meshes still shadow fully:
//!   the faces turned towards the light block it. Double-sided back faces are shaded
//!   with flipped normals and block light from either side.

use super::background::Background;
use super::pending::{PendingSample, PendingSamples};
use super::profile::{self, StageTimes};
use super::surface::{
    corner_sample, interpolate, position_and_face_normal, shading_normal, SurfacePoint,
};
use crate::accel::Accel;
use crate::camera::RayBundle;
use crate::environment::Environment;
use crate::film::VisibleSurface;
use crate::footprint::{from_bundle, CameraSpread, SurfaceSample, UvFootprint};
use crate::integrator::surface::{brdf_facing, coat_normal, shading_frame, Interior};
use crate::integrator::{PathRequest, RayCone, ShadingPoint, Tracer};
use crate::ray::{Hit, Ray};
use crate::sampling::PixelSampler;
use crate::scene::{AlphaMode, Material, Object, Scene};
use crate::shading::layers::coated_emission;
use crate::shading::{evaluate, incident, specular_aa, Lighting};
use crate::texture::moments::SlopeStats;
use crate::texture::{LookupCache, PreparedTexture};
use glam::{Vec2, Vec3, Vec4};
use std::cell::RefCell;

mod see_through;

use see_through::Frame;

/// Most surfaces a camera or shadow ray passes (cut-outs, blends, culled back faces).
pub const MAX_LAYERS: usize = 16;

/// A surface hit being shaded: the instance, its material, the interpolated point,
/// the material inputs there, which face the ray met and the widened roughness.
#[derive(Clone, Copy)]
struct Shaded<'a> {
    mesh: &'a Object<'a>,
    material: &'a Material,
    sp: &'a SurfacePoint,
    params: &'a crate::shading::SurfaceParams,
    front: bool,
    /// Specular antialiasing's widened roughness and LEAN data, if applied.
    wide: Option<Widening>,
}

/// What specular antialiasing found for one hit ([`specular_aa`]).
#[derive(Clone, Copy)]
struct Widening {
    /// Roughness widened by the curvature and Toksvig's normal-map term.
    toksvig: f32,
    /// Roughness widened by the curvature alone (the LEAN lobe's base).
    curvature: f32,
    /// The normal map's slope statistics over the footprint, scaled by
    /// `normalTexture.scale` (trusted footprints only, as Toksvig's length).
    slopes: Option<SlopeStats>,
}

/// What a scene needs to be shaded; shared read-only by all threads.
pub struct ShadeContext<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Its accelerator.
    pub accel: &'a dyn Accel,
    /// One prepared texture per scene texture (same index).
    pub textures: &'a [PreparedTexture],
    /// Lights, ambient and background.
    pub lighting: &'a Lighting,
    /// Trace shadow rays (else lights are unshadowed).
    pub shadows: bool,
    /// Whether shadow rays must look at the surfaces they meet (some material is
    /// `MASK`, `BLEND` or single-sided) instead of stopping at the first.
    pub shadows_see_surfaces: bool,
    /// The glTF default material, for meshes whose material index is missing.
    pub default_material: &'a Material,
    /// What rays that hit nothing see.
    pub background: Background,
    /// Widen GGX roughness by the normal variation inside the footprint
    /// ([`crate::shading::specular_aa`]).
    pub specular_aa: bool,
    /// The environment map, if one is loaded (background [`Background::Env`]).
    pub env: Option<&'a Environment>,
    /// The integrator for sampled light (environment, area lights, bounces); `None`:
    /// punctual lights and the flat ambient term only, deterministic.
    pub tracer: Option<&'a Tracer<'a>>,
    /// Time the stages into [`ShadeCounters::times`] ([`super::profile`]).
    pub profile: bool,
}

/// A layer's outgoing radiance: `color`, plus (with a tracer) what the path `path`
/// finds (traced later with the tile's others; the sample's terms wait for it).
struct Radiance {
    color: Vec3,
    path: Option<PathRequest>,
}

impl Radiance {
    fn done(color: Vec3) -> Self {
        Self { color, path: None }
    }
}

/// The value of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleValue {
    /// Radiance, premultiplied by `alpha` (surfaces by their coverage, then the
    /// background by what is left of it).
    pub rgb: Vec3,
    /// Accumulated opacity of surfaces and background (1 over an opaque background).
    pub alpha: f32,
    /// The first visible surface, `None` when the ray hit nothing.
    pub surface: Option<VisibleSurface>,
}

/// Counters a tile accumulates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadeCounters {
    /// Extra camera rays (continuations past cut-outs, blends, culled faces).
    pub extra_rays: u64,
    /// Shadow rays traced.
    pub shadow_rays: u64,
    /// Stage times when profiling ([`super::profile`]).
    pub times: StageTimes,
}

/// A ray starting just beyond `t` along the same line (relative offset: the same
/// triangle is never hit twice, and no visible gap opens).
fn continue_ray(ray: &Ray, t: f32) -> Ray {
    Ray { tnear: t + t.abs().max(1e-6) * 1e-5, ..*ray }
}

/// Whether any texture of `material` reads TEXCOORD_`set`.
fn uses_uv_set(material: &Material, set: usize) -> bool {
    material.textures().any(|t| t.tex_coord == set)
}

thread_local! {
    /// Each render worker's texture lookup cache, kept from one shading point to the
    /// next: a fresh one clears several kilobytes of box slots per point (measured at
    /// 8% of a DamagedHelmet render's instructions), and keeping it is exact because
    /// the cache is keyed by the footprint its boxes were made for.
    static LOOKUP_CACHE: RefCell<LookupCache> = RefCell::new(LookupCache::default());
}

/// Runs `f` with this thread's lookup cache (a fresh one if it is in use further up
/// the stack, which shading never does today but a nested lookup must not panic on).
fn with_lookup_cache<R>(f: impl FnOnce(&mut LookupCache) -> R) -> R {
    super::with_worker_buffer(&LOOKUP_CACHE, f)
}

/// Offset scale for shadow-ray origins: a few float ulps at the point's magnitude.
fn offset_scale(p: Vec3) -> f32 {
    2e-5 * (1.0 + p.abs().max_element())
}

impl ShadeContext<'_> {
    fn material(&self, hit: &Hit) -> Option<(Object<'_>, &Material)> {
        let obj = self.scene.object(hit.inst_id)?;
        Some((obj, self.scene.materials.get(obj.material).unwrap_or(self.default_material)))
    }

    /// Filtered texture value of `tref` with the footprints of each UV set; `cache`
    /// carries the previous lookup's boxes to the next texture of the same point.
    fn lookup(
        &self,
        fps: &[Option<UvFootprint>; 2],
        tref: &crate::scene::TextureRef,
        cache: &mut LookupCache,
    ) -> Option<Vec4> {
        let fp = fps.get(tref.tex_coord).copied().flatten()?;
        let tex = self.textures.get(tref.texture)?;
        Some(tex.sample_cached(&fp.transformed(&tref.transform), cache))
    }

    /// Alpha of `material` at a point whose footprints are `fps`.
    fn alpha(&self, material: &Material, color: Vec4, fps: &[Option<UvFootprint>; 2]) -> f32 {
        let mut a = material.base_color_factor.w * color.w;
        if let Some(t) = &material.base_color_texture {
            if let Some(v) = with_lookup_cache(|cache| self.lookup(fps, t, cache)) {
                a *= v.w;
            }
        }
        a
    }

    /// Opacity of a surface for the visibility of what lies behind it: 1 opaque,
    /// 0 cut out or culled, alpha for blends.
    fn coverage(&self, material: &Material, alpha: f32) -> f32 {
        match material.alpha_mode {
            AlphaMode::Opaque => 1.0,
            AlphaMode::Mask => {
                if alpha >= material.alpha_cutoff {
                    1.0
                } else {
                    0.0
                }
            }
            AlphaMode::Blend => alpha.clamp(0.0, 1.0),
        }
    }

    /// Fraction of light passing from `org` along `dir` over `(0, tfar)`.
    fn transmittance(&self, org: Vec3, dir: Vec3, tfar: f32, counters: &mut ShadeCounters) -> f32 {
        let ray = Ray::segment(org, dir, 0.0, tfar);
        counters.shadow_rays += 1;
        // Any-hit first: most lit points end here, whatever the materials.
        let blocked = self.accel.occluded(&ray);
        if !blocked || !self.shadows_see_surfaces {
            return if blocked { 0.0 } else { 1.0 };
        }
        let mut ray = ray;
        let mut trans = 1.0;
        for _ in 0..MAX_LAYERS {
            counters.shadow_rays += 1;
            let Some(hit) = self.accel.intersect(&ray) else { return trans };
            let Some((obj, material)) = self.material(&hit) else { return 0.0 };
            if material.alpha_mode == AlphaMode::Opaque {
                // An opaque blocker: only its face's orientation matters, so the
                // surface is not interpolated.
                let Some((_, ng)) = position_and_face_normal(&obj, &hit) else { return 0.0 };
                // The ray meets a single-sided face's front: the light is behind the face.
                let culled = !material.double_sided && ng.dot(dir) < 0.0;
                if !culled {
                    return 0.0;
                }
                ray = continue_ray(&ray, hit.t);
                continue;
            }
            let Some(sp) = interpolate(&obj, &hit) else { return 0.0 };
            // The ray meets a single-sided face's front: the light is behind the face.
            let culled = !material.double_sided && sp.ng.dot(dir) < 0.0;
            if !culled {
                let fps = sp.uv.map(|uv| uv.map(UvFootprint::point));
                trans *= 1.0 - self.coverage(material, self.alpha(material, sp.color, &fps));
                if trans < 1e-3 {
                    return 0.0;
                }
            }
            ray = continue_ray(&ray, hit.t);
        }
        0.0
    }

    /// Which of the first 32 lights reach the surface that `ray` hit at `hit` (bit `i`
    /// for light `i`): the same shadow test as shading, used by antialiasing to find
    /// shadow edges between the corners of a pixel. 0 for a hit the scene cannot
    /// describe; all lights count as reaching when shadows are off.
    pub fn light_mask(&self, ray: &Ray, hit: &Hit, counters: &mut ShadeCounters) -> u32 {
        let Some((obj, _)) = self.material(hit) else { return 0 };
        let Some((position, ng)) = position_and_face_normal(&obj, hit) else { return 0 };
        let ng = if ng.dot(ray.dir) < 0.0 { ng } else { -ng };
        let eps = offset_scale(position);
        let mut mask = 0;
        for (i, light) in self.lighting.lights.iter().take(32).enumerate() {
            let Some(inc) = incident(light, position) else { continue };
            if ng.dot(inc.to_light) <= 0.0 {
                continue;
            }
            let lit = !self.shadows || {
                let tfar = if inc.distance.is_finite() {
                    inc.distance * (1.0 - 1e-4)
                } else {
                    f32::INFINITY
                };
                self.transmittance(position + ng * eps, inc.to_light, tfar, counters) > 0.5
            };
            if lit {
                mask |= 1 << i;
            }
        }
        mask
    }

    /// The instance (mesh + placement) and material `hit` names, if the scene has it.
    pub fn mesh_material(&self, hit: &Hit) -> Option<(Object<'_>, &Material)> {
        self.material(hit)
    }

    /// Shades one bundle: `rays` and their first hits `hits`. Its paths (with a
    /// tracer) are queued in `pending`, which gives the value once they are traced.
    pub fn shade(
        &self,
        rays: &RayBundle,
        hits: &[Option<Hit>; 5],
        spread: CameraSpread,
        sampler: &mut PixelSampler,
        counters: &mut ShadeCounters,
        pending: &mut PendingSamples,
    ) -> PendingSample {
        let mut rays = *rays;
        let mut hits = *hits;
        pending.begin();
        let mut alpha = 0.0f32;
        let mut trans = 1.0f32;
        let mut visible = None;
        for _ in 0..MAX_LAYERS {
            let Some(hit) = hits[0] else {
                let (bg, bg_alpha) = match (self.background, self.env) {
                    (Background::Env, Some(env)) => {
                        let corners = [rays[1].dir, rays[2].dir, rays[3].dir, rays[4].dir];
                        (env.radiance_filtered(rays[0].dir, &corners), 1.0)
                    }
                    _ => self.background.seen(self.lighting),
                };
                pending.add(trans, bg);
                alpha += trans * bg_alpha;
                return pending.finish(alpha.min(1.0), visible);
            };
            let surface = self
                .material(&hit)
                .and_then(|(obj, m)| interpolate(&obj, &hit).map(|sp| (obj, m, sp)));
            let Some((mesh, material, sp)) = surface else {
                // A hit the scene cannot describe: skip it rather than panic.
                self.advance(&mut rays, &mut hits, hit, counters);
                continue;
            };
            let front = sp.ng.dot(rays[0].dir) < 0.0;
            if !front && !material.double_sided {
                self.advance(&mut rays, &mut hits, hit, counters);
                continue;
            }
            let clock = profile::start(self.profile);
            let fps = self.footprints(&rays, &hits, &sp, spread, material);
            let clock = profile::lap(clock, &mut counters.times.footprint_ns);
            let (params, slopes) = with_lookup_cache(|cache| {
                let params = evaluate(material, sp.color, |t| self.lookup(&fps, t, cache));
                let slopes = self.specular_aa.then(|| self.slopes(&fps, material, cache));
                (params, slopes.flatten())
            });
            let clock = profile::lap(clock, &mut counters.times.filter_ns);
            let wide = self
                .specular_aa
                .then(|| self.widened_roughness(&hits, &mesh, material, &sp, &params, slopes));
            let cover = self.coverage(material, params.base_color.w);
            if cover > 0.0 {
                let dist = hit.t * rays[0].dir.length();
                let cone = RayCone {
                    width: spread.pixel_angle * dist + spread.pixel_size,
                    spread: spread.pixel_angle,
                };
                let at = Shaded { mesh: &mesh, material, sp: &sp, params: &params, front, wide };
                let (color, normal) = self.radiance(&at, &rays[0], cone, 0, sampler, counters);
                profile::lap(clock, &mut counters.times.shade_ns);
                match color.path {
                    None => pending.add(trans * cover, color.color),
                    Some(path) => {
                        let path = PathRequest { sampler: Some(*sampler), ..path };
                        pending.add_path(trans * cover, color.color, path);
                    }
                }
                alpha += trans * cover;
                if visible.is_none() {
                    let fp0 = fps[0];
                    visible = Some(VisibleSurface {
                        albedo: params.base_color.truncate(),
                        normal,
                        depth: hit.t,
                        uv: sp.uv[0].unwrap_or(Vec2::ZERO),
                        footprint: fp0.map_or(0.0, |f| f.area().max(0.0).sqrt()),
                        case: fp0.map_or(-1.0, |f| f.case as u8 as f32),
                    });
                }
                trans *= 1.0 - cover;
                if trans < 1e-3 {
                    return pending.finish(alpha.min(1.0), visible);
                }
            }
            self.advance(&mut rays, &mut hits, hit, counters);
        }
        pending.finish(alpha.min(1.0), visible)
    }

    /// The base normal map's slope statistics over its footprint (LEAN mapping), when
    /// its moment tables exist.
    fn slopes(
        &self,
        fps: &[Option<UvFootprint>; 2],
        material: &Material,
        cache: &mut LookupCache,
    ) -> Option<SlopeStats> {
        let t = material.normal_texture.as_ref()?;
        let fp = fps.get(t.tex_coord).copied().flatten()?;
        let tex = self.textures.get(t.texture)?;
        tex.slope_stats_cached(&fp.transformed(&t.transform), cache)
    }

    /// The roughness widened by the bundle's curvature and the filtered normal map's
    /// shortening, the curvature alone, and the trusted slope statistics
    /// ([`specular_aa`]).
    fn widened_roughness(
        &self,
        hits: &[Option<Hit>; 5],
        mesh: &Object<'_>,
        material: &Material,
        sp: &SurfacePoint,
        params: &crate::shading::SurfaceParams,
        slopes: Option<SlopeStats>,
    ) -> Widening {
        // Corners on the centre's smooth surface: the same mesh and no crease between
        // (the refinement's crease test); the others count as missing.
        let centre_tri = mesh.indices.get(sp.prim_id as usize);
        let corners: [Option<Vec3>; 4] = std::array::from_fn(|k| {
            let h = hits[k + 1].filter(|h| h.inst_id == sp.inst_id)?;
            let n = shading_normal(mesh, &h)?;
            let tri = mesh.indices.get(h.prim_id as usize)?;
            let crease = centre_tri.is_some_and(|c| super::refine::is_crease(sp.n, c, n, tri));
            (!crease).then_some(n)
        });
        let dn = specular_aa::bundle_normal_derivatives(sp.n, corners);
        // Toksvig's length is that of the average of the map's own (unit) normals,
        // before `normalTexture.scale` stretches x and y. It is trusted only for a
        // footprint on one smooth surface (all four corners there): a reduced footprint
        // at a silhouette, seam or crease averages the map over a stretched or clipped
        // region, and widening there was measured to raise the edge error.
        let s = material.normal_scale;
        let trusted = corners.iter().all(Option::is_some);
        let length = params.normal_ts.filter(|_| trusted).map(|t| {
            let unscaled = if s != 0.0 { t * Vec3::new(1.0 / s, 1.0 / s, 1.0) } else { t };
            unscaled.length()
        });
        Widening {
            toksvig: specular_aa::widen_roughness(params.roughness, dn, length),
            curvature: specular_aa::widen_roughness(params.roughness, dn, None),
            slopes: slopes.filter(|_| trusted).map(|m| m.scaled(f64::from(s))),
        }
    }

    /// Moves the centre ray past `hit`, and every corner ray that hit the same mesh
    /// past its own hit, then re-traces them.
    fn advance(
        &self,
        rays: &mut RayBundle,
        hits: &mut [Option<Hit>; 5],
        hit: Hit,
        counters: &mut ShadeCounters,
    ) {
        for k in 0..5 {
            if let Some(h) = hits[k] {
                if k == 0 || h.inst_id == hit.inst_id {
                    rays[k] = continue_ray(&rays[k], h.t);
                    hits[k] = self.accel.intersect(&rays[k]);
                    counters.extra_rays += 1;
                }
            }
        }
    }

    /// The footprint of each UV set the mesh has and the material reads (set 0 is
    /// always computed: the `uv`, `footprint.size` and `bundle.case` AOVs use it).
    fn footprints(
        &self,
        rays: &RayBundle,
        hits: &[Option<Hit>; 5],
        sp: &SurfacePoint,
        spread: CameraSpread,
        material: &Material,
    ) -> [Option<UvFootprint>; 2] {
        std::array::from_fn(|set| {
            if set != 0 && !uses_uv_set(material, set) {
                return None;
            }
            let center = sp.center_surface(set)?;
            let corners: [Option<SurfaceSample>; 4] = std::array::from_fn(|k| {
                let h = hits[k + 1]?;
                let obj = self.scene.object(h.inst_id)?;
                corner_sample(&obj, &h, set)
            });
            let fp = from_bundle(rays, &center, &corners, spread);
            let finite = fp.center.is_finite() && fp.corners.iter().all(|c| c.is_finite());
            Some(if finite { fp } else { UvFootprint::point(center.sample.uv) })
        })
    }

    /// Outgoing radiance towards the camera and the shading normal used. With a
    /// tracer, everything but the surface's own emission comes from a path (`cone`: the
    /// ray cone arriving at the hit), returned to be traced with the others. Without one, a transmissive surface adds what its
    /// smooth transmitted ray sees ([`Self::see_through`], `depth` of them so far).
    fn radiance(
        &self,
        at: &Shaded<'_>,
        ray: &Ray,
        cone: RayCone,
        depth: u32,
        sampler: &mut PixelSampler,
        counters: &mut ShadeCounters,
    ) -> (Radiance, Vec3) {
        let Shaded { mesh, material, sp, params, front, wide } = *at;
        let v = (-ray.dir).normalize_or(Vec3::Z);
        let (ng, n) = shading_frame(sp, material, params, v, front);
        let coat = coat_normal(sp, material, params, v, front);
        let with_roughness = |roughness| crate::shading::SurfaceParams { roughness, ..*params };
        let widened = wide.map(|w| with_roughness(w.toksvig));
        if let Some(tracer) = self.tracer {
            // Sampled light draws directions from the lobe, so the widened lobe is the
            // one sampled and evaluated (no envelope: it needs one lobe to sample).
            let p = widened.as_ref().unwrap_or(params);
            let x = ShadingPoint {
                position: sp.position,
                ng,
                n,
                brdf: brdf_facing(p, tracer.lambertian, coat, front),
                curvature: crate::integrator::surface::hit_curvature(mesh, sp.prim_id),
                interior: Interior::of(p, ng, front),
            };
            let path = PathRequest { x, v, cone, sampler: None };
            return (Radiance { color: coated_emission(params, coat, v), path: Some(path) }, n);
        }
        if params.unlit {
            // KHR_materials_unlit: the base colour is the radiance.
            return (Radiance::done(params.base_color.truncate()), n);
        }
        let brdf = brdf_facing(params, false, coat, front);
        // LEAN mapping replaces Toksvig's widening where the slope moments exist and
        // the lobe is the base alone; the curvature's envelope stays.
        let lean = wide
            .and_then(|w| w.slopes.map(|m| (w, m)))
            .filter(|_| specular_aa::lean_applies(&brdf));
        let tangent = material.normal_texture.as_ref().and_then(|t| sp.tangent_for(t.tex_coord));
        let lean_lobe = lean.zip(tangent).and_then(|((_, m), tangent)| {
            let big_n = if front { sp.n } else { -sp.n };
            specular_aa::LeanLobe::new(&m, big_n, tangent, n)
        });
        let brdf_wide = match lean {
            Some((w, _)) => Some(brdf_facing(&with_roughness(w.curvature), false, coat, front)),
            None => widened.as_ref().map(|p| brdf_facing(p, false, coat, front)),
        };
        let mut color = coated_emission(params, coat, v)
            + self.lighting.ambient * params.occlusion * brdf.ambient(n, v);
        let eps = offset_scale(sp.position);
        for light in &self.lighting.lights {
            let Some(inc) = incident(light, sp.position) else { continue };
            let l = inc.to_light;
            let n_l = n.dot(l);
            if n_l <= 0.0 || ng.dot(l) <= 0.0 {
                continue;
            }
            // Specular antialiasing: the lower envelope of the lobe and its widened
            // version (the widening bounds a highlight's peak, but its isotropic tails
            // overestimate scratched or sloped normals).
            let f = specular_aa::envelope(&brdf, brdf_wide.as_ref(), lean_lobe.as_ref(), n, v, l);
            if f == Vec3::ZERO {
                continue;
            }
            let vis = if self.shadows {
                let org = sp.position + ng * eps;
                let tfar = if inc.distance.is_finite() {
                    inc.distance * (1.0 - 1e-4)
                } else {
                    f32::INFINITY
                };
                self.transmittance(org, l, tfar, counters)
            } else {
                1.0
            };
            color += f * inc.irradiance * (n_l * vis);
        }
        if brdf.transmission.is_some() {
            let interior = Interior::of(params, ng, front);
            let from = Frame { position: sp.position, ng, n, v, interior };
            color += self.see_through(&brdf, &from, cone, depth, sampler, counters);
        }
        (Radiance::done(color), n)
    }
}
