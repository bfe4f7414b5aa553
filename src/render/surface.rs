//! Interpolating an instance's vertex attributes at a hit (barycentrics from [`Hit`]).
//!
//! The triangle's vertices and attributes are taken to world space vertex by vertex
//! through the instance's placement ([`crate::scene::Object`]), then interpolated: the
//! same arithmetic as a world-space copy of the mesh, so instancing does not change the
//! image beyond float noise (and a flat scene's identity placement changes nothing).

use crate::footprint::{triangle_dpdu_dpdv, CenterSurface, SurfaceSample};
use crate::ray::Hit;
use crate::scene::Object;
use glam::{Vec2, Vec3, Vec4};

/// Everything the shader needs about one hit point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Geometry (mesh) id.
    pub geom_id: u32,
    /// Instance id (which placement of the mesh; equals `geom_id` in a flat scene).
    pub inst_id: u32,
    /// Triangle id.
    pub prim_id: u32,
    /// World-space position (interpolated from the vertices, not `org + t dir`,
    /// which loses precision far from the origin).
    pub position: Vec3,
    /// Unit geometric normal of the triangle's front face in world space.
    pub ng: Vec3,
    /// Unit interpolated shading normal (`ng` where the normals degenerate).
    pub n: Vec3,
    /// Interpolated tangent with handedness, when the mesh has tangents.
    pub tangent: Option<Vec4>,
    /// TEXCOORD_0 and TEXCOORD_1 at the hit.
    pub uv: [Option<Vec2>; 2],
    /// Per UV set: the triangle's world-space `dP/du`, `dP/dv` (zero when the UV mapping
    /// is degenerate).
    pub dpduv: [Option<(Vec3, Vec3)>; 2],
    /// COLOR_0 (white without one).
    pub color: Vec4,
}

fn lerp3<T>(a: [T; 3], w: [f32; 3]) -> T
where
    T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T> + Copy,
{
    a[0] * w[0] + a[1] * w[1] + a[2] * w[2]
}

fn attr<T: Copy>(values: &[T], t: [usize; 3]) -> Option<[T; 3]> {
    Some([*values.get(t[0])?, *values.get(t[1])?, *values.get(t[2])?])
}

fn weights(hit: &Hit) -> [f32; 3] {
    [1.0 - hit.u - hit.v, hit.u, hit.v]
}

/// Interpolates instance `obj` at `hit`; `None` when the hit's triangle is not in the
/// mesh.
pub fn interpolate(obj: &Object<'_>, hit: &Hit) -> Option<SurfacePoint> {
    let t = obj.indices(hit.prim_id)?;
    let w = weights(hit);
    let p = obj.positions(t);
    let position = lerp3(p, w);
    let ng = geometric_normal(obj, hit, p);
    let n = vertex_normal(obj, t, w).unwrap_or(ng);
    let tangent = obj.tangents(t).map(|ts| {
        let v = lerp3([ts[0].truncate(), ts[1].truncate(), ts[2].truncate()], w);
        v.extend(if ts[0].w < 0.0 { -1.0 } else { 1.0 })
    });
    let [(uv0, d0), (uv1, d1)] = [0, 1].map(|set| uv_set(obj, t, p, w, set));
    let (uv, dpduv) = ([uv0, uv1], [d0, d1]);
    let color = obj.colors.as_ref().and_then(|c| attr(c, t)).map_or(Vec4::ONE, |c| lerp3(c, w));
    Some(SurfacePoint {
        geom_id: hit.geom_id,
        inst_id: hit.inst_id,
        prim_id: hit.prim_id,
        position,
        ng,
        n,
        tangent,
        uv,
        dpduv,
        color,
    })
}

/// World position and unit front-face normal at `hit`, as [`interpolate`] gives them
/// (bit for bit), without the rest of the surface: all that a shadow test reads of an
/// opaque blocker or of the point it starts from. `None` as for [`interpolate`].
pub fn position_and_face_normal(obj: &Object<'_>, hit: &Hit) -> Option<(Vec3, Vec3)> {
    let t = obj.indices(hit.prim_id)?;
    let p = obj.positions(t);
    Some((lerp3(p, weights(hit)), geometric_normal(obj, hit, p)))
}

