//! Adaptive antialiasing: edge pixels found from their own bundle and subdivided
//! (Whitted, "An Improved Illumination Model for Shaded Display", CACM 1980: adaptive
//! subdivision of the pixel where its corner samples disagree).
//!
//! **Detection.** A pixel (or sub-pixel) is an edge when the five rays of its bundle
//! disagree (`disagree`): some hit and some miss (silhouette), they hit different
//! meshes or materials (object and material boundaries), a corner's depth is off the
//! centre's tangent plane by more than [`DEPTH_JUMP`] (occlusion boundaries within one
//! mesh), interpolated normals turn by more than [`NORMAL_ANGLE_DEG`] between triangles
//! that share no vertex (creases: hard edges split their vertices), a
//! corner lands on another UV chart ([`crate::footprint::validity`], seams), or the
//! corners' shadow rays disagree about which lights they see (shadow edges, tested for
//! whole pixels only: the resolve does not split a quarter pixel by light; these
//! shadow rays start at corners only, which are never shaded, so no shadow ray is
//! traced twice). The test uses nothing but the cell's own rays, so whether a pixel is
//! refined cannot depend on tiles, crops or threads.
//!
//! **Subdivision.** An edge cell is split 2x2. Its corners and centre are already
//! traced; the new rays are the 4 edge midpoints and the 4 sub-cell centres. Sub-cells
//! that still disagree are split again, down to `depth` levels (default 2: up to 4x4
//! sub-pixels). Every point lives on one lattice of `2^(depth+1)` points per pixel side
//! (raster positions `k / 2^(depth+1)`, exact in f32), indexed per tile, so a ray on an
//! edge shared by two refined neighbours is traced once; [`Camera::ray`] is a pure
//! function of the raster position, so the same point gives the bit-identical ray in
//! every tile. New rays are gathered level by level over the whole tile and traced in
//! 16-ray packets of neighbouring points.
//!
//! **Points resolved without tracing.** A new point whose surrounding known points
//! (an edge midpoint: the edge's ends; a sub-cell centre: the sub-cell's corners) all
//! hit one triangle lies inside that triangle's image, which is convex, so it is
//! intersected with that triangle instead of traced (`Refiner::resolve_within`). When a
//! pixel's five rays see one continuous surface (all hit one material of one instance
//! with no depth jump: a crease, a UV seam or a shadow edge), a point strictly inside
//! the pixel (on no pixel border) is also intersected with the triangles the pixel's own
//! points hit (`Refiner::resolve_inside`, watertight test, [`crate::accel::triangle`]);
//! only points that hit none of them are traced. Either way a point's value is a
//! function of points every tiling has (the surrounding points; the pixel's own
//! points, for a point only that pixel asks for), so crops stay bit-identical. The cost
//! is an occluder that none of those rays met (on DamagedHelmet 0.3% of the points
//! resolved inside continuous pixels, in panel bevels a little in front of the triangle
//! found; docs/antialiasing.md). Points on pixel borders between different triangles
//! are traced: resolving them against their edge's two triangles missed a nearer
//! triangle for 2.2% of them and raised the error to 16 spp's.
//!
//! **Resolve.** Coverage comes from the lattice, shading from few samples: each leaf
//! gives its area to its centre (leaves of the finest level that still disagree share
//! it with their corners, a quincunx), and the weighted points of each quarter pixel
//! are grouped by the surface they see. Each group is shaded once, with a bundle of the
//! group's area, so its footprint, SAT filtering and specular antialiasing are those of
//! the area it stands for, and weighted by that area (`Refiner::shade_pixel`). Alpha,
//! i.e. coverage, follows.
//!
//! **Limitation.** An object that none of a pixel's five rays hits (thinner than the
//! gap between the centre and the corners) is not seen: detection is in image space.
//! Genetti, Gordon and Williams ("Adaptive supersampling in object space using pyramidal
//! rays", Computer Graphics Forum 1998) test the pyramid between the rays against the
//! objects instead; that needs a beam query the backends do not have. A test documents
//! the limitation (`tests/antialias.rs`).

use super::pending::{PendingSample, PendingSamples};
use super::profile::{self, StageTimes};
use super::shade::{ShadeContext, ShadeCounters};
use super::surface::{center_surface, edge_point, EdgePoint};
use crate::accel::triangle::{intersect_watertight, WatertightRay};
use crate::accel::MAX_PACKET;
use crate::camera::{Camera, RayBundle};
use crate::footprint::validity::corner_is_valid;
use crate::footprint::{CenterSurface, SurfaceSample, UvMap};
use crate::raster::PixelRect;
use crate::ray::{Hit, Ray};
use glam::{Vec2, Vec3};

/// Largest accepted subdivision depth (16x16 sub-pixels; beyond it one pixel would
/// cost more than a supersampled reference).
pub const MAX_AA_DEPTH: u32 = 4;

/// Relative depth jump that makes an edge: a corner hit farther than this fraction of
/// its depth from where the centre's tangent plane predicts it. Curved surfaces depart
/// from the plane only to second order within one pixel (far below 1% at any sensible
/// resolution), while an occlusion boundary inside one mesh jumps by the gap between
/// the parts, typically tens of percent; 2% sits well between.
pub const DEPTH_JUMP: f32 = 0.02;

