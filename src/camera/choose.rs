//! Which camera renders a scene: the one decision `render`, `bench` and `info` share.
//!
//! [`choose_camera`] takes a [`CameraRequest`] and returns the [`Camera`] at its final
//! resolution, in this order:
//!
//! 1. an explicit aim: [`Aim::LookAt`] (`--look-from X,Y,Z --look-at X,Y,Z [--up X,Y,Z]`)
//!    or [`Aim::Orbit`] (`--orbit AZIMUTH,ELEVATION[,DISTANCE]` around the centre of the
//!    scene's bounds);
//! 2. a camera of the file, by index or name ([`Aim::File`], `--camera`), or the first
//!    one ([`Aim::Auto`]);
//! 3. for a file without cameras, the default view: an orbit at azimuth
//!    [`DEFAULT_AZIMUTH_DEG`] and elevation [`DEFAULT_ELEVATION_DEG`] (a three-quarter
//!    view from above, so no axis-aligned flat model is ever seen edge-on) framing the
//!    bounds exactly.
//!
//! Orbit angles: azimuth 0 looks from +Z (glTF's front) towards -Z, azimuth 90 from +X;
//! elevation 90 looks straight down. The eye direction from the target is
//! `(cos(el) sin(az), sin(el), cos(el) cos(az))`, and the camera's up is the derivative
//! of that direction with respect to elevation, `(-sin(el) sin(az), cos(el),
//! -sin(el) cos(az))`: perpendicular to the view at every angle (no degenerate pole) and
//! world +Y at elevation 0.
//!
//! Exact framing: with the camera basis (right `r`, up `u`, forward `f`) aimed at the
//! box centre `c` from distance `D`, a corner `p` with offsets `x = (p - c).r`,
//! `y = (p - c).u`, `z = (p - c).f` lies at depth `D + z` and projects inside the image
//! when `|x| <= tan(fov_x / 2) (D + z)` and `|y| <= tan(fov_y / 2) (D + z)`. The smallest
//! `D` satisfying both for all eight corners is
//! `max over corners of max(|x| / tan(fov_x / 2), |y| / tan(fov_y / 2)) - z`: the box
//! touches the image border and nothing of it is cut.
//!
//! Generated cameras are perspective with [`DEFAULT_YFOV_DEG`] unless `--fov` says
//! otherwise, near plane 0 and no far plane.

use super::{camera_aspect, resolve_resolution, Camera, CameraModel};
use crate::scene::{Aabb, Projection, Scene, SceneCamera};
use glam::{Mat4, Vec3};

/// Vertical field of view of generated cameras, in degrees.
pub const DEFAULT_YFOV_DEG: f32 = 45.0;
/// Azimuth of the default view, in degrees (between the front, +Z, and the right, +X).
pub const DEFAULT_AZIMUTH_DEG: f32 = 45.0;
/// Elevation of the default view above the horizontal, in degrees.
pub const DEFAULT_ELEVATION_DEG: f32 = 30.0;
/// Widest vertical field of view rays are built for, in radians (177.6 degrees): the
/// image plane's half height `tan(yfov / 2)` grows without bound towards pi.
pub const MAX_YFOV: f32 = 3.1;
/// Narrowest vertical field of view, in radians.
pub const MIN_YFOV: f32 = 1e-4;
/// Aspect ratio (width / height) when neither the flags nor the camera fix one.
pub const DEFAULT_ASPECT: f32 = 16.0 / 9.0;

/// Where the camera comes from.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Aim {
    /// The file's first camera, else the default view.
    #[default]
    Auto,
    /// A camera of the file by index (`"0"`) or name.
    File(String),
    /// A perspective camera at `from` looking at `at`, with `up` the image's up.
    LookAt {
        /// Eye position.
        from: Vec3,
        /// Point at the image centre.
        at: Vec3,
        /// Up direction (projected perpendicular to the view).
        up: Vec3,
    },
    /// A perspective camera on a sphere around the scene bounds' centre.
    Orbit {
        /// Degrees around +Y, 0 = from +Z.
        azimuth_deg: f32,
        /// Degrees above the horizontal plane.
        elevation_deg: f32,
        /// Distance from the centre; `None`: frame the bounds exactly.
        distance: Option<f32>,
    },
}

