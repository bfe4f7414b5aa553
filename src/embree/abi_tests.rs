//! Checks that the bindings agree with the library actually loaded, beyond bindgen's
//! compile-time layout assertions (which compare Rust against the header only).

use super::compat;
use super::sys;
use super::{Device, Scene, SceneOptions, TriangleGeometry};
use crate::ray::Ray;
use glam::Vec3;
use std::mem::{offset_of, size_of};

const GUARD: u32 = 0xA5A5_A5A5;

/// A value followed by guard words: if the library's struct were larger than the
/// header's (e.g. a 96-byte `RTCRayHit` bound as 80 bytes), Embree would write into them.
#[repr(C, align(64))]
struct Guarded<T> {
    inner: T,
    guard: [u32; 64],
}

#[repr(C, align(64))]
struct Mask<const N: usize>([i32; N]);

fn unit_triangle_scene() -> super::CommittedScene {
    let device = Device::new().unwrap();
    let mut scene = Scene::new(&device, SceneOptions::default()).unwrap();
    let g = TriangleGeometry::new(&device, &[Vec3::ZERO, Vec3::X, Vec3::Y], &[[0, 1, 2]]).unwrap();
    scene.attach(g).unwrap();
    scene.commit().unwrap()
}

#[test]
fn ray_hit_layout_matches_embree_conventions() {
    assert_eq!(size_of::<sys::RTCRay>(), 48);
    assert_eq!(offset_of!(sys::RTCRayHit, hit), 48);
    // 80 bytes without instance arrays (Embree 3, 4.0-4.2), 96 with (4.3+ default).
    let size = size_of::<sys::RTCRayHit>();
    assert!(size == 80 || size == 96, "RTCRayHit is {size} bytes");
    if sys::RTC_VERSION_MAJOR == 3 {
        assert_eq!(size, 80);
    }
    assert_eq!(offset_of!(sys::RTCRayHit4, hit), 4 * 48);
    assert_eq!(offset_of!(sys::RTCRayHit8, hit), 8 * 48);
    assert_eq!(offset_of!(sys::RTCRayHit16, hit), 16 * 48);
    // Packets are structure-of-arrays without padding between lanes; the single-ray hit
    // is padded to 16 bytes (40 -> 48 with instance arrays), so no simple multiple holds.
    assert_eq!(size_of::<sys::RTCRayHit16>() % 64, 0);
    assert_eq!(size_of::<sys::RTCRayHit4>() * 4, size_of::<sys::RTCRayHit16>());
}

/// Hit distance 1 up to Embree's rounding: its Pluecker test returns 1 - 2^-24 on some
/// CPUs (AVX2 kernels on AMD EPYC) and exactly 1 on others.
fn near_one(t: f32) -> bool {
    (t - 1.0).abs() <= 4.0 * f32::EPSILON
}

#[test]
fn library_writes_nothing_past_the_single_ray_struct() {
    let scene = unit_triangle_scene();
    let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
    let mut g = Guarded {
        inner: sys::RTCRayHit { ray: compat::ray(&ray), hit: compat::empty_hit() },
        guard: [GUARD; 64],
    };
    compat::intersect1(&scene, &mut g.inner, false);
    assert_eq!(g.inner.hit.geomID, 0);
    assert!(near_one(g.inner.ray.tfar), "{}", g.inner.ray.tfar);
    assert!(g.guard.iter().all(|&w| w == GUARD), "Embree wrote past RTCRayHit");
}

macro_rules! guarded_packet_test {
    ($test:ident, $n:literal, $rayhit:ident, $intersect:ident) => {
        #[test]
        fn $test() {
            let scene = unit_triangle_scene();
            let mut g = Guarded { inner: sys::$rayhit::default(), guard: [GUARD; 64] };
            let valid = Mask::<$n>([-1; $n]);
            for lane in 0..$n {
                let r = &mut g.inner.ray;
                r.org_x[lane] = 0.25;
                r.org_y[lane] = 0.5;
                r.org_z[lane] = 1.0;
                r.dir_z[lane] = -1.0;
                r.tfar[lane] = f32::INFINITY;
                r.mask[lane] = compat::RAY_MASK_ALL;
                g.inner.hit.geomID[lane] = compat::INVALID_GEOMETRY_ID;
                for level in g.inner.hit.instID.iter_mut() {
                    level[lane] = compat::INVALID_GEOMETRY_ID;
                }
            }
            compat::$intersect(&scene, &valid.0, &mut g.inner, true);
            assert_eq!(g.inner.hit.geomID, [0; $n]);
            assert!(g.inner.ray.tfar.iter().all(|&t| near_one(t)), "{:?}", g.inner.ray.tfar);
            assert!(g.guard.iter().all(|&w| w == GUARD), "Embree wrote past the packet");
        }
    };
}
guarded_packet_test!(library_writes_nothing_past_packet4, 4, RTCRayHit4, intersect4);
guarded_packet_test!(library_writes_nothing_past_packet8, 8, RTCRayHit8, intersect8);
guarded_packet_test!(library_writes_nothing_past_packet16, 16, RTCRayHit16, intersect16);