/// Angle between the centre's and a corner's interpolated normals that makes a crease
/// (when their triangles share no vertex, see the module docs): smooth tessellated
/// surfaces turn by a degree or two across a pixel, modelled creases (split vertex
/// normals) by tens of degrees.
pub const NORMAL_ANGLE_DEG: f32 = 20.0;

/// `cos(NORMAL_ANGLE_DEG)`.
const NORMAL_COS: f32 = 0.939_692_6;

/// Whether two points of one mesh, with interpolated normals `n0`, `n1` on triangles of
/// vertex indices `t0`, `t1`, lie across a crease: the normals turn by more than
/// [`NORMAL_ANGLE_DEG`] and the triangles share no vertex (split vertices are how
/// meshes model hard edges; shared vertices share their normal).
pub(crate) fn is_crease(n0: glam::Vec3, t0: &[u32; 3], n1: glam::Vec3, t1: &[u32; 3]) -> bool {
    n0.dot(n1) < NORMAL_COS && !t1.iter().any(|v| t0.contains(v))
}

/// Why a cell's rays disagree: the first detection criterion that fired (they
/// are tested in this order, cheapest first).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeReason {
    /// Some rays hit and some miss.
    Silhouette = 0,
    /// Rays hit different meshes or materials.
    Object = 1,
    /// A corner's depth is off the centre's tangent plane by more than [`DEPTH_JUMP`].
    Occlusion = 2,
    /// Interpolated normals turn by more than [`NORMAL_ANGLE_DEG`] between triangles
    /// that share no vertex.
    Crease = 3,
    /// A corner lies on another UV chart.
    Seam = 4,
    /// The corners' shadow rays see different lights.
    Shadow = 5,
}

impl EdgeReason {
    /// Every reason, in [`EdgeReason`] discriminant order.
    pub const ALL: [EdgeReason; 6] = [
        EdgeReason::Silhouette,
        EdgeReason::Object,
        EdgeReason::Occlusion,
        EdgeReason::Crease,
        EdgeReason::Seam,
        EdgeReason::Shadow,
    ];

    /// Lower-case name, for summaries.
    pub fn name(self) -> &'static str {
        match self {
            EdgeReason::Silhouette => "silhouette",
            EdgeReason::Object => "object",
            EdgeReason::Occlusion => "occlusion",
            EdgeReason::Crease => "crease",
            EdgeReason::Seam => "seam",
            EdgeReason::Shadow => "shadow",
        }
    }
}

/// Whether and how deep pixels are refined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AaMode {
    /// Edge pixels are split 2x2, up to the given depth (0: nothing is refined).
    Adaptive {
        /// Subdivision levels (at most [`MAX_AA_DEPTH`]).
        depth: u32,
    },
    /// One bundle per pixel: bit-identical to the renderer without refinement.
    Off,
}

impl Default for AaMode {
    fn default() -> Self {
        AaMode::Adaptive { depth: 2 }
    }
}

/// What detection knows about a traced point.
#[derive(Clone, Copy)]
struct Point {
    ray: Ray,
    hit: Option<Hit>,
    /// What the tests read of the hit's interpolated surface (`None` on a miss or a
    /// hit the scene cannot describe).
    surface: Option<EdgeSurface>,
    /// Vertex indices of the hit triangle (to tell smoothly shaded neighbours, which
    /// share vertices, from creases, where vertices are split).
    triangle: [u32; 3],
    /// Lights reaching the hit ([`ShadeContext::light_mask`]), computed when first
    /// needed.
    lights: Option<u32>,
}

/// What the edge tests read of a hit's interpolated surface: its material, ids,
/// position, normals and first UV set with its tangents ([`super::surface::edge_point`]
/// interpolates only these). Half the size of a `SurfacePoint`, which matters because a
/// refined tile's lattice holds up to 81 points per pixel (a 16x16 tile of edges at
/// depth 2: ~5 MB instead of ~7).
#[derive(Clone, Copy)]
struct EdgeSurface {
    material: u32,
    geom_id: u32,
    inst_id: u32,
    prim_id: u32,
    position: glam::Vec3,
    ng: glam::Vec3,
    n: glam::Vec3,
    uv: Option<Vec2>,
    dpduv: Option<(glam::Vec3, glam::Vec3)>,
}

impl EdgeSurface {
    fn new(material: u32, hit: &Hit, e: &EdgePoint) -> Self {
        Self {
            material,
            geom_id: hit.geom_id,
            inst_id: hit.inst_id,
            prim_id: hit.prim_id,
            position: e.position,
            ng: e.ng,
            n: e.n,
            uv: e.uv,
            dpduv: e.dpduv,
        }
    }

    /// The surface as a footprint centre ([`super::surface::SurfacePoint::center_surface`] of UV set 0).
    fn center(&self) -> Option<CenterSurface> {
        center_surface(self.inst_id, self.prim_id, self.position, self.ng, self.uv, self.dpduv)
    }
}

/// A square cell of the lattice: tile-local lattice coordinates of its top-left corner
/// and its side in lattice steps; `pixel` is the tile-local pixel index it belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Cell {
    pixel: u32,
    x: u32,
    y: u32,
    size: u32,
}

impl Cell {
    /// Centre, then corners in [`crate::camera::BUNDLE_OFFSETS`] order.
    fn points(&self) -> [(u32, u32); 5] {
        let (x, y, s, h) = (self.x, self.y, self.size, self.size / 2);
        [(x + h, y + h), (x, y), (x + s, y), (x + s, y + s), (x, y + s)]
    }

