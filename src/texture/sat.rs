//! Summed-area tables (Crow 1984) with exact tables and O(1) box queries under every
//! glTF wrap mode (docs/algorithms.md, "Summed-area tables").
//!
//! The table is the *exclusive* prefix `S(i, j) = sum of t(i', j')` over `i' < i`,
//! `j' < j`, for `i in 0..=W`, `j in 0..=H`: the zero first row and column remove every
//! off-by-one case. For the piecewise-constant texture (texel `(i, j)` covers
//! `[i, i+1) x [j, j+1)`), the integral over `[0, x) x [0, y)` at real `(x, y)` is the
//! bilinear interpolation of `S`, so a box with fractional edges is integrated exactly.
//! Wrap modes are handled per axis by writing the wrapped 1-D prefix `F_w(x)` as a short
//! linear combination of table columns (REPEAT: `q F(W) + F(r)`; MIRRORED_REPEAT: period
//! `2W` with the mirrored half `2F(W) - F(2W - r)`; CLAMP_TO_EDGE: linear extension of the
//! edge texels), so any box, however many periods it spans, costs a fixed number of
//! table reads: no clipping, no recursion.

use super::wrap::{floor_index, wrap_index};
use super::{TexelImage, Texels, WrapMode};
use rayon::prelude::*;

/// The element type a table was built with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SatStorage {
    /// `u32` prefixes of 8-bit data: exact while `255 * W * H < 2^32`.
    U32,
    /// `u64` prefixes of 8-bit data on larger images, and of 16-bit data.
    U64,
    /// `f64` prefixes of floating-point data.
    F64,
}

#[derive(Clone, Debug)]
enum Table {
    U32(Vec<u32>),
    U64(Vec<u64>),
    F64(Vec<f64>),
}

/// A summed-area table over all channels of one image (channels interleaved).
#[derive(Clone, Debug)]
pub struct SummedAreaTable {
    width: u32,
    height: u32,
    channels: usize,
    /// Multiplier from stored units to normalised linear values (`1/255`, `1/65535`, 1).
    scale: f64,
    table: Table,
}

/// One cell type of a table: addition that is exact for the data it holds.
trait Cell: Copy + Default + Send + Sync {
    fn add(self, other: Self) -> Self;
    fn to_f64(self) -> f64;
}

