//! Paths in bulk: a batch of paths advanced together, bounce by bounce, with their
//! shadow and bounce rays traced in 16-wide packets of sorted rays.
//!
//! A renderer queues [`PathRequest`]s (a tile's samples) and calls [`PathBatch::run`].
//! At most `capacity` paths are live at once; a finished path's slot takes the next
//! request. Each wave of the loop:
//! 1. every live path runs next-event estimation ([`Tracer::next_event`]) and samples
//!    its BSDF ([`Tracer::sample_bounce`]), queueing shadow rays and a bounce ray;
//! 2. the shadow rays are sorted and traced in packets ([`Accel::occluded_packets`],
//!    or closest-hit packets when cut-outs and blends must be looked at, whose
//!    continuations are queued and traced again until every one is resolved);
//! 3. each path sums its shadow terms in order ([`Tracer::add_direct`]);
//! 4. the bounce rays are sorted and traced in packets ([`Accel::intersect_packets`]);
//!    a ray passing a cut-out, blend or culled face is continued in the next round;
//!    each hit is shaded ([`Tracer::bounce_hit`]) into the path's next vertex.
//!
//! Sorting: rays are ordered by direction octant, then by the Morton code of their
//! origin quantized to 1024 cells per axis of the rays' bounding box, so a packet holds
//! rays that start close together and point the same way (the ordering of Pharr,
//! Jakob and Humphreys, PBRT 4th ed., section 15.3 "wavefront" queues, and of Embree's
//! ray streams). Nothing in a path's result depends on the batch: every path draws its
//! dimensions from its own `PixelSampler` in path order, and packet traversal
//! returns what single rays would. Requests of one sample that shade several layers
//! (blends) form a chain: the next starts with the sampler where the previous ended.

use super::path::{BounceStep, PathCounters, PathState, ShadowStep, ShadowTerm, MAX_LAYERS};
use super::{RayCone, ShadingPoint, Tracer};
use crate::accel::{Accel, MAX_PACKET};
use crate::ray::{Hit, Ray};
use crate::sampling::PixelSampler;
use glam::Vec3;

/// Default number of paths advanced together (`RenderSettings::path_batch`).
pub const DEFAULT_PATH_BATCH: usize = 256;

/// A path to trace: the light reflected by `x` towards unit `v`.
#[derive(Clone, Copy, Debug)]
pub struct PathRequest {
    /// The surface point.
    pub x: ShadingPoint,
    /// Unit direction towards the viewer.
    pub v: Vec3,
    /// The ray cone arriving at `x`.
    pub cone: RayCone,
    /// The path's sample sequence; `None`: continue the previous request's sequence
    /// where it ended (the next layer of the same sample).
    pub sampler: Option<PixelSampler>,
}

/// Rays waiting to be traced, each with the index of what asked for it.
#[derive(Default)]
struct RayQueue {
    rays: Vec<Ray>,
    owners: Vec<u32>,
    keys: Vec<u64>,
    /// The round being traced: sorted rays, their owners, and the answers.
    sorted: Vec<Ray>,
    sorted_owners: Vec<u32>,
    hits: Vec<Option<Hit>>,
    blocked: Vec<bool>,
}

/// Spreads the low 10 bits of `v` to every third bit (Morton code).
fn spread_bits(v: u32) -> u64 {
    let mut x = u64::from(v & 0x3ff);
    x = (x | (x << 16)) & 0x0300_00ff;
    x = (x | (x << 8)) & 0x0300_f00f;
    x = (x | (x << 4)) & 0x030c_30c3;
    (x | (x << 2)) & 0x0924_9249
}

/// The coherence key of `ray`: direction octant (3 bits) above the Morton code of its
/// origin in the box `lo..lo + 1/inv` (30 bits).
fn sort_key(ray: &Ray, lo: Vec3, inv: Vec3) -> u64 {
    let d = ray.dir;
    let octant = u64::from(d.x < 0.0) | u64::from(d.y < 0.0) << 1 | u64::from(d.z < 0.0) << 2;
    let cell = ((ray.org - lo) * inv * 1023.0).clamp(Vec3::ZERO, Vec3::splat(1023.0));
    let m = spread_bits(cell.x as u32)
        | spread_bits(cell.y as u32) << 1
        | spread_bits(cell.z as u32) << 2;
    octant << 30 | m
}