    /// The points a split adds: edge midpoints, then the sub-cells' centres.
    fn split_points(&self) -> [(u32, u32); 8] {
        let (x, y, s) = (self.x, self.y, self.size);
        let (h, q) = (s / 2, s / 4);
        [
            (x + h, y),
            (x + s, y + h),
            (x + h, y + s),
            (x, y + h),
            (x + q, y + q),
            (x + 3 * q, y + q),
            (x + 3 * q, y + 3 * q),
            (x + q, y + 3 * q),
        ]
    }

    /// The ends of the edge each of the first four [`Cell::split_points`] (the edge
    /// midpoints) halves.
    fn edge_ends(&self) -> [[(u32, u32); 2]; 4] {
        let (x, y, s) = (self.x, self.y, self.size);
        [
            [(x, y), (x + s, y)],
            [(x + s, y), (x + s, y + s)],
            [(x, y + s), (x + s, y + s)],
            [(x, y), (x, y + s)],
        ]
    }

    /// The new points of a split that `pass` adds, each with the points around it that
    /// are known by then: an edge midpoint with the edge's ends (the last repeated), a
    /// sub-cell centre with the sub-cell's corners.
    fn pass_points(&self, pass: SplitPass) -> [(LatticePoint, [LatticePoint; 4]); 4] {
        let p = self.split_points();
        match pass {
            SplitPass::Midpoints => {
                let e = self.edge_ends();
                std::array::from_fn(|k| (p[k], [e[k][0], e[k][1], e[k][1], e[k][1]]))
            }
            SplitPass::Centres => {
                let c = self.children();
                std::array::from_fn(|k| {
                    let q = c[k].points();
                    (p[4 + k], [q[1], q[2], q[3], q[4]])
                })
            }
        }
    }

    fn children(&self) -> [Cell; 4] {
        let h = self.size / 2;
        let c = |x, y| Cell { pixel: self.pixel, x, y, size: h };
        [c(self.x, self.y), c(self.x + h, self.y), c(self.x + h, self.y + h), c(self.x, self.y + h)]
    }
}

const ABSENT: u32 = u32::MAX;

/// Tile-local lattice coordinates of a point.
type LatticePoint = (u32, u32);

/// The two passes of a split: its edge midpoints, then its sub-cells' centres (whose
/// cells' corners include the midpoints).
#[derive(Clone, Copy)]
enum SplitPass {
    Midpoints,
    Centres,
}

/// Most distinct triangles a refined pixel keeps for resolving its interior lattice
/// points ([`Refiner::resolve_inside`]); a pixel seldom sees more than three.
const MAX_CANDIDATES: usize = 8;

/// A triangle a refined pixel's own rays hit, in world space, with the ids its hits
/// carry.
#[derive(Clone, Copy)]
struct Candidate {
    geom_id: u32,
    inst_id: u32,
    prim_id: u32,
    p: [Vec3; 3],
}

impl Candidate {
    const EMPTY: Self = Self { geom_id: 0, inst_id: 0, prim_id: 0, p: [Vec3::ZERO; 3] };
}

/// The triangles of one refined pixel (the first [`MAX_CANDIDATES`] distinct ones, in
/// the order its points were traced: a function of the pixel alone).
#[derive(Clone, Copy)]
struct Candidates {
    n: usize,
    c: [Candidate; MAX_CANDIDATES],
}

impl Candidates {
    const EMPTY: Self = Self { n: 0, c: [Candidate::EMPTY; MAX_CANDIDATES] };

    /// Whether the set takes triangle `prim_id` of instance `inst_id` (not there yet,
    /// and room for it).
    fn wants(&self, inst_id: u32, prim_id: u32) -> bool {
        self.n < MAX_CANDIDATES
            && !self.c[..self.n].iter().any(|k| (k.inst_id, k.prim_id) == (inst_id, prim_id))
    }

    fn push(&mut self, c: Candidate) {
        if self.wants(c.inst_id, c.prim_id) {
            self.c[self.n] = c;
            self.n += 1;
        }
    }

    /// The closest hit of `ray` on these triangles (ties: the first), with the hit's
    /// ids and Embree-convention barycentrics and normal.
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let w = WatertightRay::new(ray.dir);
        let mut best: Option<Hit> = None;
        for c in &self.c[..self.n] {
            let tfar = best.map_or(ray.tfar, |h| h.t);
            let [p0, p1, p2] = c.p;
            if let Some(th) = intersect_watertight(ray.org, &w, p0, p1, p2, ray.tnear, tfar) {
                best = Some(Hit {
                    t: th.t,
                    geom_id: c.geom_id,
                    inst_id: c.inst_id,
                    prim_id: c.prim_id,
                    u: th.u,
                    v: th.v,
                    ng: (p1 - p0).cross(p2 - p0),
                });
            }
        }
        best
    }
}

/// The refinement state of one tile.
pub struct Refiner<'c, 'a> {
    ctx: &'c ShadeContext<'a>,
    camera: &'c Camera,
    rect: PixelRect,
    /// Lattice steps per pixel side, `2^(depth+1)`.
    scale: u32,
    /// Lattice points per row, `width * scale + 1`.
    stride: u32,
    /// The lattice index and points, kept by the worker from tile to tile.
    buffers: RefineBuffers,
    rays_traced: u64,
    /// Lattice points intersected with known triangles instead of traced.
    rays_resolved: u64,
    /// Samples shaded for refined pixels (one per surface group).
    shades: u64,
    /// Shadow rays of the shadow-edge test (not of shading).
    probes: ShadeCounters,
    /// The render's `--seed`, mixed into every leaf's sample sequence.
    seed: u64,
}

