//! Cutting a long footprint into short pieces along its major axis, so that each piece
//! is well described by one axis-aligned box (the anisotropic SAT filter, `super::sat`).
//!
//! An axis-aligned box fits a footprint only when the footprint is roughly axis-aligned
//! or roughly square; a long footprint lying diagonally to the texture axes has a square
//! bounding box, and any box derived from it averages over texels far off the footprint
//! (Heckbert 1986, "Survey of Texture Mapping", notes this limit of rectangle-based
//! prefiltering such as Crow's summed-area tables for oblique footprints). The fix follows the multi-probe idea of Feline
//! (McCormack, Perry, Farkas and Jouppi, "Feline: Fast Elliptical Lines for Anisotropic
//! Texture Mapping", SIGGRAPH 1999): place `N = ceil(anisotropy)` probes along the major
//! axis. Here each probe is exact rather than Gaussian: the footprint quad is cut by
//! `N - 1` lines perpendicular to its major axis into slabs of equal length; each slab is
//! a convex piece of the quad (Sutherland and Hodgman 1974 clipping against the slab's two
//! half-planes: at most six vertices, no recursion) with its own area and centroid.

use glam::DVec2;

/// Largest number of pieces a footprint is cut into. Beyond an anisotropy of 16 the
/// pieces get longer than they are wide (each still keeps its exact area and position).
pub const MAX_SLICES: usize = 16;

/// A convex polygon of at most eight vertices (a quad clipped by two lines has six).
#[derive(Clone, Copy, Debug)]
struct Polygon {
    v: [DVec2; 8],
    len: usize,
}

impl Polygon {
    fn new(points: &[DVec2]) -> Self {
        let mut p = Self { v: [DVec2::ZERO; 8], len: 0 };
        for &q in points.iter().take(8) {
            p.push(q);
        }
        p
    }

    fn push(&mut self, q: DVec2) {
        if self.len < self.v.len() {
            self.v[self.len] = q;
            self.len += 1;
        }
    }

    fn vertices(&self) -> &[DVec2] {
        &self.v[..self.len]
    }

    /// The part where `dir . p >= offset` (one Sutherland-Hodgman pass).
    fn clip(&self, dir: DVec2, offset: f64) -> Self {
        let mut out = Self { v: [DVec2::ZERO; 8], len: 0 };
        let v = self.vertices();
        for (i, &a) in v.iter().enumerate() {
            let b = v[(i + 1) % v.len()];
            let (da, db) = (dir.dot(a) - offset, dir.dot(b) - offset);
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                // The edge crosses the line; da != db here, so the division is safe.
                out.push(a + (b - a) * (da / (da - db)));
            }
        }
        out
    }

    /// Signed area (shoelace) and the area-weighted centroid sum.
    fn moments(&self) -> (f64, DVec2) {
        let v = self.vertices();
        let (mut a, mut c) = (0.0, DVec2::ZERO);
        for (i, &p) in v.iter().enumerate() {
            let q = v[(i + 1) % v.len()];
            let cross = p.perp_dot(q);
            a += cross;
            c += (p + q) * cross;
        }
        // Centroid = c / (3 a) with a the doubled area (standard polygon centroid).
        (0.5 * a, c / 3.0)
    }

    fn bounds(&self) -> (DVec2, DVec2) {
        let v = self.vertices();
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for &p in v {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }
}

/// One piece of a footprint: where it lies and how much of the footprint it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// Centroid (the bounding box's centre for a piece without area).
    pub center: DVec2,
    /// Lower corner of the piece's bounding box.
    pub min: DVec2,
    /// Upper corner of the piece's bounding box.
    pub max: DVec2,
    /// Area in texels (0 for a footprint without area).
    pub area: f64,
    /// Share of the footprint (the weights of all slices sum to 1).
    pub weight: f64,
}

/// Principal axes of the footprint's parallelogram `{a dx + b dy : a, b in [-1/2, 1/2]}`:
/// the unit major direction and the singular values `(sigma_major, sigma_minor)` of the
/// Jacobian `[dx dy]` (texels per pixel along the longest and shortest direction; for a
/// rectangle they are its side lengths). The direction is the eigenvector of
/// `J J^T = dx dx^T + dy dy^T` (closed form for a symmetric 2x2 matrix, no
/// trigonometry), with a non-negative x component (`(1, 0)` for an isotropic footprint).
pub fn principal_axes(dx: DVec2, dy: DVec2) -> (DVec2, f64, f64) {
    let (major, minor) = singular_values(dx, dy);
    (major_direction(dx, dy), major, minor)
}

