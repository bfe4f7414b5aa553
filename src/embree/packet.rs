//! Ray packets of 4, 8 and 16 rays (`RTCRayHit4/8/16`) with their valid masks.
//!
//! Embree requires a packet of N rays and its valid mask to be aligned to `4 N` bytes
//! (16/32/64). bindgen carries the headers' `RTC_ALIGN` onto the ray structs, the mask
//! types here are `repr(align)`, and compile-time assertions below fail the build should
//! either ever be less aligned — so every packet value is correctly aligned wherever it
//! lives (stack, `Vec`, `Box`).

use super::compat;
use super::scene::CommittedScene;
use super::sys;
use crate::ray::{Hit, HitBlock, Ray, RayBlock, BLOCK_LANES};
use glam::Vec3;

mod sealed {
    pub trait Sealed {}
}

/// A packet of `WIDTH` rays traced together by [`CommittedScene::intersect_packet`] and
/// [`CommittedScene::occluded_packet`]. Lanes are inactive until [`RayPacket::set`].
pub trait RayPacket: sealed::Sealed + Send {
    /// Number of lanes.
    const WIDTH: usize;

    /// A packet with every lane inactive; `coherent` selects Embree's COHERENT flag
    /// (rays with similar origins and directions, such as a pixel bundle).
    fn new(coherent: bool) -> Self;

    /// Whether queries on this packet pass the COHERENT flag.
    fn coherent(&self) -> bool;

    /// Deactivates every lane.
    fn clear(&mut self);

    /// Puts `ray` into `lane` and activates it (resetting any previous result).
    /// Returns `false`, leaving the lane inactive, if `lane >= WIDTH` or Embree would not
    /// accept the ray (non-finite origin/direction, `tnear < 0`, `tnear > tfar`).
    fn set(&mut self, lane: usize, ray: &Ray) -> bool;

    /// Whether `lane` is traced.
    fn is_active(&self, lane: usize) -> bool;

    /// Number of active lanes.
    fn active_count(&self) -> usize {
        (0..Self::WIDTH).filter(|&l| self.is_active(l)).count()
    }

    /// After an intersection query: the closest hit of `lane` (None: miss or inactive).
    fn hit(&self, lane: usize) -> Option<Hit>;

    /// After an occlusion query: whether `lane`'s ray is blocked (false if inactive).
    fn occluded(&self, lane: usize) -> bool;

    #[doc(hidden)]
    fn trace_intersect(&mut self, scene: &CommittedScene);

    #[doc(hidden)]
    fn trace_occluded(&mut self, scene: &CommittedScene);
}