/// A refiner's lattice (the index of every point of the tile's finest lattice, and the
/// points traced so far), handed from tile to tile by a worker so that a tile allocates
/// nothing for it once the buffers have grown (a fresh `Vec` per tile grew by doubling:
/// ~6 MB a worker of freed blocks on a scene with many edges).
#[derive(Default)]
pub struct RefineBuffers {
    index: Vec<u32>,
    /// `index`'s row length and row count, and the entries set (reset for the next tile
    /// of the same shape instead of clearing all of it: a 16x16 tile's index has 16,641
    /// entries, of which an unrefined tile sets 545).
    shape: (usize, usize),
    slots: Vec<u32>,
    points: Vec<Point>,
    /// A refined pixel's weighted lattice points and its surface groups
    /// ([`Refiner::shade_pixel`]), kept to avoid allocating per pixel.
    weighted: Vec<WeightedPoint>,
    groups: Vec<SurfaceGroup>,
}

/// A lattice point's share of a refined pixel ([`Refiner::shade_pixel`]).
#[derive(Clone, Copy)]
struct WeightedPoint {
    /// Index into [`RefineBuffers::points`].
    point: usize,
    /// Tile-local lattice position.
    at: (u32, u32),
    /// Share of the pixel's area.
    weight: f32,
    /// Quarter of the pixel its leaf lies in (0..4, row-major).
    quarter: u32,
    /// Index of its [`SurfaceGroup`].
    group: usize,
}

/// The points of one quarter of a refined pixel that see one surface.
#[derive(Clone, Copy)]
struct SurfaceGroup {
    /// The first point that joined (what later points are compared with).
    first: usize,
    /// The first point's UV map ([`centre_map`]).
    map: Option<(CenterSurface, UvMap)>,
    quarter: u32,
    /// Total weight (area) and weighted sum of lattice positions.
    weight: f32,
    sum: Vec2,
}

impl<'c, 'a> Refiner<'c, 'a> {
    /// A refiner for tile `rect`, refining to `depth` levels (clamped to
    /// [`MAX_AA_DEPTH`]); `seed` is the render's sample seed; `buffers` are reused
    /// (cleared here; [`Refiner::into_buffers`] gives them back).
    pub fn new(
        ctx: &'c ShadeContext<'a>,
        camera: &'c Camera,
        rect: PixelRect,
        depth: u32,
        seed: u64,
        mut buffers: RefineBuffers,
    ) -> Self {
        let scale = 2u32 << depth.min(MAX_AA_DEPTH);
        let stride = rect.width() * scale + 1;
        let rows = rect.height() * scale + 1;
        let shape = (stride as usize, rows as usize);
        if buffers.shape == shape {
            for &i in &buffers.slots {
                buffers.index[i as usize] = ABSENT;
            }
        } else {
            buffers.index.clear();
            buffers.index.resize(shape.0 * shape.1, ABSENT);
            buffers.shape = shape;
        }
        buffers.slots.clear();
        buffers.points.clear();
        Self {
            ctx,
            camera,
            rect,
            scale,
            stride,
            buffers,
            rays_traced: 0,
            rays_resolved: 0,
            shades: 0,
            probes: ShadeCounters::default(),
            seed,
        }
    }

    /// The lattice buffers, for the next tile's refiner.
    pub fn into_buffers(self) -> RefineBuffers {
        self.buffers
    }

    /// Camera rays traced for refinement so far (each lattice point at most once).
    pub fn rays_traced(&self) -> u64 {
        self.rays_traced
    }

    /// Lattice points intersected with the triangles of the points around them or of
    /// their pixel instead of traced (`Refiner::resolve_within`,
    /// `Refiner::resolve_inside`).
    pub fn rays_resolved(&self) -> u64 {
        self.rays_resolved
    }

    /// Samples shaded for refined pixels so far (leaves and quincunx corners).
    pub fn shades(&self) -> u64 {
        self.shades
    }

    /// Shadow rays traced by the shadow-edge test so far (from corners, once each).
    pub fn probe_shadow_rays(&self) -> u64 {
        self.probes.shadow_rays
    }

    fn point_index(&self, (x, y): (u32, u32)) -> usize {
        (y * self.stride + x) as usize
    }

    fn describe(&self, ray: Ray, hit: Option<Hit>) -> Point {
        let mut triangle = [u32::MAX; 3];
        let surface = hit.and_then(|h| {
            let (mesh, _) = self.ctx.mesh_material(&h)?;
            triangle = mesh.indices.get(h.prim_id as usize).copied()?;
            // A material index past u32 (no real file) leaves the hit undescribed.
            let material = u32::try_from(mesh.material).ok()?;
            edge_point(&mesh, &h).map(|e| EdgeSurface::new(material, &h, &e))
        });
        Point { ray, hit, surface, triangle, lights: None }
    }

    /// Stores `p` as the point of index slot `i`.
    fn push_point(&mut self, i: usize, p: Point) {
        self.buffers.index[i] = self.buffers.points.len() as u32;
        self.buffers.slots.push(i as u32);
        self.buffers.points.push(p);
    }

