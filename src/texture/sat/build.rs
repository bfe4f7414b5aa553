//! Building a summed-area table: one write pass over the table, parallel over bands of
//! rows.
//!
//! Row `j + 1` of the exclusive table is row `j` plus the running prefix of source row
//! `j`, so a band of rows can be written in one sequential sweep once the row above the
//! band (its *carry*) is known. The carries come from a first, cheaper pass that only
//! sums each band's rows into one row (nothing is written to the table), followed by a
//! short sequential prefix over the bands. Integer tables use wrapping `u32` arithmetic
//! throughout: the table holds every prefix modulo `2^32`, which is all the queries
//! need (see the module notes of [`super`]).

use crate::texture::store::Store;
use rayon::prelude::*;

/// One cell type of a table.
pub(super) trait Cell: bytemuck::Pod + Default + Send + Sync {
    /// Addition as the table defines it (wrapping for integers).
    fn add(self, other: Self) -> Self;
}

impl Cell for u32 {
    fn add(self, other: Self) -> Self {
        self.wrapping_add(other)
    }
}

impl Cell for f64 {
    fn add(self, other: Self) -> Self {
        self + other
    }
}

/// A source texel value as a table cell.
pub(super) trait Source<T>: Copy + Send + Sync {
    fn cell(self) -> T;
}

impl Source<u32> for u8 {
    fn cell(self) -> u32 {
        u32::from(self)
    }
}

impl Source<u32> for u16 {
    fn cell(self) -> u32 {
        u32::from(self)
    }
}

impl Source<f64> for f32 {
    fn cell(self) -> f64 {
        let v = f64::from(self);
        // Non-finite texels would poison every box containing them.
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }
}

/// The source rows of a build: borrowed from a decoded image, or computed row by row
/// (the slope-moment codes of a normal map, `texture::moments`), so that no second
/// full-size image exists while the table is built.
pub(super) trait Rows<S>: Sync {
    /// Whether rows are computed on every read: the build then runs in one band, as
    /// the carry pass would compute every row twice.
    const COMPUTED: bool = false;
    /// Row `j` (`len` values): a slice of the image, or written into `scratch`.
    fn row<'r>(&'r self, j: usize, len: usize, scratch: &'r mut Vec<S>) -> &'r [S];
}

impl<S: Copy + Sync> Rows<S> for &[S] {
    fn row<'r>(&'r self, j: usize, len: usize, _scratch: &'r mut Vec<S>) -> &'r [S] {
        &self[j * len..(j + 1) * len]
    }
}

/// Rows computed on demand: `fill(j, row)` writes row `j`.
pub(super) struct Computed<F>(pub F);

impl<S: Copy + Default + Sync, F: Fn(usize, &mut [S]) + Sync> Rows<S> for Computed<F> {
    const COMPUTED: bool = true;
    fn row<'r>(&'r self, j: usize, len: usize, scratch: &'r mut Vec<S>) -> &'r [S] {
        scratch.resize(len, S::default());
        (self.0)(j, scratch);
        scratch
    }
}

/// Source texels of a `w x h` image with `cs` interleaved channels, of which the table
/// keeps channels `sel` (in that order).
pub(super) struct Layout<'a, R> {
    pub rows: R,
    pub w: usize,
    pub h: usize,
    pub cs: usize,
    pub sel: &'a [usize],
}

/// Rows per band: enough work per task, few enough carries.
pub(super) const MIN_BAND_ROWS: usize = 32;

/// `cur = prev + prefix(src row)` over the selected channels (`C` of them).
fn accumulate_row<T: Cell, S: Source<T>, const C: usize>(
    prev: &[T],
    cur: &mut [T],
    src: &[S],
    cs: usize,
    sel: &[usize; C],
) {
    let mut acc = [T::default(); C];
    cur[..C].copy_from_slice(&prev[..C]);
    let cells = cur[C..].chunks_exact_mut(C).zip(prev[C..].chunks_exact(C));
    if cs == C && (0..C).all(|k| sel[k] == k) {
        // Every channel kept in order (the common case): fixed-size cells the compiler
        // turns into one vector add per step of each prefix.
        for ((out, above), texel) in cells.zip(src.chunks_exact(C)) {
            let (out, above, texel): (&mut [T; C], &[T; C], &[S; C]) = (
                out.try_into().expect("chunks of C"),
                above.try_into().expect("chunks of C"),
                texel.try_into().expect("chunks of C"),
            );
            for k in 0..C {
                acc[k] = acc[k].add(texel[k].cell());
                out[k] = above[k].add(acc[k]);
            }
        }
        return;
    }
    for ((out, above), texel) in cells.zip(src.chunks_exact(cs)) {
        for k in 0..C {
            acc[k] = acc[k].add(texel[sel[k]].cell());
            out[k] = above[k].add(acc[k]);
        }
    }
}