macro_rules! packet {
    (
        $(#[$doc:meta])* $name:ident, $mask:ident, $n:literal, $align:literal,
        $rayhit:ident, $intersect:ident, $occluded:ident
    ) => {
        /// The valid mask of a packet: -1 = trace the lane, 0 = skip it.
        #[repr(C, align($align))]
        #[derive(Clone, Copy, Debug)]
        struct $mask([i32; $n]);

        const _: () = {
            assert!(std::mem::align_of::<sys::$rayhit>() >= $align);
            assert!(std::mem::align_of::<$mask>() == $align);
            assert!(std::mem::size_of::<$mask>() == 4 * $n);
        };

        $(#[$doc])*
        #[derive(Clone)]
        pub struct $name {
            valid: $mask,
            rayhit: sys::$rayhit,
            coherent: bool,
        }

        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($name))
                    .field("active", &self.active_count())
                    .field("coherent", &self.coherent)
                    .finish()
            }
        }

        impl sealed::Sealed for $name {}

        impl $name {
            fn write_lane(&mut self, lane: usize, r: &Ray) {
                let ray = &mut self.rayhit.ray;
                ray.org_x[lane] = r.org.x;
                ray.org_y[lane] = r.org.y;
                ray.org_z[lane] = r.org.z;
                ray.tnear[lane] = r.tnear;
                ray.dir_x[lane] = r.dir.x;
                ray.dir_y[lane] = r.dir.y;
                ray.dir_z[lane] = r.dir.z;
                ray.time[lane] = 0.0;
                ray.tfar[lane] = r.tfar;
                ray.mask[lane] = compat::RAY_MASK_ALL;
                ray.id[lane] = lane as u32;
                ray.flags[lane] = 0;
                let hit = &mut self.rayhit.hit;
                hit.geomID[lane] = compat::INVALID_GEOMETRY_ID;
                hit.primID[lane] = compat::INVALID_GEOMETRY_ID;
                for level in hit.instID.iter_mut() {
                    level[lane] = compat::INVALID_GEOMETRY_ID;
                }
            }
        }

        impl RayPacket for $name {
            const WIDTH: usize = $n;

            fn new(coherent: bool) -> Self {
                let mut p = Self {
                    valid: $mask([0; $n]),
                    rayhit: sys::$rayhit::default(),
                    coherent,
                };
                p.clear();
                p
            }

            fn coherent(&self) -> bool {
                self.coherent
            }

            fn clear(&mut self) {
                for lane in 0..$n {
                    self.valid.0[lane] = 0;
                    self.write_lane(lane, &Ray::INACTIVE);
                }
            }

            fn set(&mut self, lane: usize, ray: &Ray) -> bool {
                if lane >= $n {
                    return false;
                }
                let ok = compat::traceable(ray);
                self.write_lane(lane, if ok { ray } else { &Ray::INACTIVE });
                self.valid.0[lane] = if ok { -1 } else { 0 };
                ok
            }

            fn is_active(&self, lane: usize) -> bool {
                lane < $n && self.valid.0[lane] != 0
            }

            fn hit(&self, lane: usize) -> Option<Hit> {
                if !self.is_active(lane) {
                    return None;
                }
                let (ray, hit) = (&self.rayhit.ray, &self.rayhit.hit);
                (hit.geomID[lane] != compat::INVALID_GEOMETRY_ID).then(|| Hit {
                    t: ray.tfar[lane],
                    geom_id: hit.geomID[lane],
                    inst_id: hit.instID[0][lane],
                    prim_id: hit.primID[lane],
                    u: hit.u[lane],
                    v: hit.v[lane],
                    ng: Vec3::new(hit.Ng_x[lane], hit.Ng_y[lane], hit.Ng_z[lane]),
                })
            }

            fn occluded(&self, lane: usize) -> bool {
                self.is_active(lane) && self.rayhit.ray.tfar[lane] == f32::NEG_INFINITY
            }

            fn trace_intersect(&mut self, scene: &CommittedScene) {
                compat::$intersect(scene, &self.valid.0, &mut self.rayhit, self.coherent);
            }

            fn trace_occluded(&mut self, scene: &CommittedScene) {
                compat::$occluded(scene, &self.valid.0, &mut self.rayhit.ray, self.coherent);
            }
        }
    };
}

packet!(
    /// 4 rays (`RTCRayHit4`, 16-byte aligned with its mask).
    RayHitPacket4, Valid4, 4, 16, RTCRayHit4, intersect4, occluded4
);
packet!(
    /// 8 rays (`RTCRayHit8`, 32-byte aligned with its mask).
    RayHitPacket8, Valid8, 8, 32, RTCRayHit8, intersect8, occluded8
);
packet!(
    /// 16 rays (`RTCRayHit16`, 64-byte aligned with its mask).
    RayHitPacket16, Valid16, 16, 64, RTCRayHit16, intersect16, occluded16
);

const _: () = assert!(BLOCK_LANES == 16);