impl RayQueue {
    fn push(&mut self, ray: Ray, owner: usize) {
        self.rays.push(ray);
        self.owners.push(owner as u32);
    }

    fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// Moves the queued rays into the round, sorted for coherence.
    fn take_sorted(&mut self) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for r in &self.rays {
            lo = lo.min(r.org);
            hi = hi.max(r.org);
        }
        let ext = hi - lo;
        let inv = Vec3::select(ext.cmpgt(Vec3::ZERO), ext.recip(), Vec3::ZERO);
        self.keys.clear();
        self.keys.extend(
            self.rays.iter().enumerate().map(|(i, r)| sort_key(r, lo, inv) << 31 | i as u64),
        );
        self.keys.sort_unstable();
        self.sorted.clear();
        self.sorted_owners.clear();
        for &k in &self.keys {
            let i = (k & 0x7fff_ffff) as usize;
            self.sorted.push(self.rays[i]);
            self.sorted_owners.push(self.owners[i]);
        }
        self.rays.clear();
        self.owners.clear();
    }

    fn trace_closest(&mut self, accel: &dyn Accel) {
        self.hits.clear();
        self.hits.resize(self.sorted.len(), None);
        accel.intersect_packets(&self.sorted, &mut self.hits, MAX_PACKET);
    }

    fn trace_any(&mut self, accel: &dyn Accel) {
        self.blocked.clear();
        self.blocked.resize(self.sorted.len(), false);
        accel.occluded_packets(&self.sorted, &mut self.blocked, MAX_PACKET);
    }
}

/// A shadow ray's term and what its visibility is so far.
#[derive(Clone, Copy)]
struct ShadowEntry {
    term: ShadowTerm,
    vis: f32,
    /// Light passed by the blends met so far.
    trans: f32,
    layers: u32,
}

/// A live path: which request it answers and its shadow terms of this wave.
struct Slot {
    request: usize,
    path: PathState,
    terms: (usize, usize),
    alive: bool,
}

/// Queued paths and the buffers that trace them, reused from batch to batch (one per
/// render worker: nothing is allocated per pixel or per bounce once they have grown).
#[derive(Default)]
pub struct PathBatch {
    requests: Vec<PathRequest>,
    results: Vec<Vec3>,
    slots: Vec<Slot>,
    entries: Vec<ShadowEntry>,
    shadow: RayQueue,
    bounce: RayQueue,
}

impl PathBatch {
    /// Forgets all requests and results (keeps the buffers).
    pub fn clear(&mut self) {
        self.requests.clear();
        self.results.clear();
    }

    /// Queues a path; returns its index for [`Self::result`]. The first request must
    /// carry a sampler.
    pub fn push(&mut self, request: PathRequest) -> usize {
        self.requests.push(request);
        self.requests.len() - 1
    }

    /// Requests queued.
    pub fn len(&self) -> usize {
        self.requests.len()
    }

    /// Whether no request is queued.
    pub fn is_empty(&self) -> bool {
        self.requests.is_empty()
    }

    /// The light path `i` found (zero before [`Self::run`]).
    pub fn result(&self, i: usize) -> Vec3 {
        self.results.get(i).copied().unwrap_or(Vec3::ZERO)
    }

    /// Starts the next unchained request in a new slot, if any is left.
    fn start(&mut self, tracer: &Tracer<'_>, cursor: &mut usize) -> bool {
        while let Some(r) = self.requests.get(*cursor) {
            *cursor += 1;
            if let Some(s) = r.sampler {
                let path = tracer.start(r.x, r.v, r.cone, s);
                self.slots.push(Slot { request: *cursor - 1, path, terms: (0, 0), alive: true });
                return true;
            }
        }
        false
    }