/// UV set `set` of triangle `t` (world vertices `p`) at weights `w`, with the
/// triangle's `dP/du`, `dP/dv`; `None`s without that set.
fn uv_set(
    obj: &Object<'_>,
    t: [usize; 3],
    p: [Vec3; 3],
    w: [f32; 3],
    set: usize,
) -> (Option<Vec2>, Option<(Vec3, Vec3)>) {
    match obj.texcoords[set].as_ref().and_then(|tc| attr(tc, t)) {
        Some(tc) => (Some(lerp3(tc, w)), Some(triangle_dpdu_dpdv(p, tc))),
        None => (None, None),
    }
}

/// What edge detection reads of a hit ([`edge_point`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgePoint {
    /// As [`SurfacePoint::position`].
    pub position: Vec3,
    /// As [`SurfacePoint::ng`].
    pub ng: Vec3,
    /// As [`SurfacePoint::n`].
    pub n: Vec3,
    /// UV set 0 at the hit.
    pub uv: Option<Vec2>,
    /// UV set 0's `dP/du`, `dP/dv`.
    pub dpduv: Option<(Vec3, Vec3)>,
}

/// [`interpolate`]'s position, normals and UV set 0 with its tangents at `hit` (bit for
/// bit), without tangents, colours or UV set 1: what antialiasing's edge tests read of
/// every point of its lattice (most of which are never shaded).
pub fn edge_point(obj: &Object<'_>, hit: &Hit) -> Option<EdgePoint> {
    let t = obj.indices(hit.prim_id)?;
    let w = weights(hit);
    let p = obj.positions(t);
    let ng = geometric_normal(obj, hit, p);
    let n = vertex_normal(obj, t, w).unwrap_or(ng);
    let (uv, dpduv) = uv_set(obj, t, p, w, 0);
    Some(EdgePoint { position: lerp3(p, w), ng, n, uv, dpduv })
}

/// Unit front-face normal of the triangle with world vertices `p` (the hit's own
/// normal where the triangle degenerates).
fn geometric_normal(obj: &Object<'_>, hit: &Hit, p: [Vec3; 3]) -> Vec3 {
    let ng = obj.face_normal(p).normalize_or_zero();
    if ng == Vec3::ZERO {
        hit.ng.normalize_or(Vec3::Z)
    } else {
        ng
    }
}

/// Unit interpolated vertex normal of triangle `t` at weights `w` (`None` without
/// normals or where they cancel).
fn vertex_normal(obj: &Object<'_>, t: [usize; 3], w: [f32; 3]) -> Option<Vec3> {
    obj.normals(t)
        .map(|n| lerp3(n, w).normalize_or_zero())
        .filter(|n| *n != Vec3::ZERO && n.is_finite())
}

/// The shading normal [`interpolate`] gives at `hit` (bit for bit), without the
/// rest of the surface: for the corners of a bundle, whose normals are all that
/// specular antialiasing reads.
pub fn shading_normal(obj: &Object<'_>, hit: &Hit) -> Option<Vec3> {
    let t = obj.indices(hit.prim_id)?;
    vertex_normal(obj, t, weights(hit))
        .or_else(|| Some(geometric_normal(obj, hit, obj.positions(t))))
}

/// The footprint view of a corner ray's hit for UV set `set`: `None` when the triangle
/// or UV set is missing. The sample's object id is the instance.
pub fn corner_sample(obj: &Object<'_>, hit: &Hit, set: usize) -> Option<SurfaceSample> {
    let t = obj.indices(hit.prim_id)?;
    let w = weights(hit);
    let tc = attr(obj.texcoords.get(set)?.as_ref()?, t)?;
    let p = obj.positions(t);
    Some(SurfaceSample {
        geom_id: hit.inst_id,
        prim_id: hit.prim_id,
        position: lerp3(p, w),
        uv: lerp3(tc, w),
    })
}

/// The footprint's view of a hit: instance `inst_id` (the footprint's object id),
/// triangle, position, geometric normal, and one UV set with its tangents (`None`
/// without them). Shared by [`SurfacePoint::center_surface`] and the refiner's compact
/// lattice points.
pub(crate) fn center_surface(
    inst_id: u32,
    prim_id: u32,
    position: Vec3,
    ng: Vec3,
    uv: Option<Vec2>,
    dpduv: Option<(Vec3, Vec3)>,
) -> Option<CenterSurface> {
    let (uv, (dpdu, dpdv)) = (uv?, dpduv?);
    let sample = SurfaceSample { geom_id: inst_id, prim_id, position, uv };
    Some(CenterSurface { sample, normal: ng, dpdu, dpdv })
}