/// Structure-of-arrays loading and reading: a [`RayBlock`] has `RTCRay16`'s layout
/// field by field, so a block goes in and its hits come out as whole-array copies,
/// with no per-lane `Ray`/`Hit` conversion. The fields Embree never writes (mask, time,
/// id, flags) keep the values [`RayPacket::new`] gave them.
impl RayHitPacket16 {
    /// Loads `block`, activating the lanes Embree accepts (finite origin and direction,
    /// `0 <= tnear <= tfar`, as [`RayPacket::set`]) and resetting every lane's hit.
    /// Lanes it does not accept carry [`RayBlock::INACTIVE`]'s values: Debian's Embree
    /// 3.13.5 asserts that *every* lane of a coherent packet is a valid ray, masked or
    /// not (seen on an AVX2 machine: a masked NaN direction aborted the process).
    #[inline]
    #[allow(clippy::needless_range_loop)] // Lane loops over several arrays in lockstep.
    pub fn load_block(&mut self, block: &RayBlock) {
        let ray = &mut self.rayhit.ray;
        let pad = &RayBlock::INACTIVE;
        // Branch-free and in 32-bit lanes, so both loops vectorise: the lane mask first
        // (all ones or zero per lane, as Embree's valid mask), then one bitwise select
        // per array. A `bool` mask made LLVM select per lane with byte shuffles and
        // address moves: the block path ran at 0.76 of the C baseline.
        let mut mask = [0u32; 16];
        for l in 0..16 {
            // Finite exactly when the exponent bits are not all ones (NaN, infinities):
            // an integer test per lane, where `f32::is_finite` is not vectorised here.
            let finite = |x: f32| x.to_bits() & 0x7f80_0000 != 0x7f80_0000;
            let ok = finite(block.org_x[l])
                & finite(block.org_y[l])
                & finite(block.org_z[l])
                & finite(block.dir_x[l])
                & finite(block.dir_y[l])
                & finite(block.dir_z[l])
                & (block.tnear[l] >= 0.0)
                & (block.tnear[l] <= block.tfar[l]);
            mask[l] = 0u32.wrapping_sub(u32::from(ok));
        }
        self.valid.0 = mask.map(|m| m as i32);
        let select = |dst: &mut [f32; 16], v: &[f32; 16], p: &[f32; 16]| {
            for l in 0..16 {
                let (v, p) = (v[l].to_bits(), p[l].to_bits());
                dst[l] = f32::from_bits((v & mask[l]) | (p & !mask[l]));
            }
        };
        select(&mut ray.org_x, &block.org_x, &pad.org_x);
        select(&mut ray.org_y, &block.org_y, &pad.org_y);
        select(&mut ray.org_z, &block.org_z, &pad.org_z);
        select(&mut ray.dir_x, &block.dir_x, &pad.dir_x);
        select(&mut ray.dir_y, &block.dir_y, &pad.dir_y);
        select(&mut ray.dir_z, &block.dir_z, &pad.dir_z);
        select(&mut ray.tnear, &block.tnear, &pad.tnear);
        select(&mut ray.tfar, &block.tfar, &pad.tfar);
        self.rayhit.hit.geomID = [compat::INVALID_GEOMETRY_ID; 16];
    }

    /// After an intersection query on a loaded block: every lane's hit into `out`
    /// (inactive lanes and misses get [`HitBlock::MISS`]).
    #[inline]
    pub fn store_hits(&self, out: &mut HitBlock) {
        let (ray, hit) = (&self.rayhit.ray, &self.rayhit.hit);
        out.t = ray.tfar;
        out.u = hit.u;
        out.v = hit.v;
        out.ng_x = hit.Ng_x;
        out.ng_y = hit.Ng_y;
        out.ng_z = hit.Ng_z;
        out.geom_id = hit.geomID;
        out.prim_id = hit.primID;
        out.inst_id = hit.instID[0];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_aligned<P: RayPacket>(p: &P, align: usize) {
        let addr = p as *const P as usize;
        assert_eq!(addr % align, 0);
    }

    #[test]
    fn packets_and_masks_are_aligned_wherever_they_live() {
        assert_eq!(std::mem::align_of::<RayHitPacket4>(), 16);
        assert_eq!(std::mem::align_of::<RayHitPacket8>(), 32);
        assert_eq!(std::mem::align_of::<RayHitPacket16>(), 64);
        let v: Vec<RayHitPacket16> = (0..3).map(|_| RayHitPacket16::new(true)).collect();
        for p in &v {
            assert_aligned(p, 64);
            assert_eq!(p.valid.0.as_ptr() as usize % 64, 0);
            assert_eq!(&p.rayhit as *const _ as usize % 64, 0);
        }
        let b = Box::new(RayHitPacket8::new(false));
        assert_aligned(&*b, 32);
        assert_eq!(b.valid.0.as_ptr() as usize % 32, 0);
    }

    #[test]
    fn lanes_start_inactive_and_reject_bad_rays() {
        let mut p = RayHitPacket4::new(false);
        assert_eq!(p.active_count(), 0);
        assert!(p.set(2, &Ray::new(Vec3::ZERO, Vec3::Z)));
        assert!(!p.set(4, &Ray::new(Vec3::ZERO, Vec3::Z)));
        assert!(!p.set(1, &Ray::new(Vec3::NAN, Vec3::Z)));
        assert!(!p.set(0, &Ray::segment(Vec3::ZERO, Vec3::Z, -1.0, 1.0)));
        assert_eq!(p.active_count(), 1);
        assert!(p.is_active(2));
        assert_eq!(p.hit(2), None);
    }
}
