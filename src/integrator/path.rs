//! The estimator: next-event estimation + BSDF sampling with MIS, along a path.
//!
//! At each vertex `x` with throughput `beta` (`beta = prod f cos / pdf` of the BSDF
//! samples so far):
//! 1. punctual lights: `beta f E cos V` (delta lights, no MIS, deterministic);
//! 2. environment: one sample `l ~ p_env`, weight `w = p_env^2 / (p_env^2 + p_bsdf^2)`
//!    (Veach's power heuristic), contribution `beta f L cos V w / p_env`;
//! 3. emissive triangles: one point by power, `p_light = p_area d^2 / |cos theta_l|`,
//!    same weighting;
//! 4. a BSDF sample `l ~ p_bsdf`: `beta *= f cos / p_bsdf`; if it escapes, the
//!    environment adds `beta L w_bsdf` with `w_bsdf = p_bsdf^2 / (p_bsdf^2 + p_env^2)`;
//!    if it hits an emitter, `beta Le w_bsdf` against `p_light`. The two weights of the
//!    same direction sum to one, so each light path is counted once.
//!
//! `direct` stops after step 4's first hit; `path` continues from it up to
//! `max_depth` BSDF samples. Russian roulette from the third bounce on continues with
//! probability `q = min(max(beta), 0.95)` and divides by it (unbiased). No step ever
//! multiplies by more than `f cos / pdf`, which is at most the BRDF's albedo on
//! average: a white furnace cannot gain energy.
//!
//! Secondary hits are shaded with textures filtered over the ray cone's footprint
//! ([`super::cone`]), so the SAT filters reflections and indirect light as well.

use super::cone::RayCone;
use super::emitters::Emitters;
use super::surface::{coat_normal, evaluate_hit, material_of, ShadingPoint};
use super::IntegratorKind;
use crate::accel::Accel;
use crate::environment::Environment;
use crate::footprint::UvFootprint;
use crate::ray::{Hit, Ray};
use crate::render::surface::interpolate;
use crate::sampling::{power_heuristic, PixelSampler};
use crate::scene::{AlphaMode, Light, Material, Scene};
use crate::shading::layers::coated_emission;
use crate::shading::{evaluate, incident};
use crate::texture::PreparedTexture;
use glam::Vec3;

/// Most surfaces a ray passes (cut-outs, blends, culled back faces) before giving up.
const MAX_LAYERS: usize = 16;

/// Most transmissions `direct` follows before the surface it lights (a glass
/// sphere's two boundaries, twice).
const MAX_DIRECT_TRANSMISSIONS: u32 = 4;

/// Rays a tracer traced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PathCounters {
    /// Bounce rays (BSDF samples, and their continuations past cut-outs).
    pub bounce_rays: u64,
    /// Shadow rays.
    pub shadow_rays: u64,
}

/// What lights a scene for the integrators, shared read-only by all threads.
pub struct Tracer<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Its accelerator.
    pub accel: &'a dyn Accel,
    /// Prepared textures (same index as the scene's).
    pub textures: &'a [PreparedTexture],
    /// Punctual lights.
    pub lights: &'a [Light],
    /// The environment, if any.
    pub env: Option<&'a Environment>,
    /// Emissive triangles.
    pub emitters: &'a Emitters,
    /// Direct or path.
    pub kind: IntegratorKind,
    /// Most BSDF samples along a path (`path` only).
    pub max_depth: u32,
    /// Trace shadow rays (else lights are unshadowed).
    pub shadows: bool,
    /// Whether any material is MASK or BLEND (visibility then evaluates alpha).
    pub has_alpha: bool,
    /// Material for meshes without one.
    pub default_material: &'a Material,
    /// Sample the environment in next-event estimation and weight by MIS; false:
    /// BSDF sampling alone finds it (the comparison of the convergence check).
    pub env_sampling: bool,
    /// Shade non-metals as Lambertian with their base colour (the white-furnace and
    /// cross-check reference, not a glTF material; see [`super::surface::brdf_for`]).
    pub lambertian: bool,
}

/// Offset scale for ray origins: a few float ulps at the point's magnitude.
fn offset_scale(p: Vec3) -> f32 {
    2e-5 * (1.0 + p.abs().max_element())
}