/// What the caller asks for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraRequest {
    /// Which camera.
    pub aim: Aim,
    /// Vertical field of view in degrees, overriding the default or a perspective file
    /// camera's (an orthographic camera has none to override).
    pub yfov_deg: Option<f32>,
    /// Image width (see [`resolve_resolution`]).
    pub width: Option<u32>,
    /// Image height.
    pub height: Option<u32>,
}

/// The chosen camera.
#[derive(Clone, Debug)]
pub struct ChosenCamera {
    /// The camera at its final resolution.
    pub camera: Camera,
    /// A name for messages and metadata: the file camera's name, or what made it.
    pub name: String,
    /// Whether it is a camera of the file.
    pub from_file: bool,
    /// Things the user should know (a field of view that had to be clamped).
    pub warnings: Vec<String>,
}

/// Requests that cannot be met.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// `--camera N` beyond the file's cameras.
    #[error("camera {index} does not exist ({count} cameras in {scene})")]
    NoSuchIndex {
        /// Requested index.
        index: usize,
        /// Cameras in the file.
        count: usize,
        /// The scene.
        scene: String,
    },
    /// `--camera NAME` matches no camera.
    #[error("no camera named '{name}' in {scene} (cameras: {names})")]
    NoSuchName {
        /// Requested name.
        name: String,
        /// The file's camera names.
        names: String,
        /// The scene.
        scene: String,
    },
    /// Aim parameters that give no view.
    #[error("{0}")]
    BadAim(String),
    /// A field of view outside (0, 180) degrees.
    #[error("--fov {0} must be between 0 and 180 degrees (exclusive)")]
    BadFov(f32),
    /// `--fov` with an orthographic camera.
    #[error("camera '{0}' is orthographic: it has no field of view to override")]
    OrthographicFov(String),
}

/// The camera `request` asks for in `scene`.
pub fn choose_camera(scene: &Scene, request: &CameraRequest) -> Result<ChosenCamera, CameraError> {
    let yfov = match request.yfov_deg {
        Some(d) if d.is_finite() && d > 0.0 && d < 180.0 => Some(d.to_radians()),
        Some(d) => return Err(CameraError::BadFov(d)),
        None => None,
    };
    let generated_yfov = yfov.unwrap_or(DEFAULT_YFOV_DEG.to_radians()).clamp(MIN_YFOV, MAX_YFOV);
    let file_camera = match &request.aim {
        Aim::Auto => scene.cameras.first(),
        Aim::File(selector) => Some(find_file_camera(scene, selector)?),
        Aim::LookAt { .. } | Aim::Orbit { .. } => None,
    };
    if let Some(c) = file_camera {
        let aspect = camera_aspect(c).unwrap_or(DEFAULT_ASPECT);
        let (width, height) = resolve_resolution(request.width, request.height, aspect);
        let mut c = c.clone();
        let mut warnings = Vec::new();
        match &mut c.projection {
            Projection::Perspective { yfov: file_yfov, .. } => {
                if let Some(y) = yfov {
                    *file_yfov = y;
                }
                let (usable, warning) = usable_yfov(*file_yfov);
                if let Some(w) = warning {
                    warnings.push(format!("camera '{}': {w}", c.name));
                }
                *file_yfov = usable;
            }
            Projection::Orthographic { .. } if yfov.is_some() => {
                return Err(CameraError::OrthographicFov(c.name));
            }
            Projection::Orthographic { .. } => {}
        }
        return Ok(ChosenCamera {
            camera: Camera::from_scene(&c, width, height),
            name: c.name,
            from_file: true,
            warnings,
        });
    }
    let (width, height) = resolve_resolution(request.width, request.height, DEFAULT_ASPECT);
    let aspect = width as f32 / height as f32;
    let tan_y = (0.5 * generated_yfov).tan();
    let bounds = framed_bounds(&scene.bounds);
    let (camera_to_world, name) = match request.aim {
        Aim::LookAt { from, at, up } => (look_at(from, at, up)?, "look-at".to_string()),
        Aim::Orbit { azimuth_deg, elevation_deg, distance } => {
            if !(azimuth_deg.is_finite() && elevation_deg.is_finite()) {
                return Err(CameraError::BadAim("--orbit angles must be finite".into()));
            }
            if distance.is_some_and(|d| !(d.is_finite() && d > 0.0)) {
                return Err(CameraError::BadAim("--orbit distance must be positive".into()));
            }
            let m = orbit(&bounds, azimuth_deg, elevation_deg, distance, tan_y, aspect);
            (m, format!("orbit {azimuth_deg},{elevation_deg}"))
        }
        Aim::Auto | Aim::File(_) => {
            let m = orbit(&bounds, DEFAULT_AZIMUTH_DEG, DEFAULT_ELEVATION_DEG, None, tan_y, aspect);
            (m, "default view (three-quarter, from above)".to_string())
        }
    };
    let model = CameraModel::Perspective { tan_half_fov_y: tan_y };
    Ok(ChosenCamera {
        camera: Camera::new(model, camera_to_world, width, height, 0.0, f32::INFINITY),
        name,
        from_file: false,
        warnings: Vec::new(),
    })
}

