//! Scenes: geometries plus a built acceleration structure.
//!
//! A [`Scene`] collects geometries; [`Scene::commit`] builds it and yields a
//! [`CommittedScene`], which cannot be modified any more and may be traced from many
//! threads at once (Embree documents concurrent queries on a committed scene as safe).

use super::compat;
use super::device::Device;
use super::error::EmbreeError;
use super::geometry::TriangleGeometry;
use super::instance::InstanceGeometry;
use super::packet::RayPacket;
use super::sys;
use crate::ray::{Hit, Ray};
use glam::{Mat4, Vec3};

/// Embree's BVH build quality (`RTCBuildQuality`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildQuality {
    /// Fast build (Morton codes), slower tracing.
    Low,
    /// Binned SAH build: Embree's default.
    #[default]
    Medium,
    /// SAH with spatial splits: slowest build, fastest tracing.
    High,
}

impl BuildQuality {
    fn raw(self) -> sys::RTCBuildQuality {
        match self {
            BuildQuality::Low => sys::RTC_BUILD_QUALITY_LOW,
            BuildQuality::Medium => sys::RTC_BUILD_QUALITY_MEDIUM,
            BuildQuality::High => sys::RTC_BUILD_QUALITY_HIGH,
        }
    }
}

/// How a scene is built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneOptions {
    /// BVH build quality (scene and geometries).
    pub quality: BuildQuality,
    /// `RTC_SCENE_FLAG_ROBUST`: avoid optimisations that lose hits at shared edges
    /// (watertight-ish traversal, slightly slower).
    pub robust: bool,
    /// `RTC_SCENE_FLAG_COMPACT`: smaller BVH, slightly slower tracing.
    pub compact: bool,
}

/// Owner of the `RTCScene` handle and of everything Embree reads while it lives.
/// Geometry ids are given in attach order across both kinds; the two are kept apart
/// so that an instance costs its own 24 bytes here, not the size of a triangle
/// geometry (a top level may hold millions of instances).
struct Handle {
    raw: sys::RTCScene,
    triangles: Vec<TriangleGeometry>,
    instances: Vec<InstanceGeometry>,
    device: Device,
}

impl Handle {
    fn geometry_count(&self) -> usize {
        self.triangles.len() + self.instances.len()
    }

    fn triangle_count(&self) -> usize {
        self.triangles.iter().map(TriangleGeometry::triangle_count).sum::<usize>()
            + self.instances.iter().map(InstanceGeometry::triangle_count).sum::<usize>()
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: `raw` came from rtcNewScene and this is our only reference. It is
        // released before the geometry fields (and their buffers) drop.
        unsafe { sys::rtcReleaseScene(self.raw) };
    }
}

/// A scene being assembled; not traceable until committed.
pub struct Scene {
    handle: Handle,
    options: SceneOptions,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("geometries", &self.handle.geometry_count())
            .field("options", &self.options)
            .finish()
    }
}

impl Scene {
    /// An empty scene on `device`.
    pub fn new(device: &Device, options: SceneOptions) -> Result<Self, EmbreeError> {
        // SAFETY: the device handle is live for the call.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        device.check("rtcNewScene")?;
        if raw.is_null() {
            return Err(EmbreeError::invalid_argument("rtcNewScene returned null"));
        }
        let handle =
            Handle { raw, triangles: Vec::new(), instances: Vec::new(), device: device.clone() };
        let mut flags = sys::RTC_SCENE_FLAG_NONE;
        if options.robust {
            flags |= sys::RTC_SCENE_FLAG_ROBUST;
        }
        if options.compact {
            flags |= sys::RTC_SCENE_FLAG_COMPACT;
        }
        // SAFETY: `raw` is a live, uncommitted scene; both values are valid enumerators.
        unsafe {
            sys::rtcSetSceneFlags(raw, flags);
            sys::rtcSetSceneBuildQuality(raw, options.quality.raw());
        }
        device.check("rtcSetSceneFlags")?;
        Ok(Self { handle, options })
    }

    /// Commits `geometry` and attaches it; returns its geometry id, which is the number
    /// of geometries attached before it (so ids equal the caller's mesh indices).
    ///
    /// A geometry from another device is rejected by Embree (`RTC_ERROR_INVALID_ARGUMENT`).
    pub fn attach(&mut self, geometry: TriangleGeometry) -> Result<u32, EmbreeError> {
        let id = self.next_id()?;
        geometry.commit(self.options.quality.raw())?;
        self.bind(geometry.raw(), id, geometry.device())?;
        self.handle.triangles.push(geometry);
        Ok(id)
    }

    /// Reserves room for `additional` more instances (a top level about to attach
    /// one per placement then grows without slack).
    pub fn reserve_instances(&mut self, additional: usize) {
        self.handle.instances.reserve_exact(additional);
    }

    /// Attaches an instance (committed by [`InstanceGeometry::new`]); returns its
    /// geometry id, numbered with the triangle geometries (hits through it report this
    /// id as `inst_id`).
    pub fn attach_instance(&mut self, instance: InstanceGeometry) -> Result<u32, EmbreeError> {
        let id = self.next_id()?;
        self.bind(instance.raw(), id, instance.device())?;
        self.handle.instances.push(instance);
        Ok(id)
    }

    fn next_id(&self) -> Result<u32, EmbreeError> {
        u32::try_from(self.handle.geometry_count())
            .ok()
            .filter(|&id| id != compat::INVALID_GEOMETRY_ID)
            .ok_or_else(|| EmbreeError::invalid_argument("too many geometries"))
    }