    /// Stores the hit a lattice point was resolved to without tracing, at slot `i`.
    fn store_resolved(&mut self, i: usize, ray: Ray, hit: Hit) {
        let p = self.describe(ray, Some(hit));
        self.push_point(i, p);
        self.rays_resolved += 1;
    }

    fn insert(&mut self, at: (u32, u32), ray: Ray, hit: Option<Hit>) {
        let i = self.point_index(at);
        if self.buffers.index[i] == ABSENT {
            let p = self.describe(ray, hit);
            self.push_point(i, p);
        }
    }

    fn pixel_cell(&self, x: u32, y: u32) -> Cell {
        let (i, j) = (x - self.rect.x0, y - self.rect.y0);
        Cell {
            pixel: j * self.rect.width() + i,
            x: i * self.scale,
            y: j * self.scale,
            size: self.scale,
        }
    }

    /// Records pixel `(x, y)`'s already traced bundle.
    pub fn seed(&mut self, x: u32, y: u32, rays: &RayBundle, hits: &[Option<Hit>; 5]) {
        let cell = self.pixel_cell(x, y);
        for (k, at) in cell.points().into_iter().enumerate() {
            self.insert(at, rays[k], hits[k]);
        }
    }

    /// Why seeded pixel `(x, y)` is an edge pixel (`None`: it is not).
    pub fn edge_reason(&mut self, x: u32, y: u32) -> Option<EdgeReason> {
        let cell = self.pixel_cell(x, y);
        self.cell_disagrees(&cell)
    }

    fn cell_disagrees(&mut self, cell: &Cell) -> Option<EdgeReason> {
        let idx = cell.points().map(|p| self.buffers.index[self.point_index(p)] as usize);
        if let Some(reason) = disagree(idx.map(|i| &self.buffers.points[i])) {
            return Some(reason);
        }
        // Shadow edges: only when every corner saw the same lit surface, and only for
        // whole pixels. The resolve shades one sample per surface and quarter pixel
        // without comparing light masks (`Refiner::shade_pixel`), so splitting a quarter
        // again for a shadow edge adds rays but nothing the resolve uses (measured: the
        // error fell slightly on every scene without it, docs/antialiasing.md).
        if cell.size < self.scale
            || self.buffers.points[idx[0]].hit.is_none()
            || self.ctx.lighting.lights.is_empty()
            || !self.ctx.shadows
        {
            return None;
        }
        let mut first = None;
        for &i in &idx[1..] {
            let p = &self.buffers.points[i];
            let Some(hit) = p.hit else { continue };
            let mask = match p.lights {
                Some(m) => m,
                None => {
                    let m = self.ctx.light_mask(&p.ray, &hit, &mut self.probes);
                    self.buffers.points[i].lights = Some(m);
                    m
                }
            };
            if *first.get_or_insert(mask) != mask {
                return Some(EdgeReason::Shadow);
            }
        }
        None
    }

    /// Traces the not yet traced lattice points among `wanted`, in 16-ray packets, and
    /// describes them (the rays timed as tracing, the rest as detection in `times`).
    fn trace(&mut self, wanted: &[(u32, u32)], times: &mut StageTimes) {
        let clock = profile::start(self.ctx.profile);
        let mut fresh = Vec::new();
        for &p in wanted {
            let i = self.point_index(p);
            if self.buffers.index[i] == ABSENT {
                // Reserve the slot so a point wanted twice is traced once.
                self.buffers.index[i] = ABSENT - 1;
                fresh.push(p);
            }
        }
        let rays: Vec<Ray> =
            fresh.iter().map(|&(x, y)| self.camera.ray(self.raster(x, y))).collect();
        let mut hits = vec![None; rays.len()];
        self.ctx.accel.intersect_packets(&rays, &mut hits, MAX_PACKET);
        self.rays_traced += rays.len() as u64;
        let clock = profile::lap(clock, &mut times.trace_ns);
        for (k, &at) in fresh.iter().enumerate() {
            let i = self.point_index(at);
            let p = self.describe(rays[k], hits[k]);
            self.push_point(i, p);
        }
        profile::lap(clock, &mut times.detect_ns);
    }