/// The camera of [`Aim::Auto`] at `width` x `height`: the file's first camera, else the
/// default view (what `bench` and the criterion benches trace).
pub fn default_camera(scene: &Scene, width: u32, height: u32) -> Camera {
    let request =
        CameraRequest { width: Some(width), height: Some(height), ..CameraRequest::default() };
    match choose_camera(scene, &request) {
        Ok(c) => c.camera,
        // Auto without --fov cannot fail; keep a view of the bounds regardless.
        Err(_) => {
            let tan_y = (0.5 * DEFAULT_YFOV_DEG.to_radians()).tan();
            let aspect = width.max(1) as f32 / height.max(1) as f32;
            let m = orbit(
                &framed_bounds(&scene.bounds),
                DEFAULT_AZIMUTH_DEG,
                DEFAULT_ELEVATION_DEG,
                None,
                tan_y,
                aspect,
            );
            Camera::new(
                CameraModel::Perspective { tan_half_fov_y: tan_y },
                m,
                width,
                height,
                0.0,
                f32::INFINITY,
            )
        }
    }
}

/// A perspective field of view rays can be built for, and a warning when `yfov` had
/// to be clamped into [`MIN_YFOV`, `MAX_YFOV`].
pub fn usable_yfov(yfov: f32) -> (f32, Option<String>) {
    if !yfov.is_finite() {
        let d = DEFAULT_YFOV_DEG.to_radians();
        return (d, Some(format!("yfov {yfov} is not finite; using {DEFAULT_YFOV_DEG} degrees")));
    }
    let clamped = yfov.clamp(MIN_YFOV, MAX_YFOV);
    let warning = (clamped != yfov).then(|| {
        format!(
            "yfov {yfov} rad ({:.1} degrees) is outside the {MIN_YFOV}..{MAX_YFOV} rad this \
             renderer supports; using {clamped} rad ({:.1} degrees)",
            yfov.to_degrees(),
            clamped.to_degrees()
        )
    });
    (clamped, warning)
}

fn find_file_camera<'s>(scene: &'s Scene, selector: &str) -> Result<&'s SceneCamera, CameraError> {
    if let Ok(index) = selector.parse::<usize>() {
        return scene.cameras.get(index).ok_or_else(|| CameraError::NoSuchIndex {
            index,
            count: scene.cameras.len(),
            scene: scene.source.clone(),
        });
    }
    scene.camera(Some(selector)).ok_or_else(|| {
        let names: Vec<&str> = scene.cameras.iter().map(|c| c.name.as_str()).collect();
        CameraError::NoSuchName {
            name: selector.to_owned(),
            names: if names.is_empty() { "none".into() } else { names.join(", ") },
            scene: scene.source.clone(),
        }
    })
}

