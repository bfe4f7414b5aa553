//! Which corner hits may shape the footprint (docs/algorithms.md, "Footprint", rule 1).
//!
//! A corner counts when it hit the same geometry as the centre and its UV agrees with
//! what the centre's tangent plane predicts for its position: across a UV seam, or on a
//! different chart of the same mesh, the measured UV jumps away from the prediction and
//! the corner is treated as missing instead of exploding the footprint.

use super::jacobian::UvMap;
use super::{CenterSurface, SurfaceSample};

/// Allowed disagreement relative to the predicted UV offset: curvature and neighbouring
/// triangles bend the UV mapping by a fraction of the offset, seams move it by far more.
pub const RELATIVE_TOLERANCE: f64 = 0.5;
/// Absolute slack in UV units for f32 round-off of interpolated UVs.
pub const ABSOLUTE_TOLERANCE: f64 = 1e-6;

/// Whether `corner` is consistent with `center`. When the centre's UV Jacobian is
/// degenerate nothing can be predicted, and a corner on the same geometry with finite
/// values is accepted as measured.
pub fn corner_is_valid(center: &CenterSurface, map: &UvMap, corner: &SurfaceSample) -> bool {
    if corner.geom_id != center.sample.geom_id
        || !corner.uv.is_finite()
        || !corner.position.is_finite()
    {
        return false;
    }
    if map.is_degenerate() {
        return true;
    }
    let c = center.sample.uv.as_dvec2();
    let predicted = map.uv_offset((corner.position - center.sample.position).as_dvec3());
    let measured = corner.uv.as_dvec2() - c;
    let slack = ABSOLUTE_TOLERANCE * (1.0 + c.abs().max_element());
    (measured - predicted).length() <= RELATIVE_TOLERANCE * predicted.length() + slack
}