impl SurfacePoint {
    /// The centre-hit description the footprint needs, for UV set `set`.
    pub fn center_surface(&self, set: usize) -> Option<CenterSurface> {
        center_surface(
            self.inst_id,
            self.prim_id,
            self.position,
            self.ng,
            self.uv[set],
            self.dpduv[set],
        )
    }

    /// A tangent for normal mapping: the mesh's, else one built from `dP/du` of UV set
    /// `set` with handedness from the UV orientation (glTF's bitangent points towards
    /// decreasing v, the image's "up").
    pub fn tangent_for(&self, set: usize) -> Option<Vec4> {
        if self.tangent.is_some() {
            return self.tangent;
        }
        let (dpdu, dpdv) = self.dpduv.get(set).copied().flatten()?;
        if dpdu == Vec3::ZERO {
            return None;
        }
        let w = if self.n.cross(dpdu).dot(dpdv) > 0.0 { -1.0 } else { 1.0 };
        Some(dpdu.extend(w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Mesh, Placement};

    fn quad() -> Mesh {
        Mesh {
            name: "quad".into(),
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(2.0, 2.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            texcoords: [
                Some(vec![
                    Vec2::new(0.0, 1.0),
                    Vec2::new(1.0, 1.0),
                    Vec2::new(1.0, 0.0),
                    Vec2::new(0.0, 0.0),
                ]),
                None,
            ],
            indices: vec![[0, 1, 2], [0, 2, 3]],
            ..Mesh::default()
        }
    }

    #[test]
    fn interpolates_position_uv_and_derivatives() {
        let mesh = quad();
        let m = Object { mesh: &mesh, placement: &Placement::IDENTITY };
        let hit = Hit { t: 1.0, geom_id: 0, inst_id: 0, prim_id: 0, u: 0.25, v: 0.5, ng: Vec3::Z };
        let s = interpolate(&m, &hit).unwrap();
        assert_eq!(s.position, Vec3::new(1.5, 1.0, 0.0));
        assert_eq!(s.uv[0], Some(Vec2::new(0.75, 0.5)));
        assert_eq!(s.ng, Vec3::Z);
        let (dpdu, dpdv) = s.dpduv[0].unwrap();
        assert_eq!((dpdu, dpdv), (Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, -2.0, 0.0)));
        assert_eq!(s.uv[1], None);
        // v runs down the image: the fallback tangent is right-handed.
        assert_eq!(s.tangent_for(0), Some(Vec4::new(2.0, 0.0, 0.0, 1.0)));
        let c = corner_sample(&m, &hit, 0).unwrap();
        assert_eq!((c.position, c.uv), (s.position, Vec2::new(0.75, 0.5)));
        assert!(corner_sample(&m, &hit, 1).is_none());
        assert_eq!(shading_normal(&m, &hit), Some(s.n));
        let e = edge_point(&m, &hit).unwrap();
        assert_eq!(
            (e.position, e.ng, e.n, e.uv, e.dpduv),
            (s.position, s.ng, s.n, s.uv[0], s.dpduv[0])
        );
        assert!(edge_point(&m, &Hit { prim_id: 7, ..hit }).is_none());
        let bad = Hit { prim_id: 7, ..hit };
        assert!(interpolate(&m, &bad).is_none());
        assert!(shading_normal(&m, &bad).is_none());
        // Without vertex normals: the face normal, as `interpolate` has it.
        let flat = Mesh { normals: Vec::new(), ..quad() };
        let f = Object { mesh: &flat, placement: &Placement::IDENTITY };
        assert_eq!(shading_normal(&f, &hit), Some(Vec3::Z));
        assert_eq!(interpolate(&f, &hit).map(|s| s.n), Some(Vec3::Z));
    }

    #[test]
    fn degenerate_uvs_give_zero_derivatives() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert_eq!(triangle_dpdu_dpdv(p, [Vec2::ONE; 3]), (Vec3::ZERO, Vec3::ZERO));
    }
}
