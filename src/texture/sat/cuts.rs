//! The fast query: a box lying inside one period of the texture on both axes (the common
//! case: UVs in `[0, 1]`). Each axis becomes four table columns ("cuts") `i0 <= i0 + 1 <=
//! i1 <= i1 + 1` around the box's edges `x0 = i0 + f0`, `x1 = i1 + f1`, and three
//! intervals between them with weights `1 - f0`, `1`, `f1` (the partly covered first
//! texel, the fully covered middle, the partly covered last texel). The box's integral
//! is `sum over p, q of wx_p wy_q cell(p, q)`, where `cell(p, q)` is the sum of the texels
//! in the integer box between cuts `p, p + 1` and `q, q + 1`: four table reads combined
//! by *integer* differences. The integer cells are exact (also with wrapping `u32`
//! tables, see [`super`]), so f64 only appears in the nine weighted products. Unused cuts
//! repeat the last one (empty intervals, weight 0), so the kernel is branch-free.

use super::super::wrap::{floor_index, wrap_index};
use super::super::WrapMode;
use super::MIN_RELATIVE_EXTENT;

/// One axis of a box inside one period: four table indices, the weights of the three
/// intervals between them, and the box's length (1 for a point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Cuts {
    pub idx: [u32; 4],
    pub w: [f64; 3],
    pub extent: f64,
}

impl Cuts {
    /// Texels between the first and the last cut.
    pub fn span(&self) -> u64 {
        u64::from(self.idx[3] - self.idx[0])
    }

    /// The texel `k` with weight 1 (the limit of a vanishing box).
    fn point(k: u32) -> Self {
        Self { idx: [k, k + 1, k + 1, k + 1], w: [1.0, 0.0, 0.0], extent: 1.0 }
    }

    /// `[lo, hi)` with `0 <= lo < hi <= n`.
    fn interval(lo: f64, hi: f64, n: u32) -> Self {
        let extent = hi - lo;
        // 0 <= lo < hi <= n: truncation is floor, and floor(lo) <= n - 1 (the min
        // guards rounding).
        let i0 = (lo as u32).min(n - 1);
        let i1 = (hi as u32).clamp(i0, n);
        if i1 == i0 {
            return Self { w: [extent, 0.0, 0.0], extent, ..Self::point(i0) };
        }
        let f0 = lo - f64::from(i0);
        let f1 = hi - f64::from(i1);
        // f1 == 0 leaves the last texel uncovered; its cut would be column i1 + 1,
        // possibly n + 1, so the last cut repeats i1 instead.
        let last = if f1 > 0.0 { i1 + 1 } else { i1 };
        Self { idx: [i0, i0 + 1, i1, last], w: [1.0 - f0, 1.0, f1], extent }
    }
}

/// Coordinates beyond this magnitude go to the general path (the fast one relies on
/// exact period shifts and i64 conversions).
const FAR: f64 = 1_099_511_627_776.0; // 2^40

