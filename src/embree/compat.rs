//! Every difference between the Embree 3 and Embree 4 APIs, in one place.
//!
//! - The query calls take an `RTCIntersectContext` after the scene (v3) or optional
//!   `RTCIntersectArguments` / `RTCOccludedArguments` after the ray (v4). Both are
//!   initialised in the headers by inline functions (`rtcInitIntersectContext`,
//!   `rtcInitIntersectArguments`, `rtcInitOccludedArguments`) that bindgen cannot bind,
//!   so [`context`] / [`intersect_args`] / [`occluded_args`] re-implement them.
//! - v4 takes a null pointer for default arguments; the wrapper passes null unless it
//!   needs the COHERENT flag, and leaves the optional `context` member null.
//! - v4's default geometry mask is 1 (v3's is all ones); rays use mask `0xFFFFFFFF` so
//!   they hit every geometry under both.
//! - v4 headers built with instance arrays add `instPrimID` to the hit (96-byte
//!   `RTCRayHit`); bindgen reads the installed header, and hit initialisation below goes
//!   through `Default` so fields present in only one version are zeroed either way.
//!
//! Nothing else in the crate needs `cfg(embree_v3)` / `cfg(embree_v4)`.

use super::scene::CommittedScene;
use super::sys;
use crate::ray::{Hit, Ray};
use glam::Vec3;

/// `RTC_INVALID_GEOMETRY_ID` (`(unsigned int)-1`; a cast macro bindgen does not emit).
pub(crate) const INVALID_GEOMETRY_ID: u32 = u32::MAX;

/// Ray mask that passes every geometry mask (v4 geometries default to mask 1).
pub(crate) const RAY_MASK_ALL: u32 = 0xFFFF_FFFF;

/// The single-ray struct for `ray`.
pub(crate) fn ray(r: &Ray) -> sys::RTCRay {
    sys::RTCRay {
        org_x: r.org.x,
        org_y: r.org.y,
        org_z: r.org.z,
        tnear: r.tnear,
        dir_x: r.dir.x,
        dir_y: r.dir.y,
        dir_z: r.dir.z,
        time: 0.0,
        tfar: r.tfar,
        mask: RAY_MASK_ALL,
        id: 0,
        flags: 0,
    }
}

/// A hit record that means "no hit yet": geometry, primitive and instance ids invalid.
pub(crate) fn empty_hit() -> sys::RTCHit {
    let mut hit = sys::RTCHit {
        geomID: INVALID_GEOMETRY_ID,
        primID: INVALID_GEOMETRY_ID,
        ..Default::default()
    };
    hit.instID.fill(INVALID_GEOMETRY_ID);
    hit
}

/// The wrapper's hit for a finished single-ray query, or `None` for a miss.
pub(crate) fn hit_of(rh: &sys::RTCRayHit) -> Option<Hit> {
    (rh.hit.geomID != INVALID_GEOMETRY_ID).then(|| Hit {
        t: rh.ray.tfar,
        geom_id: rh.hit.geomID,
        inst_id: rh.hit.instID[0],
        prim_id: rh.hit.primID,
        u: rh.hit.u,
        v: rh.hit.v,
        ng: Vec3::new(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z),
    })
}

#[cfg(embree_v3)]
pub(crate) use v3::*;
#[cfg(embree_v4)]
pub(crate) use v4::*;

/// Embree 3: every query takes an `RTCIntersectContext`.
#[cfg(embree_v3)]
mod v3 {
    use super::*;

    /// `rtcInitIntersectContext` from `rtcore_common.h`, plus the coherence flag.
    pub(crate) fn context(coherent: bool) -> sys::RTCIntersectContext {
        let mut ctx = sys::RTCIntersectContext {
            flags: if coherent {
                sys::RTC_INTERSECT_CONTEXT_FLAG_COHERENT
            } else {
                sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
            },
            filter: None,
            // instStackSize (RTC_MAX_INSTANCE_LEVEL_COUNT > 1) and minWidthDistanceFactor
            // (RTC_MIN_WIDTH) exist only in some builds; the header sets both to 0.
            ..Default::default()
        };
        ctx.instID.fill(INVALID_GEOMETRY_ID);
        ctx
    }

    /// Closest hit of one ray; the result is left in `rh`.
    pub(crate) fn intersect1(scene: &CommittedScene, rh: &mut sys::RTCRayHit, coherent: bool) {
        let mut ctx = context(coherent);
        // SAFETY: the scene is committed and alive for the borrow; `ctx` and `rh` are
        // valid, exclusively borrowed and 16-byte aligned (RTCRayHit is align(16)).
        unsafe { sys::rtcIntersect1(scene.raw(), &mut ctx, rh) }
    }