impl Tracer<'_> {
    fn mis(&self, a: f32, b: f32) -> f32 {
        power_heuristic(1.0, a, 1.0, b)
    }

    fn env_pdf(&self, d: Vec3) -> f32 {
        if !self.env_sampling {
            return 0.0;
        }
        self.env.map_or(0.0, |e| e.pdf(d))
    }

    /// Fraction of light passing from `org` along unit `dir` over `(0, tfar)`: cut-outs
    /// pass, blends let `1 - alpha` through, everything else blocks.
    fn visibility(&self, org: Vec3, dir: Vec3, tfar: f32, c: &mut PathCounters) -> f32 {
        if !self.shadows {
            return 1.0;
        }
        let mut ray = Ray::segment(org, dir, 0.0, tfar);
        c.shadow_rays += 1;
        if !self.has_alpha {
            return if self.accel.occluded(&ray) { 0.0 } else { 1.0 };
        }
        let mut trans = 1.0;
        for _ in 0..MAX_LAYERS {
            let Some(hit) = self.accel.intersect(&ray) else { return trans };
            let Some((mesh, m)) = material_of(self.scene, self.default_material, hit.inst_id)
            else {
                return 0.0;
            };
            if m.alpha_mode == AlphaMode::Opaque {
                return 0.0;
            }
            let Some(sp) = interpolate(&mesh, &hit) else { return 0.0 };
            let fps = sp.uv.map(|uv| uv.map(UvFootprint::point));
            let mut a = m.base_color_factor.w * sp.color.w;
            if let Some(t) = &m.base_color_texture {
                if let (Some(fp), Some(tex)) =
                    (fps.get(t.tex_coord).copied().flatten(), self.textures.get(t.texture))
                {
                    a *= tex.sample(&fp.transformed(&t.transform)).w;
                }
            }
            let cover = match m.alpha_mode {
                AlphaMode::Mask => f32::from(u8::from(a >= m.alpha_cutoff)),
                _ => a.clamp(0.0, 1.0),
            };
            trans *= 1.0 - cover;
            if trans < 1e-3 {
                return 0.0;
            }
            ray.tnear = hit.t + hit.t.abs().max(1e-6) * 1e-5;
            c.shadow_rays += 1;
        }
        0.0
    }

    /// Next-event estimation at `x` seen from `v`: punctual lights, one environment
    /// sample and one emitter sample, each MIS-weighted against the BSDF.
    fn direct(
        &self,
        x: &ShadingPoint,
        v: Vec3,
        s: &mut PixelSampler,
        c: &mut PathCounters,
    ) -> Vec3 {
        let mut sum = Vec3::ZERO;
        let eps = offset_scale(x.position);
        let org = x.position + x.ng * eps;
        for light in self.lights {
            let Some(inc) = incident(light, x.position) else { continue };
            let l = inc.to_light;
            let n_l = x.n.dot(l);
            if n_l <= 0.0 || x.ng.dot(l) <= 0.0 {
                continue;
            }
            let f = x.brdf.eval(x.n, v, l);
            if f == Vec3::ZERO {
                continue;
            }
            let tfar =
                if inc.distance.is_finite() { inc.distance * (1.0 - 1e-4) } else { f32::INFINITY };
            sum += f * inc.irradiance * (n_l * self.visibility(org, l, tfar, c));
        }
        if let Some(env) = self.env.filter(|_| self.env_sampling) {
            let r = s.next_2d();
            if let Some(es) = env.sample(r) {
                let l = es.dir;
                let n_l = x.n.dot(l);
                if n_l > 0.0 && x.ng.dot(l) > 0.0 && es.radiance != Vec3::ZERO {
                    let f = x.brdf.eval(x.n, v, l);
                    if f != Vec3::ZERO {
                        let w = self.mis(es.pdf, x.brdf.pdf(x.n, v, l));
                        let vis = self.visibility(org, l, f32::INFINITY, c);
                        sum += f * es.radiance * (n_l * w * vis / es.pdf);
                    }
                }
            }
        }
        if !self.emitters.is_empty() {
            let pick = s.next_2d();
            let r = s.next_2d();
            if let Some(e) = self.emitters.sample(self.scene, pick.x, r) {
                let d = e.position - x.position;
                let dist2 = d.length_squared();
                let dist = dist2.sqrt();
                let l = d / dist;
                let cos_l = -e.normal.dot(l);
                let n_l = x.n.dot(l);
                if dist > 0.0 && n_l > 0.0 && x.ng.dot(l) > 0.0 && cos_l.abs() > 1e-6 {
                    let le = self.emitted_at(e.inst_id, e.prim_id, e.bary, cos_l > 0.0, -l);
                    if le != Vec3::ZERO {
                        let pdf = e.pdf_area * dist2 / cos_l.abs();
                        let f = x.brdf.eval(x.n, v, l);
                        let w = self.mis(pdf, x.brdf.pdf(x.n, v, l));
                        let vis = self.visibility(org, l, dist * (1.0 - 1e-3), c);
                        sum += f * le * (n_l * w * vis / pdf);
                    }
                }
            }
        }
        sum
    }

    /// Emitted radiance of triangle `prim` of instance `inst` at barycentrics `bary`
    /// towards its front (`front`) or back side, along unit `toward` (textures
    /// point-sampled; under the clear coat if any, as a BSDF sample hitting it sees it).
    fn emitted_at(
        &self,
        inst: u32,
        prim: u32,
        bary: glam::Vec2,
        front: bool,
        toward: Vec3,
    ) -> Vec3 {
        let Some((mesh, m)) = material_of(self.scene, self.default_material, inst) else {
            return Vec3::ZERO;
        };
        if !front && !m.double_sided {
            return Vec3::ZERO;
        }
        let geom_id = self.scene.mesh_index(inst).unwrap_or(inst);
        let (u, v) = (bary.x, bary.y);
        let hit = Hit { t: 0.0, geom_id, inst_id: inst, prim_id: prim, u, v, ng: Vec3::Z };
        let Some(sp) = interpolate(&mesh, &hit) else { return Vec3::ZERO };
        let fps = sp.uv.map(|uv| uv.map(UvFootprint::point));
        let params = evaluate(m, sp.color, |t| {
            let fp = fps.get(t.tex_coord).copied().flatten()?;
            Some(self.textures.get(t.texture)?.sample(&fp.transformed(&t.transform)))
        });
        coated_emission(&params, coat_normal(&sp, m, &params, toward, front), toward)
    }

    /// Light reflected towards unit `v` by the surface point `x` (its own emission
    /// excluded), with `cone` the ray cone arriving at it.
    pub fn reflected(
        &self,
        x: &ShadingPoint,
        v: Vec3,
        cone: RayCone,
        s: &mut PixelSampler,
        c: &mut PathCounters,
    ) -> Vec3 {
        let max_depth = match self.kind {
            IntegratorKind::Direct => 1,
            IntegratorKind::Path => self.max_depth.max(1),
        };
        let mut sum = Vec3::ZERO;
        let mut beta = Vec3::ONE;
        let mut x = *x;
        let mut v = v;
        let mut cone = cone;
        let (mut depth, mut free_transmissions) = (0u32, 0u32);
        loop {
            sum += beta * self.direct(&x, v, s, c);
            let lobe = s.next_2d();
            let r = s.next_2d();
            let Some(bs) = x.brdf.sample(x.n, v, lobe.x, r) else { break };
            // Transmitted (below the shading normal): the geometric side must agree.
            let below = x.n.dot(bs.l) < 0.0;
            let g_l = x.ng.dot(bs.l);
            if g_l == 0.0 || (g_l < 0.0) != below {
                break;
            }
            beta *= bs.weight;
            if beta.max_element() <= 0.0 {
                break;
            }
            cone = cone.scatter(x.curvature, x.brdf.alpha);
            let side = if below { -x.ng } else { x.ng };
            let org = x.position + side * offset_scale(x.position);
            let mut ray = Ray::new(org, bs.l);
            let mut next = None;
            for _ in 0..MAX_LAYERS {
                c.bounce_rays += 1;
                let Some(hit) = self.accel.intersect(&ray) else { break };
                let at = cone.travel(hit.t);
                let Some(eh) =
                    evaluate_hit(self.scene, self.default_material, self.textures, &hit, bs.l, at)
                else {
                    ray.tnear = hit.t + hit.t.abs().max(1e-6) * 1e-5;
                    continue;
                };
                if eh.passes(|| s.next_1d()) {
                    ray.tnear = hit.t + hit.t.abs().max(1e-6) * 1e-5;
                    continue;
                }
                next = Some((hit, eh, at));
                break;
            }
            // The segment inside a volume is attenuated (Beer-Lambert) over its length.
            let inside = x.interior.filter(|i| i.contains(bs.l));
            // MIS weight of a light this sample finds: next-event estimation covers only
            // the viewer's side, so a transmitted direction is found by this sample alone.
            let weight = |p_light: f32| if below { 1.0 } else { self.mis(bs.pdf, p_light) };
            let Some((hit, eh, at)) = next else {
                if let Some(env) = self.env {
                    if let Some(i) = inside {
                        beta *= i.transmittance(f32::INFINITY);
                    }
                    sum += beta * env.radiance(bs.l) * weight(self.env_pdf(bs.l));
                }
                break;
            };
            if let Some(i) = inside {
                beta *= i.transmittance(hit.t);
            }
            let le = eh.emission(bs.l);
            if le != Vec3::ZERO {
                let cos_l = eh.sp.ng.dot(-bs.l).abs();
                let p_area = self.emitters.pdf_area(hit.inst_id, hit.prim_id);
                let p_light = if cos_l > 1e-6 { p_area * hit.t * hit.t / cos_l } else { 0.0 };
                sum += beta * le * weight(p_light);
            }
            // `direct` sees through transmissive surfaces: a transmission does not
            // count as its one bounce (up to MAX_DIRECT_TRANSMISSIONS of them).
            if below
                && self.kind == IntegratorKind::Direct
                && free_transmissions < MAX_DIRECT_TRANSMISSIONS
            {
                free_transmissions += 1;
            } else {
                depth += 1;
                if depth >= max_depth {
                    break;
                }
                if depth >= 3 {
                    let q = beta.max_element().min(0.95);
                    if s.next_1d() >= q {
                        break;
                    }
                    beta /= q;
                }
            }
            if beta.max_element() <= 0.0 {
                break;
            }
            x = eh.shading_point(bs.l, self.lambertian);
            v = -bs.l;
            cone = at;
        }
        sum
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::accel::bvh::Bvh;
    use crate::scene::Mesh;
    use glam::{Vec2, Vec4};
    use std::f32::consts::PI;

    /// A UV sphere of radius `r` at `c` with smooth normals (counter-clockwise outside).
    pub(crate) fn uv_sphere(c: Vec3, r: f32, stacks: u32, slices: u32, material: usize) -> Mesh {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut texcoords = Vec::new();
        for i in 0..=stacks {
            let th = PI * i as f32 / stacks as f32;
            for j in 0..=slices {
                let ph = 2.0 * PI * j as f32 / slices as f32;
                let n = Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin());
                positions.push(c + n * r);
                normals.push(n);
                texcoords.push(Vec2::new(j as f32 / slices as f32, i as f32 / stacks as f32));
            }
        }
        let mut indices = Vec::new();
        let w = slices + 1;
        for i in 0..stacks {
            for j in 0..slices {
                let (a, b, c2, d) =
                    (i * w + j, i * w + j + 1, (i + 1) * w + j, (i + 1) * w + j + 1);
                if i != 0 {
                    indices.push([a, c2, b]);
                }
                if i + 1 != stacks {
                    indices.push([b, c2, d]);
                }
            }
        }
        Mesh {
            name: "sphere".into(),
            positions,
            normals,
            texcoords: [Some(texcoords), None],
            indices,
            material,
            ..Mesh::default()
        }
    }

    /// Mean radiance seen on a white sphere in a uniform radiance-1 environment.
    fn furnace(metallic: f32, roughness: f32, lambertian: bool) -> (f32, f32) {
        let material = Material {
            base_color_factor: Vec4::ONE,
            metallic_factor: metallic,
            roughness_factor: roughness,
            ..Material::default()
        };
        furnace_with(material, lambertian)
    }

    /// Mean and largest pixel of a sphere of `material` in a uniform radiance-1
    /// environment.
    fn furnace_with(material: Material, lambertian: bool) -> (f32, f32) {
        let mut scene = Scene::default();
        let (metallic, roughness) = (material.metallic_factor, material.roughness_factor);
        scene.materials.push(material);
        scene.meshes.push(uv_sphere(Vec3::ZERO, 1.0, 24, 48, 0));
        let accel = Bvh::build(&scene.triangle_meshes()).unwrap();
        let env = Environment::uniform(Vec3::ONE);
        let emitters = Emitters::default();
        let default_material = Material::default();
        let tracer = Tracer {
            scene: &scene,
            accel: &accel,
            textures: &[],
            lights: &[],
            env: Some(&env),
            emitters: &emitters,
            kind: IntegratorKind::Path,
            max_depth: 8,
            shadows: true,
            has_alpha: false,
            default_material: &default_material,
            env_sampling: true,
            lambertian,
        };
        let mut c = PathCounters::default();
        let (mut sum, mut n, mut max) = (0.0f64, 0u32, 0.0f32);
        let eye = Vec3::new(0.0, 0.0, 4.0);
        for py in 0..12u32 {
            for px in 0..12u32 {
                let target = Vec3::new(px as f32 / 5.5 - 1.0, py as f32 / 5.5 - 1.0, 0.0) * 0.95;
                let dir = (target - eye).normalize();
                let Some(hit) = accel.intersect(&Ray::new(eye, dir)) else { continue };
                let cone = RayCone { width: 1e-3, spread: 1e-3 };
                let eh = evaluate_hit(&scene, &default_material, &[], &hit, dir, cone).unwrap();
                let x = eh.shading_point(dir, lambertian);
                let mut s = PixelSampler::new(1, px, py);
                let mut pixel = 0.0;
                for i in 0..64 {
                    s.start(i);
                    pixel += tracer
                        .reflected(&x, -dir, cone, &mut s, &mut c)
                        .dot(Vec3::splat(1.0 / 3.0));
                }
                pixel /= 64.0;
                max = max.max(pixel);
                sum += f64::from(pixel);
                n += 1;
            }
        }
        assert!(n > 80 && c.bounce_rays > 0 && c.shadow_rays > 0);
        let mean = (sum / f64::from(n)) as f32;
        eprintln!("furnace metallic {metallic} roughness {roughness} lambertian {lambertian}: mean {mean}, max {max}");
        (mean, max)
    }

    #[test]
    fn lambertian_white_furnace_is_one() {
        let (mean, max) = furnace(0.0, 1.0, true);
        assert!((mean - 1.0).abs() < 0.005, "{mean}");
        assert!(max < 1.08, "{max}");
    }

    #[test]
    fn layered_white_furnace_never_gains() {
        // A white rough dielectric under a white sheen and a full clear coat
        // (KHR_materials_sheen / _clearcoat): the layers are albedo-scaled and mixed,
        // so the sphere reflects no more than the bare base does (at most 1.02 above).
        let material = Material {
            base_color_factor: Vec4::ONE,
            metallic_factor: 0.0,
            roughness_factor: 0.5,
            clearcoat: Some(crate::scene::Clearcoat {
                factor: 1.0,
                texture: None,
                roughness_factor: 0.2,
                roughness_texture: None,
                normal_texture: None,
                normal_scale: 1.0,
            }),
            sheen: Some(crate::scene::Sheen {
                color_factor: Vec3::ONE,
                color_texture: None,
                roughness_factor: 0.5,
                roughness_texture: None,
            }),
            ..Material::default()
        };
        let (mean, max) = furnace_with(material, false);
        assert!((0.85..=1.02).contains(&mean), "layered {mean}");
        assert!(max < 1.08, "{max}");
    }

    #[test]
    fn transmissive_white_furnace_never_gains() {
        // White transmission-1 spheres (KHR_materials_transmission), thin-walled and as
        // a glass volume (KHR_materials_volume, ior 1.5), smooth and rough. Smooth, every
        // crossing splits light into exactly F and 1 - F, so the sphere equals the
        // radiance-1 environment up to the depth cut-off. Rough, the single-scattering
        // GGX microfacets lose energy: a thin wall is one GGX lobe (reflected, or
        // mirrored through the wall), so each of its two walls keeps what a white rough
        // metal sphere of the same roughness keeps (measured on the same sphere). Never
        // above 1, and no pixel far above: glass draws reflection or refraction per
        // microfacet with the odds of its F, so smooth glass samples weigh exactly 1.
        let (metal, _) = furnace(1.0, 0.5, false);
        let volume = crate::scene::Volume {
            thickness_factor: 1.0,
            attenuation_color: Vec3::ONE,
            attenuation_distance: f32::INFINITY,
        };
        for (name, rough, vol, lo, max_px) in [
            ("thin smooth", 0.0, None, 0.98, 1.08),
            ("thin rough", 0.5, None, metal * metal - 0.02, 1.08),
            ("glass smooth", 0.0, Some(volume.clone()), 0.97, 1.03),
            // Rough glass: each boundary is a single-scattering GGX interface of albedo
            // 0.80-0.99 (shading::transmission's quadrature), and rays reflected inside
            // meet several.
            ("glass rough", 0.5, Some(volume.clone()), 0.7, 1.08),
        ] {
            let material = Material {
                base_color_factor: Vec4::ONE,
                metallic_factor: 0.0,
                roughness_factor: rough,
                double_sided: vol.is_none(),
                transmission: Some(crate::scene::Transmission { factor: 1.0, texture: None }),
                volume: vol,
                ..Material::default()
            };
            let (mean, max) = furnace_with(material, false);
            eprintln!("transmissive furnace {name}: mean {mean}, max {max} (rough metal {metal})");
            assert!((lo..=1.01).contains(&mean), "{name}: {mean} (lower bound {lo})");
            assert!(max < max_px, "{name}: {max}");
        }
    }

    #[test]
    fn gltf_white_furnace_loses_a_little_and_never_gains() {
        let (mean, max) = furnace(0.0, 0.5, false);
        assert!((0.90..=1.02).contains(&mean), "dielectric {mean}");
        assert!(max < 1.08, "{max}");
        let (mean, _) = furnace(1.0, 0.5, false);
        assert!((0.85..=1.0).contains(&mean), "metal {mean}");
    }
}