/// The entries `(p, q, r)` of `J J^T = [[p, q], [q, r]]`, half the difference of its
/// diagonal and the root `sqrt(((p - r) / 2)^2 + q^2)` of its eigenvalues' spread.
fn gram(dx: DVec2, dy: DVec2) -> (f64, f64, f64, f64, f64) {
    let p = dx.x * dx.x + dy.x * dy.x;
    let r = dx.y * dx.y + dy.y * dy.y;
    let q = dx.x * dx.y + dy.x * dy.y;
    let half_diff = 0.5 * (p - r);
    let root = (half_diff * half_diff + q * q).sqrt();
    (p, q, r, half_diff, root)
}

/// `(sigma_major, sigma_minor)` as in [`principal_axes`], without the direction.
pub fn singular_values(dx: DVec2, dy: DVec2) -> (f64, f64) {
    let (p, _, r, _, root) = gram(dx, dy);
    let major = (0.5 * (p + r) + root).max(0.0).sqrt();
    // sigma_1 sigma_2 = |det J|: better conditioned than the smaller eigenvalue.
    let minor = if major > 0.0 { dx.perp_dot(dy).abs() / major } else { 0.0 };
    (major, minor)
}

/// The unit eigenvector of `J J^T`'s larger eigenvalue `l`: `(l - r, q)` or
/// `(q, l - p)`, whichever avoids cancellation (`l - r = d + root`, `l - p = root - d`
/// with `d = (p - r) / 2`).
fn major_direction(dx: DVec2, dy: DVec2) -> DVec2 {
    let (_, q, _, d, root) = gram(dx, dy);
    let v = if d >= 0.0 { DVec2::new(d + root, q) } else { DVec2::new(q, root - d) };
    let len = v.length();
    if len.is_nan() || len <= 0.0 {
        return DVec2::X;
    }
    let v = v / len;
    if v.x < 0.0 || (v.x == 0.0 && v.y < 0.0) {
        -v
    } else {
        v
    }
}

/// Slack of [`slice_count`]: a ratio a rounding error above an integer needs no extra
/// slice.
const RATIO_SLACK: f64 = 1.0 - 1e-3;

/// Whether [`slice_count`] of `dx, dy`'s singular values is surely 1 (`false`: compute
/// it), decided on squares: `sigma_major * c <= max(sigma_minor, min_width)` holds iff
/// `lambda c <= |det J|` or `lambda c^2 <= min_width^2`, with `lambda = sigma_major^2`
/// and `sigma_minor = |det J| / sigma_major`. One square root instead of two and a
/// division: most footprints are nearly isotropic.
pub fn surely_one_slice(dx: DVec2, dy: DVec2, min_width: f64) -> bool {
    let (p, _, r, _, root) = gram(dx, dy);
    let lambda = 0.5 * (p + r) + root;
    let c = RATIO_SLACK;
    lambda <= 0.0 || lambda * c <= dx.perp_dot(dy).abs() || lambda * c * c <= min_width * min_width
}

/// How many slices a footprint with these principal extents needs: the anisotropy
/// `sigma_major / max(sigma_minor, min_width)`, rounded up and clamped to
/// `1..=max_slices`. Widening the minor axis to `min_width` (one texel in the filter)
/// keeps magnified footprints in one piece, as the single box's one-texel minimum does.
pub fn slice_count(major: f64, minor: f64, min_width: f64, max_slices: usize) -> usize {
    let ratio = major / minor.max(min_width);
    if !ratio.is_finite() || ratio <= 1.0 {
        return 1;
    }
    // A ratio a rounding error above an integer needs no extra slice. Footprints come
    // from f32 UVs: an isotropic one far from the origin can measure 1 + 1e-5.
    let n = crate::texture::wrap::ceil(ratio * RATIO_SLACK);
    (n as usize).clamp(1, max_slices.max(1))
}