/// The bounds to frame: the scene's, or a unit box at the origin for an empty scene.
fn framed_bounds(bounds: &Aabb) -> Aabb {
    if bounds.is_empty() || !bounds.diagonal().is_finite() {
        Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) }
    } else {
        *bounds
    }
}

/// Camera-to-world of an eye at `eye` looking along unit `forward` with unit `up`
/// (perpendicular to `forward`): glTF's convention, the camera looks down its -Z.
fn basis(eye: Vec3, forward: Vec3, up: Vec3) -> Mat4 {
    let right = forward.cross(up);
    Mat4::from_cols(right.extend(0.0), up.extend(0.0), (-forward).extend(0.0), eye.extend(1.0))
}

fn look_at(from: Vec3, at: Vec3, up: Vec3) -> Result<Mat4, CameraError> {
    if !(from.is_finite() && at.is_finite() && up.is_finite()) {
        return Err(CameraError::BadAim("--look-from, --look-at and --up must be finite".into()));
    }
    let forward = (at - from).try_normalize().ok_or_else(|| {
        CameraError::BadAim("--look-from and --look-at are the same point".into())
    })?;
    let up = (up - forward * up.dot(forward)).try_normalize().ok_or_else(|| {
        CameraError::BadAim("--up is parallel to the view direction (or zero)".into())
    })?;
    Ok(basis(from, forward, up))
}