    /// Occlusion of one ray: Embree sets `tfar` to `-inf` when something blocks it.
    pub(crate) fn occluded1(scene: &CommittedScene, ray: &mut sys::RTCRay, coherent: bool) {
        let mut ctx = context(coherent);
        // SAFETY: as in `intersect1`, for an RTCRay.
        unsafe { sys::rtcOccluded1(scene.raw(), &mut ctx, ray) }
    }

    macro_rules! packet_calls {
        ($intersect:ident, $occluded:ident, $sys_i:ident, $sys_o:ident, $rayhit:ty, $ray:ty, $n:literal) => {
            /// Packet query: lanes with `valid == -1` are traced, results left in place.
            pub(crate) fn $intersect(
                scene: &CommittedScene,
                valid: &[i32; $n],
                rh: &mut $rayhit,
                coherent: bool,
            ) {
                let mut ctx = context(coherent);
                // SAFETY: the scene is committed and alive; `valid` and `rh` come from a
                // packet type that aligns both to the packet size (checked at compile
                // time in packet.rs), and `rh` is exclusively borrowed.
                unsafe { sys::$sys_i(valid.as_ptr(), scene.raw(), &mut ctx, rh) }
            }

            /// Packet occlusion: blocked lanes get `tfar = -inf`.
            pub(crate) fn $occluded(
                scene: &CommittedScene,
                valid: &[i32; $n],
                ray: &mut $ray,
                coherent: bool,
            ) {
                let mut ctx = context(coherent);
                // SAFETY: as for the intersection call.
                unsafe { sys::$sys_o(valid.as_ptr(), scene.raw(), &mut ctx, ray) }
            }
        };
    }
    packet_calls!(
        intersect4,
        occluded4,
        rtcIntersect4,
        rtcOccluded4,
        sys::RTCRayHit4,
        sys::RTCRay4,
        4
    );
    packet_calls!(
        intersect8,
        occluded8,
        rtcIntersect8,
        rtcOccluded8,
        sys::RTCRayHit8,
        sys::RTCRay8,
        8
    );
    packet_calls!(
        intersect16,
        occluded16,
        rtcIntersect16,
        rtcOccluded16,
        sys::RTCRayHit16,
        sys::RTCRay16,
        16
    );
}

/// Embree 4: queries take optional argument structs after the ray (null = defaults).
#[cfg(embree_v4)]
mod v4 {
    use super::*;
    use std::ptr;

    fn query_flags(coherent: bool) -> sys::RTCRayQueryFlags {
        if coherent {
            sys::RTC_RAY_QUERY_FLAG_COHERENT
        } else {
            sys::RTC_RAY_QUERY_FLAG_INCOHERENT
        }
    }

    /// `rtcInitIntersectArguments` from `rtcore_scene.h`, plus the coherence flag.
    pub(crate) fn intersect_args(coherent: bool) -> sys::RTCIntersectArguments {
        sys::RTCIntersectArguments {
            flags: query_flags(coherent),
            feature_mask: sys::RTC_FEATURE_FLAG_ALL,
            context: ptr::null_mut(),
            filter: None,
            intersect: None,
            // minWidthDistanceFactor (RTC_MIN_WIDTH builds only): 0 as in the header.
            ..Default::default()
        }
    }

    /// `rtcInitOccludedArguments` from `rtcore_scene.h`, plus the coherence flag.
    pub(crate) fn occluded_args(coherent: bool) -> sys::RTCOccludedArguments {
        sys::RTCOccludedArguments {
            flags: query_flags(coherent),
            feature_mask: sys::RTC_FEATURE_FLAG_ALL,
            context: ptr::null_mut(),
            filter: None,
            occluded: None,
            ..Default::default()
        }
    }

    /// Null for Embree's defaults (incoherent), else a pointer to `storage`.
    fn args_ptr<T>(coherent: bool, storage: &mut T) -> *mut T {
        if coherent {
            storage
        } else {
            ptr::null_mut()
        }
    }

    /// Closest hit of one ray; the result is left in `rh`.
    pub(crate) fn intersect1(scene: &CommittedScene, rh: &mut sys::RTCRayHit, coherent: bool) {
        let mut args = intersect_args(coherent);
        let args = args_ptr(coherent, &mut args);
        // SAFETY: the scene is committed and alive for the borrow; `rh` is valid,
        // exclusively borrowed and 16-byte aligned; `args` is null or points to an
        // initialised RTCIntersectArguments that outlives the call.
        unsafe { sys::rtcIntersect1(scene.raw(), rh, args) }
    }

    /// Occlusion of one ray: Embree sets `tfar` to `-inf` when something blocks it.
    pub(crate) fn occluded1(scene: &CommittedScene, ray: &mut sys::RTCRay, coherent: bool) {
        let mut args = occluded_args(coherent);
        let args = args_ptr(coherent, &mut args);
        // SAFETY: as in `intersect1`, for an RTCRay and RTCOccludedArguments.
        unsafe { sys::rtcOccluded1(scene.raw(), ray, args) }
    }