/// Cuts the quad `corners` into `n` slabs of equal length perpendicular to `dir` and
/// returns the non-empty pieces (at most [`MAX_SLICES`]; `n` is clamped to that).
/// Coordinates are taken relative to the corners' mean, so footprints far from the
/// origin keep their precision. Weights are the pieces' shares of the total area, or
/// equal when the quad has no area (a footprint collapsed onto a line).
pub fn slice_quad(corners: &[DVec2; 4], dir: DVec2, n: usize) -> ([Slice; MAX_SLICES], usize) {
    let empty =
        Slice { center: DVec2::ZERO, min: DVec2::ZERO, max: DVec2::ZERO, area: 0.0, weight: 0.0 };
    let mut out = [empty; MAX_SLICES];
    let n = n.clamp(1, MAX_SLICES);
    let origin = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
    let local = corners.map(|c| c - origin);
    let quad = Polygon::new(&local);
    let proj = local.map(|c| dir.dot(c));
    let t0 = proj.iter().copied().fold(f64::INFINITY, f64::min);
    let t1 = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let step = (t1 - t0) / n as f64;
    let mut len = 0;
    let mut total = 0.0;
    for k in 0..n {
        let lo = t0 + step * k as f64;
        let mut piece = quad;
        if k > 0 {
            piece = piece.clip(dir, lo);
        }
        if k + 1 < n {
            piece = piece.clip(-dir, -(lo + step));
        }
        if piece.len < 3 {
            continue;
        }
        let (signed, moment) = piece.moments();
        let (min, max) = piece.bounds();
        let area = signed.abs();
        let center = if area > 0.0 { moment / (2.0 * signed) } else { 0.5 * (min + max) };
        out[len] = Slice {
            center: center + origin,
            min: min + origin,
            max: max + origin,
            area,
            weight: 0.0,
        };
        total += area;
        len += 1;
    }
    // A quad whose area vanishes next to its length is a line: weigh its pieces equally.
    let has_area = total.is_finite() && total > 1e-12 * (t1 - t0) * (t1 - t0);
    for s in &mut out[..len] {
        s.weight = if has_area { s.area / total } else { 1.0 / len as f64 };
    }
    (out, len)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(w: f64, h: f64) -> [DVec2; 4] {
        [DVec2::new(0.0, 0.0), DVec2::new(w, 0.0), DVec2::new(w, h), DVec2::new(0.0, h)]
    }

    #[test]
    fn principal_axes_of_a_rotated_rectangle() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let dx = DVec2::new(c, s) * 8.0;
        let dy = DVec2::new(-s, c) * 2.0;
        let (dir, major, minor) = principal_axes(dx, dy);
        assert!((major - 8.0).abs() < 1e-12 && (minor - 2.0).abs() < 1e-12);
        assert!((dir.dot(DVec2::new(c, s)).abs() - 1.0).abs() < 1e-12);
        // The roles of dx and dy do not matter.
        let (dir2, major2, _) = principal_axes(dy, dx);
        assert!((major2 - 8.0).abs() < 1e-12 && (dir2.dot(dir).abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn slice_count_rounds_up_clamps_and_respects_the_minimum_width() {
        assert_eq!(slice_count(4.0, 1.0, 1.0, 16), 4);
        assert_eq!(slice_count(4.0 + 1e-12, 1.0, 1.0, 16), 4);
        assert_eq!(slice_count(1.0 + 1e-5, 1.0, 1.0, 16), 1);
        assert_eq!(slice_count(1.01, 1.0, 1.0, 16), 2);
        assert_eq!(slice_count(4.5, 1.0, 1.0, 16), 5);
        assert_eq!(slice_count(100.0, 1.0, 1.0, 16), 16);
        assert_eq!(slice_count(0.9, 0.01, 1.0, 16), 1);
        assert_eq!(slice_count(8.0, 0.01, 1.0, 16), 8);
        assert_eq!(slice_count(8.0, 0.0, 0.0, 16), 1);
        assert_eq!(slice_count(f64::NAN, 1.0, 1.0, 16), 1);
    }

    #[test]
    fn slices_of_a_rectangle_tile_it() {
        let (s, n) = slice_quad(&rect(8.0, 2.0), DVec2::X, 4);
        assert_eq!(n, 4);
        for (k, sl) in s[..n].iter().enumerate() {
            let x0 = 2.0 * k as f64;
            assert!((sl.min - DVec2::new(x0, 0.0)).length() < 1e-12);
            assert!((sl.max - DVec2::new(x0 + 2.0, 2.0)).length() < 1e-12);
            assert!((sl.center - DVec2::new(x0 + 1.0, 1.0)).length() < 1e-12);
            assert!((sl.area - 4.0).abs() < 1e-12 && (sl.weight - 0.25).abs() < 1e-12);
        }
    }

    #[test]
    fn slices_of_a_trapezoid_keep_its_area_and_centroid() {
        let q = [
            DVec2::new(0.0, 0.0),
            DVec2::new(9.0, 1.0),
            DVec2::new(9.0, 4.0),
            DVec2::new(0.0, 2.0),
        ];
        let (s, n) = slice_quad(&q, DVec2::new(1.0, 0.2).normalize(), 5);
        assert_eq!(n, 5);
        let area: f64 = s[..n].iter().map(|s| s.area).sum();
        assert!((area - Polygon::new(&q).moments().0.abs()).abs() < 1e-9);
        let (a, m) = Polygon::new(&q).moments();
        let centroid = m / (2.0 * a);
        let c: DVec2 = s[..n].iter().map(|s| s.center * s.weight).sum();
        assert!((c - centroid).length() < 1e-9);
    }

    #[test]
    fn a_line_footprint_gets_equal_weights_and_finite_centres() {
        let line = [DVec2::ZERO, DVec2::new(5.0, 5.0), DVec2::new(5.0, 5.0), DVec2::ZERO];
        let (s, n) = slice_quad(&line, DVec2::new(1.0, 1.0).normalize(), 5);
        assert!((1..=5).contains(&n));
        assert!((s[..n].iter().map(|s| s.weight).sum::<f64>() - 1.0).abs() < 1e-12);
        for sl in &s[..n] {
            assert!(sl.center.is_finite() && sl.weight.is_finite());
        }
    }
}