/// Camera-to-world of the orbit camera (see the module doc for angles and framing).
fn orbit(
    bounds: &Aabb,
    azimuth_deg: f32,
    elevation_deg: f32,
    distance: Option<f32>,
    tan_half_y: f32,
    aspect: f32,
) -> Mat4 {
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    let to_eye = Vec3::new(ce * sa, se, ce * ca);
    let forward = -to_eye;
    let up = Vec3::new(-se * sa, ce, -se * ca);
    let center = bounds.center();
    let d = distance.unwrap_or_else(|| {
        let right = forward.cross(up);
        let (tx, ty) = (tan_half_y * aspect, tan_half_y);
        let mut d = 0.0f32;
        let mut behind = f32::NEG_INFINITY;
        for i in 0..8 {
            let p = Vec3::new(
                if i & 1 == 0 { bounds.min.x } else { bounds.max.x },
                if i & 2 == 0 { bounds.min.y } else { bounds.max.y },
                if i & 4 == 0 { bounds.min.z } else { bounds.max.z },
            );
            let q = p - center;
            let (x, y, z) = (q.dot(right), q.dot(up), q.dot(forward));
            d = d.max((x.abs() / tx).max(y.abs() / ty) - z);
            behind = behind.max(-z);
        }
        // A box of zero extent (one point) still needs the eye outside it.
        d.max(behind + 1e-3 * (1.0 + 0.5 * bounds.diagonal()))
    });
    basis(center + to_eye * d, forward, up)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn scene_with_bounds(min: Vec3, max: Vec3) -> Scene {
        Scene { bounds: Aabb { min, max }, source: "test".into(), ..Scene::default() }
    }

    /// Raster position of world point `p` (inverse of `Camera::ray`, derived from the
    /// pinhole model: ndc = camera-space (x, y) / depth / (tan_x, tan_y)).
    fn project(c: &Camera, p: Vec3) -> Vec2 {
        let q = c.world_to_camera().transform_point3(p);
        let CameraModel::Perspective { tan_half_fov_y: ty } = c.model else { panic!() };
        let tx = ty * c.width as f32 / c.height as f32;
        let ndc = Vec2::new(q.x / -q.z / tx, q.y / -q.z / ty);
        Vec2::new((ndc.x + 1.0) * 0.5 * c.width as f32, (1.0 - ndc.y) * 0.5 * c.height as f32)
    }

    fn corners(b: &Aabb) -> Vec<Vec3> {
        (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                )
            })
            .collect()
    }

    #[test]
    fn default_view_frames_the_bounds_exactly() {
        for (min, max, w, h) in [
            (Vec3::new(-1.0, -2.0, -3.0), Vec3::new(3.0, 2.0, 1.0), 64, 36),
            (Vec3::new(0.0, 0.0, 0.0), Vec3::new(10.0, 0.1, 10.0), 40, 80),
            (Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), 100, 100),
        ] {
            let scene = scene_with_bounds(min, max);
            let req = CameraRequest { width: Some(w), height: Some(h), ..Default::default() };
            let chosen = choose_camera(&scene, &req).unwrap();
            assert!(!chosen.from_file);
            let c = &chosen.camera;
            let px: Vec<Vec2> = corners(&scene.bounds).iter().map(|&p| project(c, p)).collect();
            let lo = px.iter().fold(Vec2::splat(f32::INFINITY), |a, &p| a.min(p));
            let hi = px.iter().fold(Vec2::splat(f32::NEG_INFINITY), |a, &p| a.max(p));
            let eps = 1e-3 * w.max(h) as f32;
            // Inside the image...
            assert!(lo.cmpge(Vec2::splat(-eps)).all(), "{lo} for {min} {max}");
            assert!(hi.cmple(Vec2::new(w as f32, h as f32) + eps).all(), "{hi}");
            // ...and touching its border on at least one side: exactly framed.
            let touch =
                [lo.x, lo.y, w as f32 - hi.x, h as f32 - hi.y].iter().any(|m| m.abs() < eps);
            assert!(touch, "not tight: {lo} {hi} in {w}x{h}");
            // The centre ray goes through the bounds' centre.
            let r = c.ray(Vec2::new(w as f32, h as f32) * 0.5);
            let to_center = scene.bounds.center() - r.org;
            assert!(to_center.normalize().dot(r.dir.normalize()) > 1.0 - 1e-5);
        }
    }

    #[test]
    fn default_view_sees_every_axis_aligned_plane_at_an_angle() {
        // Three-quarter view from above: the view direction has a sizeable component
        // along every axis, so a flat model lying in any axis plane is never edge-on.
        let scene = scene_with_bounds(Vec3::splat(-1.0), Vec3::splat(1.0));
        let c = default_camera(&scene, 32, 32);
        let f = c.forward();
        let (az, el) = (DEFAULT_AZIMUTH_DEG.to_radians(), DEFAULT_ELEVATION_DEG.to_radians());
        let expect = -Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
        assert!((f - expect).length() < 1e-5, "{f}");
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            assert!(f.dot(axis).abs() > 0.45, "{f} nearly edge-on to the plane normal {axis}");
        }
        // Looking down: the top of the image is farther away than the bottom.
        assert!(
            f.y < 0.0 && c.ray(Vec2::new(16.0, 0.0)).dir.y > c.ray(Vec2::new(16.0, 32.0)).dir.y
        );
    }

    #[test]
    fn orbit_angles_and_distance() {
        let scene = scene_with_bounds(Vec3::splat(-1.0), Vec3::splat(1.0));
        let at = |az, el, d| {
            let aim = Aim::Orbit { azimuth_deg: az, elevation_deg: el, distance: d };
            let req =
                CameraRequest { aim, width: Some(10), height: Some(10), ..Default::default() };
            choose_camera(&scene, &req).unwrap().camera
        };
        let front = at(0.0, 0.0, Some(5.0));
        assert!((front.ray(Vec2::splat(5.0)).org - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5);
        let right = at(90.0, 0.0, Some(5.0));
        assert!((right.ray(Vec2::splat(5.0)).org - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-5);
        // Straight down: well defined (up is the derivative direction, here -Z).
        let top = at(0.0, 90.0, Some(3.0));
        assert!((top.forward() + Vec3::Y).length() < 1e-5);
        assert!(top.ray(Vec2::splat(5.0)).org.distance(Vec3::new(0.0, 3.0, 0.0)) < 1e-5);
        // A framed cube seen from the front: its nearest face (z = 1) at distance d - 1
        // spans exactly the image height: (d - 1) tan(22.5 deg) = 1.
        let framed = at(0.0, 0.0, None);
        let d = framed.ray(Vec2::splat(5.0)).org.z;
        let want = 1.0 + 1.0 / (0.5 * DEFAULT_YFOV_DEG.to_radians()).tan();
        assert!((d - want).abs() < 1e-4, "{d} vs {want}");
    }

    #[test]
    fn look_at_puts_the_target_in_the_centre_with_up_up() {
        let scene = scene_with_bounds(Vec3::ZERO, Vec3::ONE);
        let aim = Aim::LookAt { from: Vec3::new(4.0, 3.0, 2.0), at: Vec3::ONE, up: Vec3::Y };
        let req = CameraRequest { aim, yfov_deg: Some(30.0), width: Some(20), height: Some(10) };
        let c = choose_camera(&scene, &req).unwrap().camera;
        let centre = project(&c, Vec3::ONE);
        assert!((centre - Vec2::new(10.0, 5.0)).length() < 1e-3, "{centre}");
        assert!(project(&c, Vec3::new(1.0, 2.0, 1.0)).y < 5.0, "+Y is up in the image");
        let CameraModel::Perspective { tan_half_fov_y } = c.model else { panic!() };
        assert!((tan_half_fov_y - 15f32.to_radians().tan()).abs() < 1e-6);
        for bad in [
            Aim::LookAt { from: Vec3::ONE, at: Vec3::ONE, up: Vec3::Y },
            Aim::LookAt { from: Vec3::ZERO, at: Vec3::Y, up: Vec3::Y },
        ] {
            let req = CameraRequest { aim: bad, ..Default::default() };
            assert!(matches!(choose_camera(&scene, &req), Err(CameraError::BadAim(_))));
        }
    }

    #[test]
    fn file_cameras_by_index_and_name_and_wide_yfov_warns() {
        let mut scene = scene_with_bounds(Vec3::ZERO, Vec3::ONE);
        let cam = |name: &str, yfov| SceneCamera {
            name: name.into(),
            projection: Projection::Perspective {
                yfov,
                aspect_ratio: Some(2.0),
                znear: 0.1,
                zfar: None,
            },
            camera_to_world: Mat4::IDENTITY,
        };
        scene.cameras = vec![cam("a", 0.5), cam("wide", 3.12)];
        let pick = |aim| choose_camera(&scene, &CameraRequest { aim, ..Default::default() });
        let first = pick(Aim::Auto).unwrap();
        assert_eq!((first.name.as_str(), first.camera.width, first.camera.height), ("a", 640, 320));
        assert!(first.warnings.is_empty());
        let wide = pick(Aim::File("wide".into())).unwrap();
        assert_eq!(wide.warnings.len(), 1, "{:?}", wide.warnings);
        assert!(wide.warnings[0].contains("3.12"), "{}", wide.warnings[0]);
        let CameraModel::Perspective { tan_half_fov_y } = wide.camera.model else { panic!() };
        assert_eq!(tan_half_fov_y, (0.5 * MAX_YFOV).tan());
        assert_eq!(pick(Aim::File("1".into())).unwrap().name, "wide");
        assert!(matches!(pick(Aim::File("2".into())), Err(CameraError::NoSuchIndex { .. })));
        assert!(matches!(pick(Aim::File("b".into())), Err(CameraError::NoSuchName { .. })));
        let fov = CameraRequest { yfov_deg: Some(200.0), ..Default::default() };
        assert!(matches!(choose_camera(&scene, &fov), Err(CameraError::BadFov(_))));
    }
}