    /// Refines the edge pixels `pixels` (seeded, absolute coordinates): appends each
    /// one's shaded sub-pixels to `samples` (their paths queued in `pending`) and
    /// returns, in the order given, where they start, how many there are and how many
    /// sub-pixel cells they come from. Appending to the tile's own sample buffer (not a
    /// `Vec` per pixel) keeps refinement free of allocations once the worker's buffers
    /// have grown.
    pub fn refine(
        &mut self,
        pixels: &[(u32, u32)],
        counters: &mut ShadeCounters,
        pending: &mut PendingSamples,
        samples: &mut Vec<(PendingSample, f32)>,
    ) -> Vec<(usize, usize, u32)> {
        let mut split: Vec<Cell> = pixels.iter().map(|&(x, y)| self.pixel_cell(x, y)).collect();
        let mut leaves: Vec<Vec<Cell>> = vec![Vec::new(); split.len()];
        let mut owner: Vec<usize> = (0..split.len()).collect();
        // Pixels whose five rays see one continuous surface (a crease, seam or shadow
        // edge, no silhouette or depth jump) resolve their interior points against
        // the triangles their own rays hit.
        let mut cands: Vec<Option<Candidates>> = split
            .iter()
            .map(|cell| {
                self.continuous(cell).then(|| {
                    let mut c = Candidates::EMPTY;
                    for at in cell.points() {
                        self.add_candidate(&mut c, at);
                    }
                    c
                })
            })
            .collect();
        while !split.is_empty() {
            for pass in [SplitPass::Midpoints, SplitPass::Centres] {
                let clock = profile::start(self.ctx.profile);
                let mut traced = Vec::new();
                let mut inside = Vec::new();
                for (cell, &o) in split.iter().zip(&owner) {
                    for (at, around) in cell.pass_points(pass) {
                        if self.resolve_within(at, &around) {
                            continue;
                        }
                        if cands[o].is_some() && self.is_inside_pixel(at) {
                            inside.push((at, o));
                        } else {
                            traced.push(at);
                        }
                    }
                }
                profile::lap(clock, &mut counters.times.detect_ns);
                self.trace(&traced, &mut counters.times);
                let clock = profile::start(self.ctx.profile);
                // This pass's points on a pixel's border join its triangles.
                for (cell, &o) in split.iter().zip(&owner) {
                    if let Some(c) = cands[o].as_mut() {
                        for (at, _) in cell.pass_points(pass) {
                            if !self.is_inside_pixel(at) {
                                self.add_candidate(c, at);
                            }
                        }
                    }
                }
                let missed = self.resolve_inside(&inside, &cands);
                profile::lap(clock, &mut counters.times.detect_ns);
                let missed_points: Vec<(u32, u32)> = missed.iter().map(|&(at, _)| at).collect();
                self.trace(&missed_points, &mut counters.times);
                for &(at, o) in &missed {
                    if let Some(c) = cands[o].as_mut() {
                        self.add_candidate(c, at);
                    }
                }
            }
            let clock = profile::start(self.ctx.profile);
            let mut next = Vec::new();
            let mut next_owner = Vec::new();
            for (cell, &o) in split.iter().zip(&owner) {
                for child in cell.children() {
                    // A cell of side 2 has its centre on the finest lattice step and
                    // cannot be split again: it is a leaf at the maximum depth.
                    if child.size >= 4 && self.cell_disagrees(&child).is_some() {
                        next.push(child);
                        next_owner.push(o);
                    } else {
                        leaves[o].push(child);
                    }
                }
            }
            split = next;
            owner = next_owner;
            profile::lap(clock, &mut counters.times.detect_ns);
        }
        leaves
            .iter()
            .map(|cells| {
                let first = samples.len();
                self.shade_pixel(cells, samples, counters, pending);
                (first, samples.len() - first, cells.len() as u32)
            })
            .collect()
    }

    /// Whether tile-local lattice point `at` lies strictly inside a pixel (on no
    /// pixel's border), so that only that pixel can ask for it.
    fn is_inside_pixel(&self, (x, y): (u32, u32)) -> bool {
        x % self.scale != 0 && y % self.scale != 0
    }

    /// Whether a cell's five points see one continuous surface: all hit, one
    /// material and instance, no depth jump off the centre's tangent plane (creases,
    /// seams and shadow edges remain).
    fn continuous(&self, cell: &Cell) -> bool {
        let pts = cell
            .points()
            .map(|p| &self.buffers.points[self.buffers.index[self.point_index(p)] as usize]);
        let c = pts[0];
        if c.surface.is_none() {
            return false;
        }
        let map = centre_map(c);
        pts[1..].iter().all(|p| {
            matches!(
                pair_disagrees(c, map.as_ref(), p),
                None | Some(EdgeReason::Crease) | Some(EdgeReason::Seam)
            )
        })
    }

    /// Resolves lattice point `at` without tracing when the known points `around` it
    /// (their convex hull contains it) all hit one triangle: a triangle's image is
    /// convex, so `at` sees that triangle too, unless something none of them met lies
    /// in front. Such a point's value is a function of the points around it, which every
    /// tiling has, so it is the same in every tile (also on pixel borders). True when
    /// `at` is known afterwards (also when it was before).
    fn resolve_within(&mut self, at: (u32, u32), around: &[(u32, u32); 4]) -> bool {
        let i = self.point_index(at);
        if self.buffers.index[i] != ABSENT {
            return true;
        }
        let triangle = |p: &Point| p.surface.and(p.hit).map(|h| (h.inst_id, h.prim_id));
        let first = around.map(|e| {
            triangle(&self.buffers.points[self.buffers.index[self.point_index(e)] as usize])
        });
        if first[0].is_none() || first[1..].iter().any(|t| *t != first[0]) {
            return false;
        }
        let mut c = Candidates::EMPTY;
        self.add_candidate(&mut c, around[0]);
        let ray = self.camera.ray(self.raster(at.0, at.1));
        let Some(hit) = c.intersect(&ray) else { return false };
        self.store_resolved(i, ray, hit);
        true
    }

    /// Adds the triangle lattice point `at` hit (if described) to `cands`.
    fn add_candidate(&self, cands: &mut Candidates, at: (u32, u32)) {
        let i = self.buffers.index[self.point_index(at)];
        let Some(p) = self.buffers.points.get(i as usize) else { return };
        let (Some(hit), Some(_)) = (p.hit, p.surface) else { return };
        if !cands.wants(hit.inst_id, hit.prim_id) {
            return;
        }
        let Some((obj, _)) = self.ctx.mesh_material(&hit) else { return };
        let Some(t) = obj.indices(hit.prim_id) else { return };
        let (geom_id, inst_id, prim_id) = (hit.geom_id, hit.inst_id, hit.prim_id);
        cands.push(Candidate { geom_id, inst_id, prim_id, p: obj.positions(t) });
    }