    /// Binds committed geometry `raw` (owned by the caller, who moves it into
    /// `self.handle.triangles` or `.instances` right after) under `id`.
    fn bind(&self, raw: sys::RTCGeometry, id: u32, device: &Device) -> Result<(), EmbreeError> {
        // SAFETY: scene and geometry handles are live; Embree checks that both belong to
        // the same device and that `id` is unused before binding. On success the scene
        // holds its own reference and reads the geometry's buffers (or instanced scene),
        // which stay alive because the caller moves the geometry into
        // `self.handle.triangles` or `.instances`.
        unsafe { sys::rtcAttachGeometryByID(self.handle.raw, raw, id) };
        self.handle.device.check("rtcAttachGeometryByID")?;
        device.check("rtcAttachGeometryByID")
    }

    /// Number of attached geometries.
    pub fn geometry_count(&self) -> usize {
        self.handle.geometry_count()
    }

    /// Builds the BVH. The committed scene is immutable and thread-safe to trace.
    pub fn commit(self) -> Result<CommittedScene, EmbreeError> {
        // SAFETY: the scene handle is live and owned; no other thread can reach it.
        unsafe { sys::rtcCommitScene(self.handle.raw) };
        self.handle.device.check("rtcCommitScene")?;
        Ok(CommittedScene { handle: self.handle })
    }
}

/// A built scene: traced from any number of threads; changed only through `&mut`.
pub struct CommittedScene {
    handle: Handle,
}

impl CommittedScene {
    /// Moves the scene's instances (in attach order) to `transforms` and rebuilds its
    /// BVH (`rtcSetGeometryTransform`, `rtcCommitGeometry` per instance, then
    /// `rtcCommitScene`); triangle geometries and the instanced scenes stay as they
    /// are. `&mut self`: nothing traces the scene meanwhile.
    pub fn retransform_instances(&mut self, transforms: &[Mat4]) -> Result<(), EmbreeError> {
        if transforms.len() != self.handle.instances.len() {
            return Err(EmbreeError::invalid_argument(format!(
                "{} transforms for {} instances",
                transforms.len(),
                self.handle.instances.len()
            )));
        }
        for (instance, &m) in self.handle.instances.iter_mut().zip(transforms) {
            instance.set_transform(m)?;
        }
        // SAFETY: the scene handle is live and exclusively borrowed: no thread traces it.
        unsafe { sys::rtcCommitScene(self.handle.raw) };
        self.handle.device.check("rtcCommitScene")
    }
}

// SAFETY: a committed scene is modified only through `&mut self`
// (`retransform_instances`, which no shared reference can reach), and Embree documents rtcIntersect*/rtcOccluded* on a committed
// scene as safe to call concurrently from multiple threads. Dropping it from another
// thread only releases reference counts.
unsafe impl Send for CommittedScene {}
// SAFETY: see Send; all `&self` methods are read-only queries.
unsafe impl Sync for CommittedScene {}

impl std::fmt::Debug for CommittedScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CommittedScene")
            .field("geometries", &self.handle.geometry_count())
            .field("triangles", &self.triangle_count())
            .finish()
    }
}

impl CommittedScene {
    pub(crate) fn raw(&self) -> sys::RTCScene {
        self.handle.raw
    }

    /// The device the scene was built on.
    pub fn device(&self) -> &Device {
        &self.handle.device
    }

    /// Number of geometries (geometry ids are `0..geometry_count()`).
    pub fn geometry_count(&self) -> usize {
        self.handle.geometry_count()
    }

    /// Total number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.handle.triangle_count()
    }

    /// Bounding box `(lower, upper)` of the built scene (empty scene: lower > upper).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut b = sys::RTCBounds::default();
        // SAFETY: committed live scene; `b` is a valid, 16-byte aligned RTCBounds.
        unsafe { sys::rtcGetSceneBounds(self.handle.raw, &mut b) };
        (Vec3::new(b.lower_x, b.lower_y, b.lower_z), Vec3::new(b.upper_x, b.upper_y, b.upper_z))
    }

    /// Closest hit of one ray. `coherent` selects Embree's coherent-ray optimisation.
    /// Rays Embree does not accept (non-finite origin or direction, `tnear < 0` or
    /// `tnear > tfar`) miss.
    pub fn intersect(&self, ray: &Ray, coherent: bool) -> Option<Hit> {
        if !compat::traceable(ray) {
            return None;
        }
        let mut rh = sys::RTCRayHit { ray: compat::ray(ray), hit: compat::empty_hit() };
        compat::intersect1(self, &mut rh, coherent);
        compat::hit_of(&rh)
    }

    /// Whether anything blocks `ray` within `[tnear, tfar]`; untraceable rays are not
    /// blocked (see [`Self::intersect`]).
    pub fn occluded(&self, ray: &Ray, coherent: bool) -> bool {
        if !compat::traceable(ray) {
            return false;
        }
        let mut r = compat::ray(ray);
        compat::occluded1(self, &mut r, coherent);
        r.tfar == f32::NEG_INFINITY
    }

    /// Traces the active lanes of `packet` for closest hits (read them with
    /// [`RayPacket::hit`]).
    pub fn intersect_packet<P: RayPacket>(&self, packet: &mut P) {
        packet.trace_intersect(self);
    }

    /// Traces the active lanes of `packet` for occlusion (read with
    /// [`RayPacket::occluded`]).
    pub fn occluded_packet<P: RayPacket>(&self, packet: &mut P) {
        packet.trace_occluded(self);
    }
}
