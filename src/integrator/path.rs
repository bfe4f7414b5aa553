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
use super::regularize;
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
pub(crate) const MAX_LAYERS: usize = 16;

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
    /// Widen lobes after a bounce to the path's blur ([`super::regularize`]).
    pub regularize: bool,
    /// Most paths advanced together ([`super::batch`]); results do not depend on it
    /// (1: one path at a time, the oracle of the batching tests).
    pub batch: usize,
}

/// Offset scale for ray origins: a few float ulps at the point's magnitude.
fn offset_scale(p: Vec3) -> f32 {
    2e-5 * (1.0 + p.abs().max_element())
}

/// A ray past a hit at `t` along the same line (relative offset).
fn past(ray: &Ray, t: f32) -> Ray {
    Ray { tnear: t + t.abs().max(1e-6) * 1e-5, ..*ray }
}

/// One shadow ray's share of a vertex's next-event estimate: `factor (pre V / div)`
/// once its visibility `V` is known (the expression the estimate sums, in order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowTerm {
    /// `f L` (BRDF times incident radiance or irradiance).
    pub factor: Vec3,
    /// `cos theta` times the MIS weight (punctual lights: `cos theta`).
    pub pre: f32,
    /// The light sample's pdf (punctual lights: 1).
    pub div: f32,
}

impl ShadowTerm {
    /// The contribution with visibility `vis`.
    pub fn value(&self, vis: f32) -> Vec3 {
        self.factor * (self.pre * vis / self.div)
    }
}

/// What a shadow ray's hit decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadowStep {
    /// The visibility is known.
    Done(f32),
    /// The ray passed a cut-out or blend: trace this continuation.
    Continue(Ray),
}

/// What a bounce ray's hit decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BounceStep {
    /// The ray passed a surface (cut-out, blend drawn absent, culled face): trace this.
    Continue(Ray),
    /// The path continues from the hit (a new vertex).
    Vertex,
    /// The path is finished.
    Finished,
}

/// A BSDF sample in flight: its direction, pdf, the throughput and cone after it.
#[derive(Clone, Copy, Debug)]
struct Bounce {
    l: Vec3,
    pdf: f32,
    below: bool,
    beta: Vec3,
    cone: RayCone,
    /// Surfaces the ray has met so far (each traced once).
    layers: u32,
}

/// One path between the steps of [`Tracer`]: its vertex, throughput, sum, sampler.
#[derive(Clone, Copy, Debug)]
pub struct PathState {
    x: ShadingPoint,
    v: Vec3,
    cone: RayCone,
    /// The path's own sample sequence (draws happen in path order, whatever the batch).
    pub sampler: PixelSampler,
    beta: Vec3,
    /// Radiance gathered so far.
    pub sum: Vec3,
    depth: u32,
    free_transmissions: u32,
    bounce: Option<Bounce>,
    /// The path's blur: the GGX alpha no later lobe is narrower than
    /// ([`super::regularize`]).
    blur: f32,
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

    /// A path leaving surface point `x` towards unit `v`, with `cone` the ray cone
    /// arriving at it and `sampler` positioned at the path's first dimension.
    pub fn start(
        &self,
        x: ShadingPoint,
        v: Vec3,
        cone: RayCone,
        sampler: PixelSampler,
    ) -> PathState {
        PathState {
            x,
            v,
            cone,
            sampler,
            beta: Vec3::ONE,
            sum: Vec3::ZERO,
            depth: 0,
            free_transmissions: 0,
            bounce: None,
            blur: 0.0,
        }
    }

