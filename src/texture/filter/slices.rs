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
//! axis (here the anisotropy rounded to the nearest integer, [`PIECE_ANISOTROPY`]).
//! Here each probe is exact rather than Gaussian: the footprint quad is cut by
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
        let Some(&last) = v.last() else { return (a, c) };
        // Edges (last, first), (first, second), ...: no modulo per vertex.
        let mut p = last;
        for &q in v {
            let cross = p.perp_dot(q);
            a += cross;
            c += (p + q) * cross;
            p = q;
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

impl Slice {
    /// A placeholder for unused slots.
    pub const EMPTY: Self =
        Self { center: DVec2::ZERO, min: DVec2::ZERO, max: DVec2::ZERO, area: 0.0, weight: 0.0 };
}

/// Principal axes of the footprint's parallelogram `{a dx + b dy : a, b in [-1/2, 1/2]}`:
/// the unit major direction and the singular values `(sigma_major, sigma_minor)` of the
/// Jacobian `[dx dy]` (texels per pixel along the longest and shortest direction; for a
/// rectangle they are its side lengths). The direction is the eigenvector of
/// `J J^T = dx dx^T + dy dy^T` (closed form for a symmetric 2x2 matrix, no
/// trigonometry), with a non-negative x component (`(1, 0)` for an isotropic footprint).
pub fn principal_axes(dx: DVec2, dy: DVec2) -> (DVec2, f64, f64) {
    let j = Jacobian::new(dx, dy);
    let (major, minor) = j.singular_values();
    (j.major_direction(), major, minor)
}

/// A footprint's Jacobian `J = [dx dy]` with what every slicing decision reads from
/// `J J^T = [[p, q], [q, r]]`: computed once per lookup.
#[derive(Clone, Copy, Debug)]
pub struct Jacobian {
    dx: DVec2,
    dy: DVec2,
    p: f64,
    q: f64,
    r: f64,
    /// `(p - r) / 2`.
    half_diff: f64,
    /// `sqrt(((p - r) / 2)^2 + q^2)`, the spread of the eigenvalues.
    root: f64,
}

impl Jacobian {
    /// The Gram matrix of `dx, dy` and its eigenvalue spread.
    pub fn new(dx: DVec2, dy: DVec2) -> Self {
        let p = dx.x * dx.x + dy.x * dy.x;
        let r = dx.y * dx.y + dy.y * dy.y;
        let q = dx.x * dx.y + dy.x * dy.y;
        let half_diff = 0.5 * (p - r);
        let root = (half_diff * half_diff + q * q).sqrt();
        Self { dx, dy, p, q, r, half_diff, root }
    }

    /// `(sigma_major, sigma_minor)` as in [`principal_axes`].
    pub fn singular_values(&self) -> (f64, f64) {
        let major = (0.5 * (self.p + self.r) + self.root).max(0.0).sqrt();
        // sigma_1 sigma_2 = |det J|: better conditioned than the smaller eigenvalue.
        let minor = if major > 0.0 { self.dx.perp_dot(self.dy).abs() / major } else { 0.0 };
        (major, minor)
    }

    /// The unit eigenvector of `J J^T`'s larger eigenvalue `l`: `(l - r, q)` or
    /// `(q, l - p)`, whichever avoids cancellation (`l - r = d + root`,
    /// `l - p = root - d` with `d = (p - r) / 2`), with a non-negative x component.
    pub fn major_direction(&self) -> DVec2 {
        let (q, d, root) = (self.q, self.half_diff, self.root);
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

    /// [`surely_one_slice`] of this Jacobian.
    pub fn surely_one_slice(&self, min_width: f64) -> bool {
        let lambda = 0.5 * (self.p + self.r) + self.root;
        let c = RATIO_SLACK / PIECE_ANISOTROPY;
        lambda <= 0.0
            || lambda * c <= self.dx.perp_dot(self.dy).abs()
            || lambda * c * c <= min_width * min_width
    }
}

/// `(sigma_major, sigma_minor)` as in [`principal_axes`], without the direction.
pub fn singular_values(dx: DVec2, dy: DVec2) -> (f64, f64) {
    Jacobian::new(dx, dy).singular_values()
}

/// Slack of [`slice_count`]: a ratio a rounding error above a half integer needs no
/// extra slice.
const RATIO_SLACK: f64 = 1.0 - 1e-3;

/// Largest anisotropy a piece keeps below [`MAX_SLICES`]: the slice count is the
/// footprint's anisotropy rounded to the nearest integer (halves down), so pieces are
/// between 2/3 and 3/2 times as long as wide, rather than rounded up (Feline's
/// `ceil`), which cut a footprint of anisotropy 1.01 in two. 25% fewer boxes on
/// DamagedHelmet; against 256-sample references the error moved by -4% to +2.4% over
/// seven scenes (lower on four, e.g. DamagedHelmet 600x600 0.003936 -> 0.003857,
/// higher on BoomBox, FlightHelmet and the glossy sphere; docs/antialiasing.md).
pub const PIECE_ANISOTROPY: f64 = 1.5;

/// Whether [`slice_count`] of `dx, dy`'s singular values is surely 1 (`false`: compute
/// it), decided on squares: `sigma_major * c <= max(sigma_minor, min_width)` (with
/// `c` the slack over [`PIECE_ANISOTROPY`]) holds iff
/// `lambda c <= |det J|` or `lambda c^2 <= min_width^2`, with `lambda = sigma_major^2`
/// and `sigma_minor = |det J| / sigma_major`. One square root instead of two and a
/// division: most footprints are nearly isotropic.
pub fn surely_one_slice(dx: DVec2, dy: DVec2, min_width: f64) -> bool {
    Jacobian::new(dx, dy).surely_one_slice(min_width)
}

/// How many slices a footprint with these principal extents needs: the anisotropy
/// `sigma_major / max(sigma_minor, min_width)` rounded to the nearest integer (halves
/// down; [`PIECE_ANISOTROPY`]) and clamped to `1..=max_slices`. Widening the minor axis
/// to `min_width` (one texel in the filter) keeps magnified footprints in one piece, as
/// the single box's one-texel minimum does.
pub fn slice_count(major: f64, minor: f64, min_width: f64, max_slices: usize) -> usize {
    // A ratio a rounding error above a half integer needs no extra slice. Footprints
    // come from f32 UVs: a footprint far from the origin can measure 1.5 + 1e-5.
    let ratio = major / minor.max(min_width) * RATIO_SLACK;
    if !ratio.is_finite() || ratio <= PIECE_ANISOTROPY {
        return 1;
    }
    let n = crate::texture::wrap::ceil(ratio - (PIECE_ANISOTROPY - 1.0));
    (n as usize).clamp(1, max_slices.max(1))
}

/// Cuts the quad `corners` into `n` slabs of equal length perpendicular to `dir` and
/// returns the non-empty pieces (at most [`MAX_SLICES`]; `n` is clamped to that).
/// Coordinates are taken relative to the corners' mean, so footprints far from the
/// origin keep their precision. Weights are the pieces' shares of the total area, or
/// equal when the quad has no area (a footprint collapsed onto a line).
pub fn slice_quad(corners: &[DVec2; 4], dir: DVec2, n: usize) -> ([Slice; MAX_SLICES], usize) {
    let mut out = [Slice::EMPTY; MAX_SLICES];
    let len = slice_quad_into(corners, dir, n, &mut out);
    (out, len)
}

/// [`slice_quad`] writing the pieces into `out` (no 16-slot array returned by value:
/// the filter calls this per lookup) and returning how many there are.
///
/// A strictly convex quad (every footprint of a smooth surface) is cut in one sweep:
/// each cut line's chord is found once, walking the quad's two boundary chains from
/// its lowest to its highest vertex along `dir`, and a slab is the chord below, the
/// chain vertices between, and the chord above. Any other quad (non-convex, bow-tie,
/// degenerate) is clipped by the slab's two half-planes (Sutherland-Hodgman). Both give
/// the same pieces up to rounding; a test compares them.
pub fn slice_quad_into(
    corners: &[DVec2; 4],
    dir: DVec2,
    n: usize,
    out: &mut [Slice; MAX_SLICES],
) -> usize {
    slice_with(corners, dir, n, out, true)
}

/// [`slice_quad_into`], optionally without the sweep (for the test comparing the two).
fn slice_with(
    corners: &[DVec2; 4],
    dir: DVec2,
    n: usize,
    out: &mut [Slice; MAX_SLICES],
    sweep: bool,
) -> usize {
    let n = n.clamp(1, MAX_SLICES);
    let origin = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
    let local = corners.map(|c| c - origin);
    let proj = local.map(|c| dir.dot(c));
    let t0 = proj.iter().copied().fold(f64::INFINITY, f64::min);
    let t1 = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let step = (t1 - t0) / n as f64;
    let mut total = 0.0;
    let mut len = 0;
    let mut add = |piece: &Polygon, out: &mut [Slice; MAX_SLICES]| {
        if piece.len < 3 {
            return;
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
    };
    match Sweep::new(&local, &proj, t0, step, n).filter(|_| sweep) {
        Some(mut sweep) => {
            for k in 0..n {
                add(&sweep.next_slab(k), out);
            }
        }
        None => {
            let quad = Polygon::new(&local);
            for k in 0..n {
                let lo = t0 + step * k as f64;
                let mut piece = quad;
                if k > 0 {
                    piece = piece.clip(dir, lo);
                }
                if k + 1 < n {
                    piece = piece.clip(-dir, -(lo + step));
                }
                add(&piece, out);
            }
        }
    }
    // A quad whose area vanishes next to its length is a line: weigh its pieces equally.
    let has_area = total.is_finite() && total > 1e-12 * (t1 - t0) * (t1 - t0);
    for s in &mut out[..len] {
        s.weight = if has_area { s.area / total } else { 1.0 / len as f64 };
    }
    len
}

/// One of a convex quad's two boundary chains from its lowest vertex along the cut
/// direction to its highest (monotone in the projection), walked cut by cut.
#[derive(Clone, Copy)]
struct Chain {
    /// Quad vertex indices along the chain.
    v: [usize; 4],
    /// Index of the last (highest) vertex in `v`.
    last: usize,
    /// The chain edge the walk is on: `v[at]` to `v[at + 1]`.
    at: usize,
}

impl Chain {
    /// Walks to the cut `c` (`None`: to the chain's end): pushes the vertices passed
    /// (projection at most `c`) onto `passed` and returns where the chain crosses `c`
    /// (its last vertex for `None`).
    fn advance(
        &mut self,
        c: Option<f64>,
        pts: &[DVec2; 4],
        t: &[f64; 4],
        passed: &mut Polygon,
    ) -> DVec2 {
        let Some(c) = c else {
            while self.at + 1 < self.last {
                self.at += 1;
                passed.push(pts[self.v[self.at]]);
            }
            self.at = self.last;
            return pts[self.v[self.last]];
        };
        while self.at + 1 < self.last && t[self.v[self.at + 1]] <= c {
            self.at += 1;
            passed.push(pts[self.v[self.at]]);
        }
        let (a, b) = (self.v[self.at], self.v[self.at + 1]);
        // t[a] <= c < t[b] (checked by `Sweep::new` for every cut): the same
        // interpolation as a Sutherland-Hodgman clip of this edge.
        let (da, db) = (t[a] - c, t[b] - c);
        pts[a] + (pts[b] - pts[a]) * (da / (da - db))
    }
}

/// The one-sweep slicer of a strictly convex quad ([`slice_quad_into`]).
struct Sweep<'a> {
    pts: &'a [DVec2; 4],
    t: &'a [f64; 4],
    t0: f64,
    step: f64,
    n: usize,
    /// The chain that runs forward through the vertex order, and the backward one.
    fwd: Chain,
    bwd: Chain,
    /// Where each chain crossed the previous cut (both at the lowest vertex at first).
    fwd_at: DVec2,
    bwd_at: DVec2,
}

impl<'a> Sweep<'a> {
    /// `None` unless the quad is strictly convex and every cut lies strictly between
    /// its lowest and its highest vertex (so each cut crosses each chain once).
    fn new(pts: &'a [DVec2; 4], t: &'a [f64; 4], t0: f64, step: f64, n: usize) -> Option<Self> {
        let e = [pts[1] - pts[0], pts[2] - pts[1], pts[3] - pts[2], pts[0] - pts[3]];
        let turn =
            [e[0].perp_dot(e[1]), e[1].perp_dot(e[2]), e[2].perp_dot(e[3]), e[3].perp_dot(e[0])];
        if !(turn.iter().all(|&x| x > 0.0) || turn.iter().all(|&x| x < 0.0)) {
            return None;
        }
        let (mut lo, mut hi) = (0, 0);
        for k in 1..4 {
            if t[k] < t[lo] {
                lo = k;
            }
            if t[k] > t[hi] {
                hi = k;
            }
        }
        let (first, last_cut) = (t0 + step, t0 + step * (n - 1) as f64);
        if lo == hi || !(n == 1 || (first > t[lo] && last_cut < t[hi])) {
            return None;
        }
        let forward = (hi + 4 - lo) % 4;
        let mut fwd = Chain { v: [0; 4], last: forward, at: 0 };
        let mut bwd = Chain { v: [0; 4], last: 4 - forward, at: 0 };
        for j in 0..=forward {
            fwd.v[j] = (lo + j) % 4;
        }
        for j in 0..=4 - forward {
            bwd.v[j] = (lo + 4 - j) % 4;
        }
        let start = pts[lo];
        Some(Self { pts, t, t0, step, n, fwd, bwd, fwd_at: start, bwd_at: start })
    }

    /// Slab `k` (called for `k = 0, 1, ...` in order) as a polygon: the lower chord,
    /// the forward chain up to the upper chord, the upper chord, the backward chain
    /// back down.
    fn next_slab(&mut self, k: usize) -> Polygon {
        let cut = (k + 1 < self.n).then(|| self.t0 + self.step * (k + 1) as f64);
        let mut piece = Polygon { v: [DVec2::ZERO; 8], len: 0 };
        piece.push(self.fwd_at);
        let fwd_next = self.fwd.advance(cut, self.pts, self.t, &mut piece);
        piece.push(fwd_next);
        let mut back = Polygon { v: [DVec2::ZERO; 8], len: 0 };
        let bwd_next = self.bwd.advance(cut, self.pts, self.t, &mut back);
        // At the top both chains end in the highest vertex; at the bottom they start in
        // the lowest: push those once.
        if cut.is_some() {
            piece.push(bwd_next);
        }
        for &p in back.vertices().iter().rev() {
            piece.push(p);
        }
        if k > 0 {
            piece.push(self.bwd_at);
        }
        self.fwd_at = fwd_next;
        self.bwd_at = bwd_next;
        piece
    }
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
    fn slice_count_rounds_to_nearest_clamps_and_respects_the_minimum_width() {
        assert_eq!(slice_count(4.0, 1.0, 1.0, 16), 4);
        assert_eq!(slice_count(4.0 + 1e-12, 1.0, 1.0, 16), 4);
        assert_eq!(slice_count(1.01, 1.0, 1.0, 16), 1);
        assert_eq!(slice_count(1.5 + 1e-5, 1.0, 1.0, 16), 1);
        assert_eq!(slice_count(1.6, 1.0, 1.0, 16), 2);
        assert_eq!(slice_count(4.5, 1.0, 1.0, 16), 4);
        assert_eq!(slice_count(4.6, 1.0, 1.0, 16), 5);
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
    fn the_convex_sweep_gives_the_clipped_pieces() {
        // Random convex quads (both orientations, near-degenerate aspect ratios), cut
        // along random directions: the sweep and the half-plane clipping agree.
        let mut x = 0x2545_F491u32;
        let mut rnd = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            f64::from(x) / f64::from(u32::MAX)
        };
        let mut swept = 0;
        for case in 0..400 {
            let c = DVec2::new(rnd() * 4096.0, rnd() * 4096.0);
            let (a, b) = (rnd() * 6.3, rnd() * 6.3);
            let dx = DVec2::new(a.cos(), a.sin()) * (0.5 + 60.0 * rnd());
            let dy = DVec2::new(b.cos(), b.sin()) * (0.5 + 8.0 * rnd());
            // A parallelogram with its corners moved a little: convex, not symmetric.
            let mut q = [-dx - dy, dx - dy, dx + dy, dy - dx].map(|p| c + 0.5 * p);
            for p in &mut q {
                *p += DVec2::new(rnd() - 0.5, rnd() - 0.5) * 0.3 * dy.length().min(dx.length());
            }
            if case % 2 == 1 {
                q.reverse();
            }
            let d = DVec2::new(rnd() - 0.5, rnd() - 0.5).normalize();
            let n = 2 + case % 15;
            let (mut fast, mut slow) = ([Slice::EMPTY; MAX_SLICES], [Slice::EMPTY; MAX_SLICES]);
            let lf = slice_with(&q, d, n, &mut fast, true);
            let ls = slice_with(&q, d, n, &mut slow, false);
            assert_eq!(lf, ls, "case {case}");
            let o = 0.25 * (q[0] + q[1] + q[2] + q[3]);
            let local = q.map(|p| p - o);
            let proj = local.map(|p| d.dot(p));
            let t0 = proj.iter().copied().fold(f64::INFINITY, f64::min);
            let t1 = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            swept += usize::from(Sweep::new(&local, &proj, t0, (t1 - t0) / n as f64, n).is_some());
            let scale = (dx.length() + dy.length()) * 1e-12;
            for (f, s) in fast[..lf].iter().zip(&slow[..ls]) {
                assert!((f.center - s.center).length() < scale, "case {case}: {f:?} {s:?}");
                assert!((f.min - s.min).length() < scale && (f.max - s.max).length() < scale);
                assert!((f.area - s.area).abs() <= 1e-9 * f.area.max(1.0), "case {case}");
                assert!((f.weight - s.weight).abs() < 1e-12, "case {case}");
            }
        }
        assert!(swept > 350, "most quads take the sweep: {swept}");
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