    macro_rules! packet_calls {
        ($intersect:ident, $occluded:ident, $sys_i:ident, $sys_o:ident, $rayhit:ty, $ray:ty, $n:literal) => {
            /// Packet query: lanes with `valid == -1` are traced, results left in place.
            pub(crate) fn $intersect(
                scene: &CommittedScene,
                valid: &[i32; $n],
                rh: &mut $rayhit,
                coherent: bool,
            ) {
                let mut args = intersect_args(coherent);
                let args = args_ptr(coherent, &mut args);
                // SAFETY: the scene is committed and alive; `valid` and `rh` come from a
                // packet type that aligns both to the packet size (checked at compile
                // time in packet.rs); `rh` is exclusively borrowed; `args` is null or
                // initialised and outlives the call.
                unsafe { sys::$sys_i(valid.as_ptr(), scene.raw(), rh, args) }
            }

            /// Packet occlusion: blocked lanes get `tfar = -inf`.
            pub(crate) fn $occluded(
                scene: &CommittedScene,
                valid: &[i32; $n],
                ray: &mut $ray,
                coherent: bool,
            ) {
                let mut args = occluded_args(coherent);
                let args = args_ptr(coherent, &mut args);
                // SAFETY: as for the intersection call.
                unsafe { sys::$sys_o(valid.as_ptr(), scene.raw(), ray, args) }
            }
        };
    }
    packet_calls!(
        intersect4,
        occluded4,
        rtcIntersect4,
        rtcOccluded4,
        sys::RTCRayHit4,
        sys::RTCRay4,
        4
    );
    packet_calls!(
        intersect8,
        occluded8,
        rtcIntersect8,
        rtcOccluded8,
        sys::RTCRayHit8,
        sys::RTCRay8,
        8
    );
    packet_calls!(
        intersect16,
        occluded16,
        rtcIntersect16,
        rtcOccluded16,
        sys::RTCRayHit16,
        sys::RTCRay16,
        16
    );
}

/// Whether Embree's documented preconditions hold for `r`: finite origin and direction,
/// `0 <= tnear <= tfar` (`tfar` may be infinite). Other rays are reported as misses
/// without reaching Embree.
pub(crate) fn traceable(r: &Ray) -> bool {
    r.org.is_finite() && r.dir.is_finite() && r.tnear >= 0.0 && r.tnear <= r.tfar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(embree_v3)]
    #[test]
    fn context_matches_rtc_init_intersect_context() {
        let ctx = context(false);
        assert_eq!(ctx.flags, sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        assert!(ctx.filter.is_none());
        assert!(ctx.instID.iter().all(|&id| id == INVALID_GEOMETRY_ID));
        assert_eq!(context(true).flags, sys::RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
    }

    #[cfg(embree_v4)]
    #[test]
    fn arguments_match_rtc_init_arguments() {
        let a = intersect_args(false);
        assert_eq!(a.flags, sys::RTC_RAY_QUERY_FLAG_INCOHERENT);
        assert_eq!(a.feature_mask, sys::RTC_FEATURE_FLAG_ALL);
        assert!(a.context.is_null() && a.filter.is_none() && a.intersect.is_none());
        let o = occluded_args(true);
        assert_eq!(o.flags, sys::RTC_RAY_QUERY_FLAG_COHERENT);
        assert_eq!(o.feature_mask, sys::RTC_FEATURE_FLAG_ALL);
        assert!(o.context.is_null() && o.filter.is_none() && o.occluded.is_none());
    }

    #[test]
    fn rays_pass_every_geometry_mask_and_hits_start_invalid() {
        let r = ray(&Ray::segment(Vec3::new(1.0, 2.0, 3.0), Vec3::Z, 0.5, 9.0));
        assert_eq!(r.mask, 0xFFFF_FFFF);
        assert_eq!((r.org_x, r.org_y, r.org_z, r.tnear, r.tfar), (1.0, 2.0, 3.0, 0.5, 9.0));
        let h = empty_hit();
        assert_eq!((h.geomID, h.primID), (INVALID_GEOMETRY_ID, INVALID_GEOMETRY_ID));
        assert!(h.instID.iter().all(|&id| id == INVALID_GEOMETRY_ID));
        assert_eq!(hit_of(&sys::RTCRayHit { ray: r, hit: h }), None);
    }

    #[test]
    fn only_documented_rays_are_traceable() {
        assert!(traceable(&Ray::new(Vec3::ZERO, Vec3::X)));
        assert!(!traceable(&Ray::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0))));
        assert!(!traceable(&Ray::new(Vec3::splat(f32::INFINITY), Vec3::X)));
        assert!(!traceable(&Ray::segment(Vec3::ZERO, Vec3::X, -0.1, 1.0)));
        assert!(!traceable(&Ray::INACTIVE));
        assert!(!traceable(&Ray::segment(Vec3::ZERO, Vec3::X, 0.0, f32::NAN)));
    }
}