    /// Step 1 at a vertex, next-event estimation: punctual lights, one environment
    /// sample and one emitter sample, each MIS-weighted against the BSDF. Calls
    /// `shadow(ray, term)` for every light sample that needs a visibility, in the order
    /// the estimate sums them.
    pub fn next_event(&self, p: &mut PathState, mut shadow: impl FnMut(Ray, ShadowTerm)) {
        let (x, v, s) = (&p.x, p.v, &mut p.sampler);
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
            let term = ShadowTerm { factor: f * inc.irradiance, pre: n_l, div: 1.0 };
            shadow(Ray::segment(org, l, 0.0, tfar), term);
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
                        let term =
                            ShadowTerm { factor: f * es.radiance, pre: n_l * w, div: es.pdf };
                        shadow(Ray::segment(org, l, 0.0, f32::INFINITY), term);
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
                        let term = ShadowTerm { factor: f * le, pre: n_l * w, div: pdf };
                        shadow(Ray::segment(org, l, 0.0, dist * (1.0 - 1e-3)), term);
                    }
                }
            }
        }
    }

    /// Whether shadow rays must look at what they hit (cut-outs and blends pass
    /// light); false: any hit blocks, so an occlusion query answers.
    pub fn shadows_see_surfaces(&self) -> bool {
        self.has_alpha
    }

    /// A shadow ray `ray` (visibility `trans` so far) met `hit`: cut-outs pass, blends
    /// let `1 - alpha` through (into `trans`), everything else blocks.
    pub fn shadow_hit(&self, ray: &Ray, hit: Option<Hit>, trans: &mut f32) -> ShadowStep {
        let Some(hit) = hit else { return ShadowStep::Done(*trans) };
        let Some((mesh, m)) = material_of(self.scene, self.default_material, hit.inst_id) else {
            return ShadowStep::Done(0.0);
        };
        if m.alpha_mode == AlphaMode::Opaque {
            return ShadowStep::Done(0.0);
        }
        let Some(sp) = interpolate(&mesh, &hit) else { return ShadowStep::Done(0.0) };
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
        *trans *= 1.0 - cover;
        if *trans < 1e-3 {
            return ShadowStep::Done(0.0);
        }
        ShadowStep::Continue(past(ray, hit.t))
    }

    /// Step 2 at a vertex: a BSDF sample. Returns the bounce ray, or `None` when the
    /// path ends once its shadow rays are in.
    pub fn sample_bounce(&self, p: &mut PathState) -> Option<Ray> {
        p.bounce = None;
        let x = &p.x;
        let lobe = p.sampler.next_2d();
        let r = p.sampler.next_2d();
        let bs = x.brdf.sample(x.n, p.v, lobe.x, r)?;
        // Transmitted (below the shading normal): the geometric side must agree.
        let below = x.n.dot(bs.l) < 0.0;
        let g_l = x.ng.dot(bs.l);
        if g_l == 0.0 || (g_l < 0.0) != below {
            return None;
        }
        let beta = p.beta * bs.weight;
        if beta.max_element() <= 0.0 {
            return None;
        }
        p.blur = regularize::accumulate(p.blur, bs.pdf);
        let cone = p.cone.scatter(x.curvature, x.brdf.alpha);
        let side = if below { -x.ng } else { x.ng };
        let org = x.position + side * offset_scale(x.position);
        p.bounce = Some(Bounce { l: bs.l, pdf: bs.pdf, below, beta, cone, layers: 0 });
        Some(Ray::new(org, bs.l))
    }

    /// Step 3 at a vertex: the next-event estimate `direct` (the shadow terms summed in
    /// order) joins the sum with the throughput that reached the vertex; the BSDF
    /// sample's throughput takes over.
    pub fn add_direct(&self, p: &mut PathState, direct: Vec3) {
        p.sum += p.beta * direct;
        if let Some(b) = &p.bounce {
            p.beta = b.beta;
        }
    }

    /// Step 4: the bounce ray `ray` of the BSDF sample met `hit` (`None`: nothing).
    pub fn bounce_hit(&self, p: &mut PathState, ray: &Ray, hit: Option<Hit>) -> BounceStep {
        let Some(mut b) = p.bounce else { return BounceStep::Finished };
        b.layers += 1;
        p.bounce = Some(b);
        let mut next = None;
        if let Some(hit) = hit {
            let at = b.cone.travel(hit.t);
            match evaluate_hit(self.scene, self.default_material, self.textures, &hit, b.l, at) {
                Some(eh) if !eh.passes(|| p.sampler.next_1d()) => next = Some((hit, eh, at)),
                // Passed: trace on, up to MAX_LAYERS surfaces, then treat it as escaped.
                _ if (b.layers as usize) < MAX_LAYERS => {
                    return BounceStep::Continue(past(ray, hit.t))
                }
                _ => {}
            }
        }
        // The segment inside a volume is attenuated (Beer-Lambert) over its length.
        let inside = p.x.interior.filter(|i| i.contains(b.l));
        // MIS weight of a light this sample finds: next-event estimation covers only
        // the viewer's side, so a transmitted direction is found by this sample alone.
        let weight = |p_light: f32| if b.below { 1.0 } else { self.mis(b.pdf, p_light) };
        let Some((hit, eh, at)) = next else {
            if let Some(env) = self.env {
                if let Some(i) = inside {
                    p.beta *= i.transmittance(f32::INFINITY);
                }
                p.sum += p.beta * env.radiance(b.l) * weight(self.env_pdf(b.l));
            }
            return BounceStep::Finished;
        };
        if let Some(i) = inside {
            p.beta *= i.transmittance(hit.t);
        }
        let le = eh.emission(b.l);
        if le != Vec3::ZERO {
            let cos_l = eh.sp.ng.dot(-b.l).abs();
            let p_area = self.emitters.pdf_area(hit.inst_id, hit.prim_id);
            let p_light = if cos_l > 1e-6 { p_area * hit.t * hit.t / cos_l } else { 0.0 };
            p.sum += p.beta * le * weight(p_light);
        }
        let max_depth = match self.kind {
            IntegratorKind::Direct => 1,
            IntegratorKind::Path => self.max_depth.max(1),
        };
        // `direct` sees through transmissive surfaces: a transmission does not
        // count as its one bounce (up to MAX_DIRECT_TRANSMISSIONS of them).
        if b.below
            && self.kind == IntegratorKind::Direct
            && p.free_transmissions < MAX_DIRECT_TRANSMISSIONS
        {
            p.free_transmissions += 1;
        } else {
            p.depth += 1;
            if p.depth >= max_depth {
                return BounceStep::Finished;
            }
            if p.depth >= 3 {
                let q = p.beta.max_element().min(0.95);
                if p.sampler.next_1d() >= q {
                    return BounceStep::Finished;
                }
                p.beta /= q;
            }
        }
        if p.beta.max_element() <= 0.0 {
            return BounceStep::Finished;
        }
        let mut eh = eh;
        if self.regularize {
            regularize::widen(&mut eh.params, p.blur);
        }
        p.x = eh.shading_point(b.l, self.lambertian);
        p.v = -b.l;
        p.cone = at;
        p.bounce = None;
        BounceStep::Vertex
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
        furnace_run(material, lambertian, true)
    }

    /// [`furnace_with`], with path regularisation on or off.
    fn furnace_run(material: Material, lambertian: bool, regularize: bool) -> (f32, f32) {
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
            regularize,
            lambertian,
            batch: super::super::DEFAULT_PATH_BATCH,
        };
        // Every pixel's 64 paths queued, traced together, then averaged.
        let mut batch = super::super::PathBatch::default();
        let mut pixels = Vec::new();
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
                pixels.push(batch.len());
                for i in 0..64 {
                    s.start(i);
                    let sampler = Some(s);
                    batch.push(super::super::PathRequest { x, v: -dir, cone, sampler });
                }
            }
        }
        let c = batch.run(&tracer);
        let (mut sum, mut n, mut max) = (0.0f64, 0u32, 0.0f32);
        for &first in &pixels {
            let mut pixel = 0.0;
            for i in first..first + 64 {
                pixel += batch.result(i).dot(Vec3::splat(1.0 / 3.0));
            }
            pixel /= 64.0;
            max = max.max(pixel);
            sum += f64::from(pixel);
            n += 1;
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
            // The energy accounting above holds for the plain estimator; regularisation
            // widens the far wall's lobe to the first crossing's blur (at most alpha
            // 0.5), which loses a little more and must not gain either.
            let (mean, max) = furnace_run(material.clone(), false, false);
            let (reg, reg_max) = furnace_run(material, false, true);
            eprintln!(
                "transmissive furnace {name}: mean {mean}, max {max}, regularised {reg} / \
                 {reg_max} (rough metal {metal})"
            );
            assert!((lo..=1.01).contains(&mean), "{name}: {mean} (lower bound {lo})");
            assert!(max < max_px, "{name}: {max}");
            assert!((mean - 0.06..=1.01).contains(&reg), "{name}: regularised {reg}");
            assert!(reg_max < max_px, "{name}: regularised {reg_max}");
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