    /// Traces every queued path, at most `tracer.batch` at a time; returns the rays.
    pub fn run(&mut self, tracer: &Tracer<'_>) -> PathCounters {
        let capacity = tracer.batch.max(1);
        let mut c = PathCounters::default();
        self.results.clear();
        self.results.resize(self.requests.len(), Vec3::ZERO);
        self.slots.clear();
        let mut cursor = 0;
        loop {
            while self.slots.len() < capacity && self.start(tracer, &mut cursor) {}
            if self.slots.is_empty() {
                break;
            }
            self.next_events(tracer, &mut c);
            self.trace_shadows(tracer, &mut c);
            for slot in &mut self.slots {
                let mut direct = Vec3::ZERO;
                for e in &self.entries[slot.terms.0..slot.terms.1] {
                    direct += e.term.value(e.vis);
                }
                tracer.add_direct(&mut slot.path, direct);
            }
            self.trace_bounces(tracer, &mut c);
            self.retire(tracer);
        }
        c
    }

    /// Step 1 for every live path: shadow rays and bounce rays queued.
    fn next_events(&mut self, tracer: &Tracer<'_>, c: &mut PathCounters) {
        self.entries.clear();
        for (i, slot) in self.slots.iter_mut().enumerate() {
            let first = self.entries.len();
            let (entries, shadow) = (&mut self.entries, &mut self.shadow);
            tracer.next_event(&mut slot.path, |ray, term| {
                if tracer.shadows {
                    shadow.push(ray, entries.len());
                    c.shadow_rays += 1;
                }
                entries.push(ShadowEntry { term, vis: 1.0, trans: 1.0, layers: 0 });
            });
            slot.terms = (first, self.entries.len());
            slot.alive = match tracer.sample_bounce(&mut slot.path) {
                Some(ray) => {
                    self.bounce.push(ray, i);
                    true
                }
                None => false,
            };
        }
    }

    /// Step 2: every queued shadow ray resolved, continuations included.
    fn trace_shadows(&mut self, tracer: &Tracer<'_>, c: &mut PathCounters) {
        while !self.shadow.is_empty() {
            let q = &mut self.shadow;
            q.take_sorted();
            if !tracer.shadows_see_surfaces() {
                q.trace_any(tracer.accel);
                for (&o, &b) in q.sorted_owners.iter().zip(&q.blocked) {
                    self.entries[o as usize].vis = if b { 0.0 } else { 1.0 };
                }
                continue;
            }
            q.trace_closest(tracer.accel);
            for k in 0..q.sorted.len() {
                let e = &mut self.entries[q.sorted_owners[k] as usize];
                match tracer.shadow_hit(&q.sorted[k], q.hits[k], &mut e.trans) {
                    ShadowStep::Done(v) => e.vis = v,
                    ShadowStep::Continue(ray) => {
                        c.shadow_rays += 1;
                        e.layers += 1;
                        if e.layers as usize >= MAX_LAYERS {
                            e.vis = 0.0;
                        } else {
                            q.rays.push(ray);
                            q.owners.push(q.sorted_owners[k]);
                        }
                    }
                }
            }
        }
    }

    /// Step 4: every bounce ray traced to the surface it stops at.
    fn trace_bounces(&mut self, tracer: &Tracer<'_>, c: &mut PathCounters) {
        while !self.bounce.is_empty() {
            let q = &mut self.bounce;
            q.take_sorted();
            q.trace_closest(tracer.accel);
            c.bounce_rays += q.sorted.len() as u64;
            for k in 0..q.sorted.len() {
                let slot = &mut self.slots[q.sorted_owners[k] as usize];
                match tracer.bounce_hit(&mut slot.path, &q.sorted[k], q.hits[k]) {
                    BounceStep::Continue(ray) => {
                        q.rays.push(ray);
                        q.owners.push(q.sorted_owners[k]);
                    }
                    BounceStep::Vertex => {}
                    BounceStep::Finished => slot.alive = false,
                }
            }
        }
    }

    /// Finished paths hand in their result; a chained request takes over the slot with
    /// the sampler where its predecessor left it, others free it.
    fn retire(&mut self, tracer: &Tracer<'_>) {
        let mut i = 0;
        while i < self.slots.len() {
            let slot = &mut self.slots[i];
            if slot.alive {
                i += 1;
                continue;
            }
            self.results[slot.request] = slot.path.sum;
            let next = slot.request + 1;
            match self.requests.get(next) {
                Some(r) if r.sampler.is_none() => {
                    slot.path = tracer.start(r.x, r.v, r.cone, slot.path.sampler);
                    slot.request = next;
                    slot.alive = true;
                    i += 1;
                }
                _ => {
                    self.slots.swap_remove(i);
                }
            }
        }
    }
}