/// `floor(x)` for `|x| < 2^41` (the truncation fits i64 exactly).
#[inline(always)]
fn floor_near(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The cuts of `[x0, x1)` (either order) on an axis of `n` texels when the box lies
/// inside one period of the wrapped texture, else `None` (the general path). Points
/// (extents within round-off of zero) become the texel under them, as in the general
/// path.
#[inline(always)]
pub(super) fn axis(x0: f64, x1: f64, n: u32, nf: f64, inv: f64, mode: WrapMode) -> Option<Cuts> {
    let (lo, hi) = if x0 <= x1 { (x0, x1) } else { (x1, x0) };
    // NaN, infinite and far coordinates take the general path, which sanitizes them.
    if !(lo >= -FAR && hi <= FAR) {
        return None;
    }
    if hi - lo <= MIN_RELATIVE_EXTENT * lo.abs().max(hi.abs()).max(1.0) {
        return Some(Cuts::point(wrap_index(floor_index(0.5 * (lo + hi)), n, mode)));
    }
    // Shifting by whole periods is exact: |x| <= 2^40 and the result is a multiple of
    // x's ulp smaller in magnitude than x. The period count uses `inv = 1 / n`; should
    // rounding make it off by one, the shifted box is not inside [0, n] and the general
    // path takes it.
    let inside = |l: f64, h: f64| (l >= 0.0 && h <= nf).then(|| Cuts::interval(l, h, n));
    match mode {
        WrapMode::Repeat => {
            let q = floor_near(lo * inv) * nf;
            inside(lo - q, hi - q)
        }
        WrapMode::MirroredRepeat => {
            let p = 2.0 * nf;
            let q = floor_near(lo * (0.5 * inv)) * p;
            let (l, h) = (lo - q, hi - q);
            // The second half of a period is the image mirrored: the integral over
            // [l, h) there is the integral over [2n - h, 2n - l) of the image (exact
            // subtractions: Sterbenz, both operands within a factor 2).
            inside(l, h).or_else(|| if l >= nf { inside(p - h, p - l) } else { None })
        }
        WrapMode::ClampToEdge => inside(lo, hi),
    }
}

/// A table cell read for the kernel: integer cells subtract with wrapping.
pub(super) trait Prefix: Copy {
    fn zero() -> Self;
    fn sub(self, lower: Self) -> Self;
    fn to_f64(self) -> f64;
}

impl Prefix for u32 {
    fn zero() -> Self {
        0
    }
    fn sub(self, lower: Self) -> Self {
        self.wrapping_sub(lower)
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Prefix for u64 {
    fn zero() -> Self {
        0
    }
    fn sub(self, lower: Self) -> Self {
        self.wrapping_sub(lower)
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl Prefix for f64 {
    fn zero() -> Self {
        0.0
    }
    fn sub(self, lower: Self) -> Self {
        self - lower
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// `sum over p, q of wx_p wy_q cell(p, q)` per channel, with `read(i, j)` the table's
/// `C` channels at column `i`, row `j`.
#[inline(always)]
pub(super) fn integral<P: Prefix, const C: usize>(
    cx: &Cuts,
    cy: &Cuts,
    read: impl Fn(u32, u32) -> [P; C],
) -> [f64; C] {
    // Plain loops (no `array::from_fn`, which does not inline here): per cut row, the
    // three interval differences along x; per pair of rows, their difference is a cell.
    let mut prev = [[P::zero(); C]; 3];
    let mut acc = [0.0f64; C];
    for b in 0..4 {
        let row = [
            read(cx.idx[0], cy.idx[b]),
            read(cx.idx[1], cy.idx[b]),
            read(cx.idx[2], cy.idx[b]),
            read(cx.idx[3], cy.idx[b]),
        ];
        let mut diff = [[P::zero(); C]; 3];
        for p in 0..3 {
            for k in 0..C {
                diff[p][k] = row[p + 1][k].sub(row[p][k]);
            }
        }
        if b > 0 {
            let wy = cy.w[b - 1];
            for p in 0..3 {
                let w = wy * cx.w[p];
                for k in 0..C {
                    acc[k] += w * diff[p][k].sub(prev[p][k]).to_f64();
                }
            }
        }
        prev = diff;
    }
    acc
}

/// Four table lanes: a cell's channels (and, for fewer than four, whatever follows;
/// those lanes are computed and ignored).
type Lanes = [u32; 4];

/// The four lanes at column `i` of `row` (`C` channels per cell; the table's padding
/// keeps the read in range at the last cell).
#[inline(always)]
fn lanes<const C: usize>(row: &[u32], i: u32) -> Lanes {
    let o = i as usize * C;
    let mut v = [0u32; 4];
    v.copy_from_slice(&row[o..o + 4]);
    v
}

#[inline(always)]
fn lanes_sub(a: Lanes, b: Lanes) -> Lanes {
    [
        a[0].wrapping_sub(b[0]),
        a[1].wrapping_sub(b[1]),
        a[2].wrapping_sub(b[2]),
        a[3].wrapping_sub(b[3]),
    ]
}

/// [`integral`] for a wrapping `u32` table whose box sums stay below `2^32` (below
/// `2^31` when `SMALL`), all channels of a cell at once as four lanes: the integer
/// cells are four-lane wrapping differences, and the weighted sum is taken per row of
/// cells (`wy_q * sum over p of wx_p cell(p, q)`), two f64 lanes per instruction on
/// baseline x86-64. Lanes `C..4` hold garbage.
#[inline(always)]
pub(super) fn integral_lanes<const C: usize, const SMALL: bool>(
    s: &[u32],
    stride: usize,
    cx: &Cuts,
    cy: &Cuts,
) -> [f64; 4] {
    let to_f64 = |v: Lanes| -> [f64; 4] {
        if SMALL {
            // Below 2^31 by the caller's bound: exact through i32 (one SIMD conversion).
            [
                f64::from(v[0] as i32),
                f64::from(v[1] as i32),
                f64::from(v[2] as i32),
                f64::from(v[3] as i32),
            ]
        } else {
            [f64::from(v[0]), f64::from(v[1]), f64::from(v[2]), f64::from(v[3])]
        }
    };
    let mut acc = [0.0f64; 4];
    let mut prev = [[0u32; 4]; 3];
    for b in 0..4 {
        let row = &s[cy.idx[b] as usize * stride..];
        let c = [
            lanes::<C>(row, cx.idx[0]),
            lanes::<C>(row, cx.idx[1]),
            lanes::<C>(row, cx.idx[2]),
            lanes::<C>(row, cx.idx[3]),
        ];
        let d = [lanes_sub(c[1], c[0]), lanes_sub(c[2], c[1]), lanes_sub(c[3], c[2])];
        if b > 0 {
            let mut t = [0.0f64; 4];
            for p in 0..3 {
                let cell = to_f64(lanes_sub(d[p], prev[p]));
                for k in 0..4 {
                    t[k] += cx.w[p] * cell[k];
                }
            }
            let wy = cy.w[b - 1];
            for k in 0..4 {
                acc[k] += wy * t[k];
            }
        }
        prev = d;
    }
    acc
}