/// The last row of the exclusive table of `rows` source rows alone (a band's carry
/// increment): column sums over the rows, then one prefix along the row. Column sums
/// have no dependency from texel to texel, so this pass is much cheaper than
/// [`accumulate_row`] on every row.
fn band_total<T: Cell, S: Source<T>, R: Rows<S>, const C: usize>(
    rows: std::ops::Range<usize>,
    src: &Layout<'_, R>,
    sel: &[usize; C],
) -> Vec<T> {
    let (w, cs) = (src.w, src.cs);
    let mut scratch = Vec::new();
    let mut columns = vec![T::default(); w * C];
    for j in rows {
        let row = src.rows.row(j, w * cs, &mut scratch);
        for (sum, texel) in columns.chunks_exact_mut(C).zip(row.chunks_exact(cs)) {
            for k in 0..C {
                sum[k] = sum[k].add(texel[sel[k]].cell());
            }
        }
    }
    let mut total = vec![T::default(); (w + 1) * C];
    for i in 0..w {
        for k in 0..C {
            total[(i + 1) * C + k] = total[i * C + k].add(columns[i * C + k]);
        }
    }
    total
}

/// Zero cells after the table, so that a query may read four lanes at any cell
/// whatever the channel count ([`super::cuts::integral_lanes`]).
pub(super) const PAD: usize = 3;

/// The exclusive `(w + 1) x (h + 1)` table of `src`, `C` channels per cell, followed by
/// [`PAD`] zero cells.
pub(super) fn build<T: Cell, S: Source<T>, R: Rows<S>, const C: usize>(
    src: &Layout<'_, R>,
) -> Store<T> {
    let sel: [usize; C] = std::array::from_fn(|k| src.sel[k]);
    let (w, h, cs) = (src.w, src.h, src.cs);
    let stride = (w + 1) * C;
    let cells = stride * (h + 1);
    let mut s = Store::<T>::zeroed(cells + PAD);
    // One band per thread would leave threads idle behind a slow one; one thread needs
    // no carries at all (nor do computed rows, [`Rows::COMPUTED`]).
    let threads = if R::COMPUTED { 1 } else { rayon::current_num_threads() };
    let bands = if threads <= 1 { 1 } else { (threads * 4).min(h / MIN_BAND_ROWS).max(1) };
    let band_rows = h.div_ceil(bands);
    // Pass 1: each band's own last table row (all but the last band's), from column
    // sums; nothing is written to the table.
    let totals: Vec<Vec<T>> = (0..bands.saturating_sub(1))
        .into_par_iter()
        .map(|b| {
            let rows = b * band_rows..((b + 1) * band_rows).min(h);
            band_total::<T, S, R, C>(rows, src, &sel)
        })
        .collect();
    // Carries: the table row above each band.
    let mut carries = Vec::with_capacity(bands);
    let mut carry = vec![T::default(); stride];
    for t in &totals {
        carries.push(carry.clone());
        for (c, x) in carry.iter_mut().zip(t) {
            *c = c.add(*x);
        }
    }
    carries.push(carry);
    // Pass 2: every band writes its rows from its carry, in one sweep.
    let body = &mut s[stride..cells];
    body.par_chunks_mut(band_rows * stride).zip(carries.par_iter()).enumerate().for_each(
        |(b, (band, carry))| {
            let mut prev: &[T] = carry;
            let mut rest = band;
            let mut j = b * band_rows;
            let mut scratch = Vec::new();
            while !rest.is_empty() {
                let (cur, tail) = std::mem::take(&mut rest).split_at_mut(stride);
                let row = src.rows.row(j, w * cs, &mut scratch);
                accumulate_row::<T, S, C>(prev, cur, row, cs, &sel);
                prev = cur;
                rest = tail;
                j += 1;
            }
        },
    );
    s
}
