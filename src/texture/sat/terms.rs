//! The general query: any box under any wrap mode, however many periods it spans. Each
//! axis's wrapped 1-D prefix `F_w(x)` is written as a short linear combination of table
//! columns (REPEAT: `q F(W) + F(r)`; MIRRORED_REPEAT: period `2W` with the mirrored half
//! `2F(W) - F(2W - r)`; CLAMP_TO_EDGE: linear extension of the edge texels), so the box
//! costs a fixed number of table reads: no clipping, no recursion. The reads are exact
//! prefixes converted to f64 ([`super::SummedAreaTable`] reconstructs them).

use super::super::wrap::{floor, floor_index, wrap_index};
use super::super::WrapMode;
use super::{sanitize, MIN_RELATIVE_EXTENT};

/// Up to this many (column, weight) terms describe one axis of a box.
const MAX_TERMS: usize = 12;

/// A box's extent along one axis as table indices and weights:
/// `integral over [x0, x1) of f(wrap(x)) dx = sum of w_k F[k]` with `F` the table's
/// exclusive prefix along this axis.
#[derive(Clone, Copy, Debug)]
pub(super) struct AxisTerms {
    pub idx: [u32; MAX_TERMS],
    pub w: [f64; MAX_TERMS],
    pub len: usize,
    /// Length of the box along this axis (1 for a point, see [`AxisTerms::new`]).
    pub extent: f64,
}

impl AxisTerms {
    /// Terms for `[x0, x1)` on an axis of `n` texels. A zero-width extent is taken as
    /// the limit of a vanishing box: the texel under the point (extent 1, weights on
    /// `F[k + 1] - F[k]`), so degenerate boxes return a texel value, never 0/0.
    pub fn new(x0: f64, x1: f64, n: u32, mode: WrapMode) -> Self {
        let mut t = Self { idx: [0; MAX_TERMS], w: [0.0; MAX_TERMS], len: 0, extent: 1.0 };
        let (x0, x1) = (sanitize(x0), sanitize(x1));
        let (lo, hi) = if x0 <= x1 { (x0, x1) } else { (x1, x0) };
        // An extent within round-off of zero relative to its position is a point: the
        // prefix differences would be cancellation noise divided by a tiny width
        // (fuzz finding F5: width -7e-15 averaged to 1.004 on [0, 1] data).
        if hi - lo > MIN_RELATIVE_EXTENT * lo.abs().max(hi.abs()).max(1.0) {
            t.extent = hi - lo;
            t.cumulative(hi, n, mode, 1.0);
            t.cumulative(lo, n, mode, -1.0);
        } else {
            let k = wrap_index(floor_index(0.5 * (lo + hi)), n, mode);
            t.push(k + 1, 1.0);
            t.push(k, -1.0);
        }
        t
    }

    fn push(&mut self, idx: u32, w: f64) {
        // F[0] = 0: terms on column 0 contribute nothing.
        if idx == 0 || w == 0.0 {
            return;
        }
        for k in 0..self.len {
            if self.idx[k] == idx {
                self.w[k] += w;
                return;
            }
        }
        if self.len < MAX_TERMS {
            self.idx[self.len] = idx;
            self.w[self.len] = w;
            self.len += 1;
        }
    }

    /// `coef * F(a)` for real `a` in `[0, n]`: linear interpolation between columns
    /// (exact, the prefix of a piecewise-constant function is piecewise linear).
    fn push_real(&mut self, a: f64, n: u32, coef: f64) {
        let a = a.clamp(0.0, f64::from(n));
        // a >= 0: truncation is floor.
        let i = (a as u32).min(n - 1);
        let f = a - f64::from(i);
        self.push(i, coef * (1.0 - f));
        self.push(i + 1, coef * f);
    }

    /// `coef * F_wrapped(x)` for any real `x`.
    fn cumulative(&mut self, x: f64, n: u32, mode: WrapMode, coef: f64) {
        let nf = f64::from(n);
        match mode {
            WrapMode::Repeat => {
                let q = floor(x / nf);
                let r = x - q * nf;
                self.push(n, coef * q);
                self.push_real(r, n, coef);
            }
            WrapMode::MirroredRepeat => {
                let p = 2.0 * nf;
                let q = floor(x / p);
                let r = x - q * p;
                self.push(n, coef * 2.0 * q);
                if r <= nf {
                    self.push_real(r, n, coef);
                } else {
                    // Second half of a period is the mirror image: F(W) + (F(W) - F(2W - r)).
                    self.push(n, coef * 2.0);
                    self.push_real(p - r, n, -coef);
                }
            }
            WrapMode::ClampToEdge => {
                if x < 0.0 {
                    // Left of the image the first column repeats: F(x) = x * F(1).
                    self.push(1, coef * x);
                } else if x <= nf {
                    self.push_real(x, n, coef);
                } else {
                    // Right of it the last column repeats: F(W) + (x - W)(F(W) - F(W - 1)).
                    let d = x - nf;
                    self.push(n, coef * (1.0 + d));
                    self.push(n - 1, -coef * d);
                }
            }
        }
    }
}

/// `sum over terms of wx wy F(ix, iy)` per channel, `read(i, j)` giving the exact
/// prefix at column `i`, row `j`.
pub(super) fn weighted_sum<const C: usize>(
    tx: &AxisTerms,
    ty: &AxisTerms,
    read: impl Fn(u32, u32) -> [f64; C],
) -> [f64; C] {
    let mut acc = [0.0f64; C];
    for (&iy, &wy) in ty.idx[..ty.len].iter().zip(&ty.w[..ty.len]) {
        for (&ix, &wx) in tx.idx[..tx.len].iter().zip(&tx.w[..tx.len]) {
            let w = wx * wy;
            // Merged terms can cancel exactly (e.g. whole periods of a box inside one
            // period): skip the read.
            if w == 0.0 {
                continue;
            }
            for (a, v) in acc.iter_mut().zip(read(ix, iy)) {
                *a += w * v;
            }
        }
    }
    acc
}