    /// Resolves interior lattice points `inside` (with their pixels' indices into
    /// `cands`) against the triangles of their pixel: a pixel whose rays all see one
    /// continuous surface is covered by the triangles they hit, so a point inside it
    /// that lands on one of them sees that triangle (what the backend would return,
    /// but for an occluder none of the pixel's traced rays met, the limitation of the
    /// module notes at a finer scale). Returns the points that hit none of them, to be
    /// traced.
    fn resolve_inside(
        &mut self,
        inside: &[((u32, u32), usize)],
        cands: &[Option<Candidates>],
    ) -> Vec<((u32, u32), usize)> {
        let mut missed = Vec::new();
        for &(at, o) in inside {
            let i = self.point_index(at);
            if self.buffers.index[i] != ABSENT {
                continue;
            }
            let ray = self.camera.ray(self.raster(at.0, at.1));
            match cands[o].as_ref().and_then(|c| c.intersect(&ray)) {
                Some(hit) => {
                    self.store_resolved(i, ray, hit);
                }
                None => {
                    // Reserved so that a point wanted twice is listed once.
                    self.buffers.index[i] = ABSENT - 1;
                    missed.push((at, o));
                }
            }
        }
        // `trace` takes only absent points.
        for &(at, _) in &missed {
            let i = self.point_index(at);
            self.buffers.index[i] = ABSENT;
        }
        missed
    }

    /// Shades one refined pixel from its leaf cells `cells` into `out` as `(sample,
    /// weight)` pairs: one per surface seen in each quarter of the pixel.
    ///
    /// Visibility is resolved on the lattice and shading is done once per surface and
    /// quarter (the decoupling of multisample antialiasing: coverage from many rays,
    /// shading from few). Every leaf gives its area to its centre point; a leaf of the
    /// finest level whose points still disagree gives half to its centre and an eighth
    /// to each corner (a quincunx: for an edge straight across the leaf this bounds the
    /// coverage error by a quarter of the leaf, which keeps a straight edge within 1/16
    /// of a pixel at depth 2). The weighted points of each quarter are grouped by
    /// surface: a point joins the first group whose first point it agrees with
    /// ([`pair_disagrees`]: same mesh and material, no depth jump, crease or seam
    /// between them). Light masks are not compared: a point has one only where a
    /// shadow-edge test probed it, which depends on which neighbours share its tile,
    /// and probing every point costs 21% of the render (docs/antialiasing.md); a shadow
    /// edge inside a quarter is resolved by that quarter's one sample. A group is shaded
    /// once, at its member nearest its weighted centroid, with a bundle of the group's
    /// area (so its footprint and SAT average cover what the group covers), and weighted
    /// by that area. Groups span at most a quarter pixel because grouping the whole
    /// pixel measured worse (docs/antialiasing.md: DamagedHelmet 600x600 tmRMSE 0.00468
    /// against 0.00394 per quarter and 0.00388 shading every leaf).
    fn shade_pixel(
        &mut self,
        cells: &[Cell],
        out: &mut Vec<(PendingSample, f32)>,
        counters: &mut ShadeCounters,
        pending: &mut PendingSamples,
    ) {
        let clock = profile::start(self.ctx.profile);
        let mut weighted = std::mem::take(&mut self.buffers.weighted);
        let mut groups = std::mem::take(&mut self.buffers.groups);
        weighted.clear();
        groups.clear();
        let half = (self.scale / 2).max(1);
        // Positions relative to the pixel's top-left lattice point: the same in every
        // tiling, so the representative of a group (nearest its centroid, ties included)
        // does not depend on where tiles or crops start.
        let origin = cells
            .first()
            .map_or((0, 0), |c| (c.x / self.scale * self.scale, c.y / self.scale * self.scale));
        let in_pixel = |(x, y): (u32, u32)| Vec2::new((x - origin.0) as f32, (y - origin.1) as f32);
        for c in cells {
            let at = c.points();
            let idx = at.map(|p| self.buffers.index[self.point_index(p)] as usize);
            let side = c.size as f32 / self.scale as f32;
            let area = side * side;
            let quarter = (c.x % self.scale / half) + 2 * (c.y % self.scale / half);
            let mut add = |k: usize, weight: f32| {
                weighted.push(WeightedPoint { point: idx[k], at: at[k], weight, quarter, group: 0 })
            };
            if c.size > 2 || disagree(idx.map(|i| &self.buffers.points[i])).is_none() {
                add(0, area);
            } else {
                add(0, 0.5 * area);
                (1..5).for_each(|k| add(k, 0.125 * area));
            }
        }
        for wp in &mut weighted {
            let p = &self.buffers.points[wp.point];
            let found = groups.iter().position(|g: &SurfaceGroup| {
                let q = &self.buffers.points[g.first];
                g.quarter == wp.quarter && pair_disagrees(q, g.map.as_ref(), p).is_none()
            });
            let g = found.unwrap_or_else(|| {
                groups.push(SurfaceGroup {
                    first: wp.point,
                    map: centre_map(p),
                    quarter: wp.quarter,
                    weight: 0.0,
                    sum: Vec2::ZERO,
                });
                groups.len() - 1
            });
            groups[g].weight += wp.weight;
            groups[g].sum += wp.weight * in_pixel(wp.at);
            wp.group = g;
        }
        profile::lap(clock, &mut counters.times.detect_ns);
        for (g, group) in groups.iter().enumerate() {
            if group.weight <= 0.0 {
                continue;
            }
            let centroid = group.sum / group.weight;
            // The member nearest the centroid (the first of equals: deterministic).
            let mut best: Option<(f32, &WeightedPoint)> = None;
            for wp in weighted.iter().filter(|wp| wp.group == g) {
                let d = (in_pixel(wp.at) - centroid).length_squared();
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, wp));
                }
            }
            let Some((_, rep)) = best else { continue };
            let side = group.weight.sqrt();
            let bundle = self.camera.sub_bundle(self.raster(rep.at.0, rep.at.1), Vec2::splat(side));
            // Only the centre is traced; the footprint meets the untraced corner rays
            // with the hit's tangent plane, so the value depends on the point alone.
            let hit = [self.buffers.points[rep.point].hit, None, None, None, None];
            let spread = self.camera.spread(side);
            let mut sampler = self.leaf_sampler(bundle[0].dir);
            let v = self.ctx.shade(&bundle, &hit, spread, &mut sampler, counters, pending);
            self.shades += 1;
            out.push((v, group.weight));
        }
        self.buffers.weighted = weighted;
        self.buffers.groups = groups;
    }

    /// The sample sequence of a leaf, keyed by the render's seed and its centre ray's
    /// direction (a pure function of the leaf's raster position, so tiles agree).
    fn leaf_sampler(&self, dir: glam::Vec3) -> crate::sampling::PixelSampler {
        crate::sampling::PixelSampler::new(
            self.seed ^ (u64::from(dir.z.to_bits()) << 32),
            dir.x.to_bits(),
            dir.y.to_bits(),
        )
    }

    /// Raster position of tile-local lattice point `(x, y)` (exact: the lattice step is
    /// a power of two).
    fn raster(&self, x: u32, y: u32) -> Vec2 {
        let s = self.scale as f32;
        Vec2::new(self.rect.x0 as f32 + x as f32 / s, self.rect.y0 as f32 + y as f32 / s)
    }
}