impl Cell for u32 {
    fn add(self, other: Self) -> Self {
        // Wrapping arithmetic: exact modulo 2^32, and the size rule keeps every true
        // prefix below 2^32, so no prefix ever actually wraps.
        self.wrapping_add(other)
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Cell for u64 {
    fn add(self, other: Self) -> Self {
        self.wrapping_add(other)
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl Cell for f64 {
    fn add(self, other: Self) -> Self {
        self + other
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// Rows per band of the parallel column scan.
const BAND_ROWS: usize = 64;

/// Builds the exclusive table in parallel: row prefixes (rows independent), then a
/// banded column scan (local scans per band in parallel, a short sequential pass over
/// band carries, then carries added in parallel).
fn build<T: Cell>(w: usize, h: usize, c: usize, texel: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let stride = (w + 1) * c;
    let mut s = vec![T::default(); stride * (h + 1)];
    let body = &mut s[stride..];
    body.par_chunks_mut(stride).enumerate().for_each(|(j, row)| {
        let mut acc = [T::default(); 4];
        for i in 0..w {
            let src = (j * w + i) * c;
            let dst = (i + 1) * c;
            for ch in 0..c {
                acc[ch] = acc[ch].add(texel(src + ch));
                row[dst + ch] = acc[ch];
            }
        }
    });
    let band_len = BAND_ROWS * stride;
    body.par_chunks_mut(band_len).for_each(|band| {
        for r in 1..band.len() / stride {
            let (prev, cur) = band.split_at_mut(r * stride);
            let prev = &prev[(r - 1) * stride..];
            for (x, p) in cur[..stride].iter_mut().zip(prev) {
                *x = x.add(*p);
            }
        }
    });
    let bands = body.len().div_ceil(band_len.max(1));
    let mut carries: Vec<Vec<T>> = Vec::with_capacity(bands);
    let mut carry = vec![T::default(); stride];
    for b in 0..bands {
        carries.push(carry.clone());
        let end = ((b + 1) * band_len).min(body.len());
        let last = &body[end - stride..end];
        for (k, x) in carry.iter_mut().zip(last) {
            *k = k.add(*x);
        }
    }
    body.par_chunks_mut(band_len).zip(carries.par_iter()).skip(1).for_each(|(band, carry)| {
        for row in band.chunks_mut(stride) {
            for (x, k) in row.iter_mut().zip(carry) {
                *x = x.add(*k);
            }
        }
    });
    s
}

/// Up to this many (column, weight) terms describe one axis of a box.
const MAX_TERMS: usize = 12;

/// A box's extent along one axis as table indices and weights:
/// `integral over [x0, x1) of f(wrap(x)) dx = sum of w_k F[k]` with `F` the table's
/// exclusive prefix along this axis.
#[derive(Clone, Copy, Debug)]
struct AxisTerms {
    idx: [u32; MAX_TERMS],
    w: [f64; MAX_TERMS],
    len: usize,
    /// Length of the box along this axis (1 for a point, see [`AxisTerms::new`]).
    extent: f64,
}

/// Box extents below this fraction of their coordinates' magnitude are points.
const MIN_RELATIVE_EXTENT: f64 = 1e-9;

impl AxisTerms {
    /// Terms for `[x0, x1)` on an axis of `n` texels. A zero-width extent is taken as
    /// the limit of a vanishing box: the texel under the point (extent 1, weights on
    /// `F[k + 1] - F[k]`), so degenerate boxes return a texel value, never 0/0.
    fn new(x0: f64, x1: f64, n: u32, mode: WrapMode) -> Self {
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
        let i = (a.floor() as u32).min(n - 1);
        let f = a - f64::from(i);
        self.push(i, coef * (1.0 - f));
        self.push(i + 1, coef * f);
    }

    /// `coef * F_wrapped(x)` for any real `x`.
    fn cumulative(&mut self, x: f64, n: u32, mode: WrapMode, coef: f64) {
        let nf = f64::from(n);
        match mode {
            WrapMode::Repeat => {
                let q = (x / nf).floor();
                let r = x - q * nf;
                self.push(n, coef * q);
                self.push_real(r, n, coef);
            }
            WrapMode::MirroredRepeat => {
                let p = 2.0 * nf;
                let q = (x / p).floor();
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

/// The table element type for `texels` texels of this data: `u32` holds every prefix
/// of 8-bit data while `255 * texels < 2^32` (up to 16,843,009 texels: 4096 x 4096 and
/// a little beyond).
pub fn storage_for(data: &Texels, texels: usize) -> SatStorage {
    match data {
        Texels::U8(_) if 255 * (texels as u128) < (1u128 << 32) => SatStorage::U32,
        Texels::U8(_) | Texels::U16(_) => SatStorage::U64,
        Texels::F32(_) => SatStorage::F64,
    }
}

/// Coordinates far beyond any texture are clamped (and NaN taken as 0) so that the
/// arithmetic stays finite; at 2^40 texels f64 still resolves 1/4096 of a texel.
fn sanitize(x: f64) -> f64 {
    const LIMIT: f64 = 1_099_511_627_776.0; // 2^40
    if x.is_nan() {
        0.0
    } else {
        x.clamp(-LIMIT, LIMIT)
    }
}

impl SummedAreaTable {
    /// Builds the table for `image` (in parallel with rayon). The element type follows
    /// the data: `u32` for 8-bit data while `255 * W * H < 2^32` (every 4096 x 4096 image
    /// and below), `u64` for larger 8-bit and all 16-bit data, `f64` for float data.
    /// Missing texels of a short buffer count as 0 (a bad file must not panic).
    pub fn new(image: &TexelImage) -> Self {
        let w = image.width.max(1);
        let h = image.height.max(1);
        let c = usize::from(image.channels.clamp(1, 4));
        let (wu, hu) = (w as usize, h as usize);
        let texels = wu * hu;
        let (scale, table) = match &image.texels {
            Texels::U8(d) => {
                let get = |k: usize| d.get(k).copied().unwrap_or(0);
                let scale = 1.0 / 255.0;
                if storage_for(&image.texels, texels) == SatStorage::U32 {
                    (scale, Table::U32(build(wu, hu, c, |k| u32::from(get(k)))))
                } else {
                    (scale, Table::U64(build(wu, hu, c, |k| u64::from(get(k)))))
                }
            }
            Texels::U16(d) => {
                let get = |k: usize| u64::from(d.get(k).copied().unwrap_or(0));
                (1.0 / 65535.0, Table::U64(build(wu, hu, c, get)))
            }
            Texels::F32(d) => {
                let get = |k: usize| {
                    let v = f64::from(d.get(k).copied().unwrap_or(0.0));
                    // Non-finite texels would poison every box containing them.
                    if v.is_finite() {
                        v
                    } else {
                        0.0
                    }
                };
                (1.0, Table::F64(build(wu, hu, c, get)))
            }
        };
        Self { width: w, height: h, channels: c, scale, table }
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Channels per texel (1 to 4).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Which element type the table uses.
    pub fn storage(&self) -> SatStorage {
        match self.table {
            Table::U32(_) => SatStorage::U32,
            Table::U64(_) => SatStorage::U64,
            Table::F64(_) => SatStorage::F64,
        }
    }

    /// Table bytes per source texel (all channels; includes the zero row and column).
    pub fn bytes_per_texel(&self) -> f64 {
        let cell = match self.table {
            Table::U32(_) => 4.0,
            Table::U64(_) | Table::F64(_) => 8.0,
        };
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        cell * self.channels as f64 * (w + 1.0) * (h + 1.0) / (w * h)
    }

    /// The average of the wrapped texture over the box `[x0, x1) x [y0, y1)` in texel
    /// space (`uv * (W, H)`), per channel, normalised (`1/255`, `1/65535`). Unused
    /// channels are 0. A zero-width axis returns the texel under that edge.
    pub fn box_average(
        &self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        wrap_s: WrapMode,
        wrap_t: WrapMode,
    ) -> [f64; 4] {
        let tx = AxisTerms::new(x0, x1, self.width, wrap_s);
        let ty = AxisTerms::new(y0, y1, self.height, wrap_t);
        let mut sum = match &self.table {
            Table::U32(s) => self.weighted_sum(s, &tx, &ty),
            Table::U64(s) => self.weighted_sum(s, &tx, &ty),
            Table::F64(s) => self.weighted_sum(s, &tx, &ty),
        };
        let k = self.scale / (tx.extent * ty.extent);
        for v in &mut sum[..self.channels] {
            *v *= k;
        }
        sum
    }

    fn weighted_sum<T: Cell>(&self, s: &[T], tx: &AxisTerms, ty: &AxisTerms) -> [f64; 4] {
        let stride = (self.width as usize + 1) * self.channels;
        let c = self.channels;
        let mut acc = [0.0f64; 4];
        for (&iy, &wy) in ty.idx[..ty.len].iter().zip(&ty.w[..ty.len]) {
            let row = iy as usize * stride;
            for (&ix, &wx) in tx.idx[..tx.len].iter().zip(&tx.w[..tx.len]) {
                let w = wx * wy;
                // Merged terms can cancel exactly (e.g. whole periods of a box inside one
                // period): skip the read.
                if w == 0.0 {
                    continue;
                }
                let base = row + ix as usize * c;
                if let Some(cells) = s.get(base..base + c) {
                    for (a, v) in acc.iter_mut().zip(cells) {
                        *a += w * v.to_f64();
                    }
                }
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, c: u8, d: Vec<u8>) -> TexelImage {
        TexelImage { width: w, height: h, channels: c, texels: Texels::U8(d) }
    }

    #[test]
    fn exclusive_layout_has_zero_first_row_and_column() {
        let sat = SummedAreaTable::new(&img(2, 2, 1, vec![1, 2, 3, 4]));
        let Table::U32(s) = &sat.table else { panic!("8-bit 2x2 must use u32") };
        assert_eq!(s, &vec![0, 0, 0, 0, 1, 3, 0, 4, 10]);
    }

    #[test]
    fn parallel_bands_match_a_sequential_prefix() {
        // Taller than one band so the carry pass runs.
        let (w, h) = (3u32, 2 * BAND_ROWS as u32 + 5);
        let d: Vec<u8> = (0..w * h).map(|k| (k * 37 % 251) as u8).collect();
        let sat = SummedAreaTable::new(&img(w, h, 1, d.clone()));
        let Table::U32(s) = &sat.table else { panic!("u32 expected") };
        for j in 0..=h as usize {
            for i in 0..=w as usize {
                let mut want = 0u32;
                for jj in 0..j {
                    for ii in 0..i {
                        want += u32::from(d[jj * w as usize + ii]);
                    }
                }
                assert_eq!(s[j * (w as usize + 1) + i], want, "S({i},{j})");
            }
        }
    }

    #[test]
    fn storage_follows_data_and_size() {
        assert_eq!(SummedAreaTable::new(&img(1, 1, 1, vec![7])).storage(), SatStorage::U32);
        let u16 = TexelImage { width: 1, height: 1, channels: 1, texels: Texels::U16(vec![7]) };
        assert_eq!(SummedAreaTable::new(&u16).storage(), SatStorage::U64);
        let f = TexelImage { width: 1, height: 1, channels: 1, texels: Texels::F32(vec![7.0]) };
        assert_eq!(SummedAreaTable::new(&f).storage(), SatStorage::F64);
        // 4x1 RGBA8: 4 bytes * 4 channels * (5 * 2) cells / 4 texels.
        let s = SummedAreaTable::new(&img(4, 1, 4, vec![0; 16]));
        assert!((s.bytes_per_texel() - 40.0).abs() < 1e-12);
    }

    #[test]
    fn u32_tables_stop_where_8_bit_prefixes_could_overflow() {
        let u8s = Texels::U8(Vec::new());
        assert_eq!(storage_for(&u8s, 4096 * 4096), SatStorage::U32);
        // 255 * 16_843_009 = 2^32 - 1 still fits; one texel more may not.
        assert_eq!(storage_for(&u8s, 16_843_009), SatStorage::U32);
        assert_eq!(storage_for(&u8s, 16_843_010), SatStorage::U64);
        assert_eq!(storage_for(&u8s, 8192 * 8192), SatStorage::U64);
        assert_eq!(storage_for(&Texels::U16(Vec::new()), 1), SatStorage::U64);
        assert_eq!(storage_for(&Texels::F32(Vec::new()), 1), SatStorage::F64);
    }

    #[test]
    fn short_buffers_and_bad_channel_counts_do_not_panic() {
        let s = SummedAreaTable::new(&img(3, 3, 9, vec![255; 2]));
        let a = s.box_average(0.0, 0.0, 3.0, 3.0, WrapMode::Repeat, WrapMode::Repeat);
        assert!(a.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn degenerate_and_huge_boxes_stay_finite() {
        let s = SummedAreaTable::new(&img(2, 1, 1, vec![0, 255]));
        let p = s.box_average(1.5, 0.5, 1.5, 0.5, WrapMode::Repeat, WrapMode::Repeat);
        assert_eq!(p[0], 1.0);
        let n = s.box_average(
            f64::NAN,
            -1e300,
            f64::INFINITY,
            1e300,
            WrapMode::Repeat,
            WrapMode::ClampToEdge,
        );
        assert!(n.iter().all(|v| v.is_finite()));
    }
}
