//! The footprint of one pixel from its 5-ray bundle: measured corners where they are
//! trustworthy, reduced reconstructions where they are not (docs/algorithms.md, "Footprint").

use super::jacobian::{UvMap, MAX_UV_OFFSET};
use super::tangent_plane::Plane;
use super::validity::corner_is_valid;
use super::{BundleCase, CameraSpread, CenterSurface, SurfaceSample, UvFootprint};
use crate::ray::Ray;
use glam::{DVec2, Vec2};

/// See [`super::from_bundle`].
pub fn footprint(
    rays: &[Ray; 5],
    center: &CenterSurface,
    corners: &[Option<SurfaceSample>; 4],
    spread: CameraSpread,
) -> UvFootprint {
    let c_uv = center.sample.uv;
    if !c_uv.is_finite() || !center.sample.position.is_finite() {
        // Nothing to measure from: a point footprint at a finite UV.
        let uv = if c_uv.is_finite() { c_uv } else { Vec2::ZERO };
        return UvFootprint { center: uv, corners: [uv; 4], case: BundleCase::CameraApprox };
    }
    let map = UvMap::new(center.dpdu, center.dpdv);
    let c = c_uv.as_dvec2();
    let good: [Option<DVec2>; 4] = std::array::from_fn(|k| {
        corners[k].filter(|s| corner_is_valid(center, &map, s)).map(|s| s.uv.as_dvec2())
    });
    let count = good.iter().flatten().count();
    let mut uv = [c; 4];
    let case = match count {
        4 => {
            for k in 0..4 {
                uv[k] = good[k].unwrap_or(c);
            }
            BundleCase::FourCorners
        }
        3 => {
            // The missing corner completes the parallelogram of the other three:
            // c_k = c_{k-1} + c_{k+1} - c_{k+2}.
            let miss = good.iter().position(Option::is_none).unwrap_or(0);
            for k in 0..4 {
                uv[k] = good[k].unwrap_or(c);
            }
            let at = |d: usize| uv[(miss + d) % 4];
            uv[miss] = at(3) + at(1) - at(2);
            BundleCase::ThreeCorners
        }
        2 if adjacent_pair(&good).is_some() => {
            // Two neighbours k, k+1: the opposite corners are their mirror images
            // through the centre (corner k + 2 is opposite corner k).
            let k = adjacent_pair(&good).unwrap_or(0);
            let (a, b) = (good[k].unwrap_or(c), good[(k + 1) % 4].unwrap_or(c));
            uv[k] = a;
            uv[(k + 1) % 4] = b;
            uv[(k + 2) % 4] = 2.0 * c - a;
            uv[(k + 3) % 4] = 2.0 * c - b;
            BundleCase::TwoCorners
        }
        _ => {
            // Diagonal pairs say nothing about the other two corners, and one or no good
            // corner says nothing at all: intersect the missing rays with the plane.
            let plane = Plane::new(rays, center, &map, spread);
            let mut camera = false;
            for k in 0..4 {
                uv[k] = match good[k] {
                    Some(g) => g,
                    None => {
                        let r = plane.corner(rays, k);
                        camera |= r.camera;
                        r.uv
                    }
                };
            }
            if camera {
                BundleCase::CameraApprox
            } else {
                BundleCase::TangentPlane
            }
        }
    };
    UvFootprint { center: c_uv, corners: uv.map(|p| finite_near(p, c)), case }
}

/// `Some(k)` when exactly corners `k` and `k + 1` (cyclically) are the good ones.
fn adjacent_pair(good: &[Option<DVec2>; 4]) -> Option<usize> {
    (0..4).find(|&k| good[k].is_some() && good[(k + 1) % 4].is_some())
}

/// The corner as f32, limited to [`MAX_UV_OFFSET`] from the centre; non-finite values
/// (impossible by construction, kept as a last guard) fall back to the centre.
fn finite_near(p: DVec2, c: DVec2) -> Vec2 {
    let off = (p - c).clamp(DVec2::splat(-MAX_UV_OFFSET), DVec2::splat(MAX_UV_OFFSET));
    let q = (c + off).as_vec2();
    if q.is_finite() {
        q
    } else {
        c.as_vec2()
    }
}