/// Whether a cell's five points (centre first) disagree geometrically: hit against
/// miss, different meshes or materials, a depth jump off the centre's tangent plane,
/// turned normals, or another UV chart.
fn disagree(pts: [&Point; 5]) -> Option<EdgeReason> {
    let c = pts[0];
    if pts[1..].iter().any(|p| p.hit.is_some() != c.hit.is_some()) {
        return Some(EdgeReason::Silhouette);
    }
    if c.surface.is_none() {
        // All miss (or the centre hit is not describable: nothing to compare).
        return pts[1..].iter().any(|p| p.surface.is_some()).then_some(EdgeReason::Object);
    }
    let map = centre_map(c);
    pts[1..].iter().find_map(|p| pair_disagrees(c, map.as_ref(), p))
}

/// Point `c` as a footprint centre with its UV map, for the seam test of
/// [`pair_disagrees`] (computed once per centre, not once per pair).
fn centre_map(c: &Point) -> Option<(CenterSurface, UvMap)> {
    let cs = c.surface?.center()?;
    Some((cs, UvMap::new(cs.dpdu, cs.dpdv)))
}

/// Why corner `p` is on another surface than centre `c` (`None`: the same smooth
/// surface; both missing counts as the same background).
fn pair_disagrees(
    c: &Point,
    c_map: Option<&(CenterSurface, UvMap)>,
    p: &Point,
) -> Option<EdgeReason> {
    if p.hit.is_some() != c.hit.is_some() {
        return Some(EdgeReason::Silhouette);
    }
    let Some(c_sp) = c.surface else {
        return p.surface.is_some().then_some(EdgeReason::Object);
    };
    let (Some(sp), Some(hit)) = (p.surface, p.hit) else {
        return Some(EdgeReason::Object);
    };
    if sp.material != c_sp.material || sp.inst_id != c_sp.inst_id {
        return Some(EdgeReason::Object);
    }
    // Where the corner ray meets the centre's tangent plane (rays are
    // `org + t dir`, so `t` is comparable with the hit's).
    let denom = p.ray.dir.dot(c_sp.ng);
    let predicted = (c_sp.position - p.ray.org).dot(c_sp.ng) / denom;
    if !(predicted.is_finite() && (hit.t - predicted).abs() <= DEPTH_JUMP * predicted.abs()) {
        return Some(EdgeReason::Occlusion);
    }
    // A crease: the normals turn sharply *and* the two triangles share no vertex.
    // Triangles that share a vertex share its normal, so the shading normal is
    // continuous between them however fast it turns (smooth curvature); split
    // vertices are how meshes model hard edges.
    if is_crease(c_sp.n, &c.triangle, sp.n, &p.triangle) {
        return Some(EdgeReason::Crease);
    }
    if let (Some((cs, map)), Some(uv)) = (c_map, sp.uv) {
        let corner =
            SurfaceSample { geom_id: sp.geom_id, prim_id: sp.prim_id, position: sp.position, uv };
        if !corner_is_valid(cs, map, &corner) {
            return Some(EdgeReason::Seam);
        }
    }
    None
}
