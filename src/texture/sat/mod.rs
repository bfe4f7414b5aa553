//! Summed-area tables (Crow 1984) with exact box averages under every glTF wrap mode
//! (docs/algorithms.md, "Summed-area tables"), at 4 bytes per stored channel per texel.
//!
//! The table is the *exclusive* prefix `S(i, j) = sum of t(i', j')` over `i' < i`,
//! `j' < j`, for `i in 0..=W`, `j in 0..=H`: the zero first row and column remove every
//! off-by-one case. For the piecewise-constant texture (texel `(i, j)` covers
//! `[i, i+1) x [j, j+1)`), the integral over `[0, x) x [0, y)` at real `(x, y)` is the
//! bilinear interpolation of `S`, so a box with fractional edges is integrated exactly.
//!
//! Layout: `build` (one-pass parallel construction), `cuts` (the fast query for a
//! box inside one period: integer cell sums, nine weighted products), `terms` (the
//! general query for any box and wrap mode).
//!
//! # Exactness at 4 bytes per channel
//!
//! Integer data (8- and 16-bit) is stored as `u32` prefixes *modulo 2^32* (wrapping
//! sums; Hensley et al. 2005, "Fast Summed-Area Table Generation and its Applications",
//! discuss why SAT precision must be designed, not hoped for):
//!
//! - The integer sum of any box, `S(b) - S(a)` combined over its four corners, is a
//!   number in `[0, m * area]` (`m` the largest texel value). Modulo `2^32` arithmetic
//!   returns it exactly whenever `m * area < 2^32`: any box of up to 16,843,009 texels
//!   of 8-bit data, or 65,537 texels of 16-bit data. Every prefix of an 8-bit image up
//!   to 4096 x 4096 is below `2^32`, so such tables are plainly exact.
//! - Larger boxes of larger data read exact `u64` prefixes reconstructed from a coarse
//!   table `C(I, J) = S(IT, JT)` (exact `u64`, at every `T`-th row and column; `T` a
//!   power of two): for `X = T floor(x / T)`, `Y = T floor(y / T)`,
//!   `S(x, y) - S(X, Y)` is the sum over two strips of width below `T`, so it lies in
//!   `[0, m (T - 1)(W + H)]`; `T` is chosen with `m (T - 1)(W + H) < 2^32`, and then
//!   `S(x, y) = C + ((s32(x, y) - C) mod 2^32)` exactly. The coarse table adds
//!   `8 / T^2` bytes per channel and texel (0.03 bytes for a 2048 x 2048 16-bit image,
//!   `T = 16`).
//!
//! Float data keeps `f64` prefixes. Only the channels a renderer reads are stored
//! ([`super::ChannelMask`]).

mod build;
mod cuts;
mod terms;

use super::{ChannelMask, TexelImage, Texels, WrapMode};
use crate::texture::store::Store;
use build::{Cell, Computed, Layout, Rows, Source};
use cuts::{Cuts, Prefix};
use terms::AxisTerms;

/// The element type a table was built with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SatStorage {
    /// Wrapping `u32` prefixes of integer data (8- or 16-bit), with a coarse exact `u64`
    /// table when prefixes can exceed `2^32` ([`SummedAreaTable::coarse_tile`]).
    U32,
    /// `f64` prefixes of floating-point data.
    F64,
}

/// The coarse table of exact prefixes at every `2^shift`-th row and column.
#[derive(Clone, Debug)]
struct Coarse {
    shift: u32,
    cols: usize,
    data: Vec<u64>,
}

#[derive(Clone, Debug)]
enum Table {
    U32 { s: Store<u32>, coarse: Option<Coarse> },
    F64(Store<f64>),
}

/// A box resolved against a table's size and wrap modes: the fast path's cuts, or the
/// general path ([`SummedAreaTable::resolve`]). The resolution depends only on the size
/// and the modes, so one serves every table of that size (a material's textures are
/// mostly one size): [`SummedAreaTable::resolved_average`] reuses it, and resolves
/// afresh for a table of another size or other modes.
#[derive(Clone, Copy, Debug)]
pub struct ResolvedBox {
    /// `[x0, y0, x1, y1]`.
    b: [f64; 4],
    size: (u32, u32),
    wrap: (WrapMode, WrapMode),
    cuts: Option<(Cuts, Cuts)>,
}

impl ResolvedBox {
    /// A placeholder for unused slots (resolved for no table).
    pub const EMPTY: Self =
        Self { b: [0.0; 4], size: (0, 0), wrap: (WrapMode::Repeat, WrapMode::Repeat), cuts: None };
}

/// A summed-area table over the used channels of one image (channels interleaved).
#[derive(Clone, Debug)]
pub struct SummedAreaTable {
    width: u32,
    height: u32,
    wf: f64,
    hf: f64,
    /// `1 / W`, `1 / H`.
    inv_w: f64,
    inv_h: f64,
    /// Stored channels per cell.
    channels: usize,
    /// The image channel each stored channel holds (its position in query results).
    source: [usize; 4],
    /// Cells per table row: `(W + 1) * channels`.
    stride: usize,
    /// Multiplier from stored units to normalised linear values (`1/255`, `1/65535`, 1).
    scale: f64,
    /// Boxes of at most this many texels have integer sums below `2^32`.
    direct_area: u64,
    table: Table,
}

/// Box extents below this fraction of their coordinates' magnitude are points.
const MIN_RELATIVE_EXTENT: f64 = 1e-9;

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

/// The table element type for this data: wrapping `u32` for integer data, `f64` for
/// float data.
pub fn storage_for(data: &Texels) -> SatStorage {
    match data {
        Texels::U8(_) | Texels::U16(_) => SatStorage::U32,
        Texels::F32(_) => SatStorage::F64,
    }
}

const TWO_32: u128 = 1 << 32;

/// The coarse tile of a `w x h` integer table whose texels are at most `max`: `None`
/// when every prefix is below `2^32`, else the largest power of two `T <= 2^15` with
/// `max (T - 1)(w + h) < 2^32` (reconstruction, module notes) and `max T^2 < 2^32` (a
/// tile's sum is read from the wrapping table).
pub fn coarse_tile(max: u64, w: u32, h: u32) -> Option<u32> {
    let (m, w, h) = (u128::from(max), u128::from(w), u128::from(h));
    if m * w * h < TWO_32 {
        return None;
    }
    let fits = |t: u128| m * (t - 1) * (w + h) < TWO_32 && m * t * t < TWO_32;
    let mut t = 1u32;
    while t < 1 << 15 && fits(u128::from(t) * 2) {
        t *= 2;
    }
    Some(t)
}

/// Builds the `C`-channel table of `src`.
fn build_table<T: Cell, S: Source<T>, R: Rows<S>>(src: &Layout<'_, R>, c: usize) -> Store<T> {
    match c {
        0 => Store::zeroed(0),
        1 => build::build::<T, S, R, 1>(src),
        2 => build::build::<T, S, R, 2>(src),
        3 => build::build::<T, S, R, 3>(src),
        _ => build::build::<T, S, R, 4>(src),
    }
}

/// `data` padded with zeros to `n` values when a bad file left it short.
fn padded<S: Copy + Default>(data: &[S], n: usize) -> std::borrow::Cow<'_, [S]> {
    if data.len() >= n {
        std::borrow::Cow::Borrowed(&data[..n])
    } else {
        let mut v = data.to_vec();
        v.resize(n, S::default());
        std::borrow::Cow::Owned(v)
    }
}

impl SummedAreaTable {
    /// Builds the table over all channels of `image` (in parallel with rayon).
    pub fn new(image: &TexelImage) -> Self {
        Self::with_channels(image, ChannelMask::ALL)
    }

    /// Builds the table over the channels of `image` that `used` reads (after glTF
    /// channel expansion, [`ChannelMask::source_channels`]); query results hold 0 in
    /// the other channels. Missing texels of a short buffer count as 0 (a bad file
    /// must not panic).
    pub fn with_channels(image: &TexelImage, used: ChannelMask) -> Self {
        let w = image.width.max(1);
        let h = image.height.max(1);
        let cs = usize::from(image.channels.clamp(1, 4));
        let (source, channels) = used.source_channels(cs as u8);
        let (wu, hu) = (w as usize, h as usize);
        let n = wu * hu * cs;
        let sel = &source[..channels];
        match &image.texels {
            Texels::U8(d) => {
                let table = build_table(
                    &Layout { rows: &padded(d, n)[..], w: wu, h: hu, cs, sel },
                    channels,
                );
                Self::integer(w, h, source, channels, 255, table)
            }
            Texels::U16(d) => {
                let table = build_table(
                    &Layout { rows: &padded(d, n)[..], w: wu, h: hu, cs, sel },
                    channels,
                );
                Self::integer(w, h, source, channels, 65535, table)
            }
            Texels::F32(d) => {
                let table = build_table(
                    &Layout { rows: &padded(d, n)[..], w: wu, h: hu, cs, sel },
                    channels,
                );
                let mut t = Self::empty(w, h, source, channels, 1.0, u64::MAX);
                t.table = Table::F64(table);
                t
            }
        }
    }

    /// The table of a `w x h` image of 16-bit texels with `cs` interleaved channels that
    /// exists only row by row: `fill(j, row)` writes row `j` (`w * cs` values). The table
    /// keeps channels `sel` (at most 4, in that order) and query results hold them in
    /// that order. Used for data derived from an image (slope moments) so that no second
    /// full-size image is held while the table is built.
    pub fn from_u16_rows(
        w: u32,
        h: u32,
        cs: usize,
        sel: &[usize],
        fill: impl Fn(usize, &mut [u16]) + Sync,
    ) -> Self {
        let (w, h) = (w.max(1), h.max(1));
        let sel = &sel[..sel.len().min(4)];
        let channels = sel.len();
        let rows = Computed(fill);
        let layout = Layout { rows, w: w as usize, h: h as usize, cs, sel };
        let table = build_table::<u32, u16, _>(&layout, channels);
        Self::integer(w, h, [0, 1, 2, 3], channels, 65535, table)
    }

    /// A wrapping-`u32` table of integer texels of at most `max`, with its coarse exact
    /// table when prefixes can exceed `2^32`.
    fn integer(
        w: u32,
        h: u32,
        source: [usize; 4],
        channels: usize,
        max: u64,
        table: Store<u32>,
    ) -> Self {
        let direct_area = (TWO_32 as u64 - 1) / max;
        let mut t = Self::empty(w, h, source, channels, 1.0 / max as f64, direct_area);
        let coarse = coarse_tile(max, w, h).map(|tile| t.coarse_table(&table, tile));
        t.table = Table::U32 { s: table, coarse };
        t
    }

    fn empty(
        w: u32,
        h: u32,
        source: [usize; 4],
        channels: usize,
        scale: f64,
        direct_area: u64,
    ) -> Self {
        Self {
            width: w,
            height: h,
            wf: f64::from(w),
            hf: f64::from(h),
            inv_w: 1.0 / f64::from(w),
            inv_h: 1.0 / f64::from(h),
            channels,
            source,
            stride: (w as usize + 1) * channels,
            scale,
            direct_area,
            table: Table::F64(Store::zeroed(0)),
        }
    }

    /// Exact `u64` prefixes at every `tile`-th row and column: a 2-D prefix over tile
    /// sums, each read from the wrapping table (exact: a tile's sum is below `2^32`).
    fn coarse_table(&self, s: &[u32], tile: u32) -> Coarse {
        let c = self.channels;
        let t = tile as usize;
        let (cols, rows) = (self.width as usize / t + 1, self.height as usize / t + 1);
        let mut data = vec![0u64; cols * rows * c];
        let at = |i: usize, j: usize, k: usize| s[j * self.stride + i * c + k];
        for r in 1..rows {
            for q in 1..cols {
                let (i0, i1, j0, j1) = ((q - 1) * t, q * t, (r - 1) * t, r * t);
                for k in 0..c {
                    let upper = at(i1, j1, k).wrapping_sub(at(i0, j1, k));
                    let lower = at(i1, j0, k).wrapping_sub(at(i0, j0, k));
                    let tile_sum = u64::from(upper.wrapping_sub(lower));
                    let left = data[(r * cols + q - 1) * c + k];
                    let up = data[((r - 1) * cols + q) * c + k];
                    let diag = data[((r - 1) * cols + q - 1) * c + k];
                    data[(r * cols + q) * c + k] = tile_sum + left + up - diag;
                }
            }
        }
        Coarse { shift: tile.trailing_zeros(), cols, data }
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Channels stored per texel (0 to 4: the used ones).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Which element type the table uses.
    pub fn storage(&self) -> SatStorage {
        match self.table {
            Table::U32 { .. } => SatStorage::U32,
            Table::F64(_) => SatStorage::F64,
        }
    }

    /// The coarse table's tile side, when the table has one (module notes).
    pub fn coarse_tile(&self) -> Option<u32> {
        match &self.table {
            Table::U32 { coarse: Some(c), .. } => Some(1 << c.shift),
            _ => None,
        }
    }

    /// Table bytes per source texel (all stored channels; includes the zero row and
    /// column and the coarse table).
    pub fn bytes_per_texel(&self) -> f64 {
        // The few padding cells after the table are left out.
        let bytes = match &self.table {
            Table::U32 { s, coarse } => {
                4 * (s.len().saturating_sub(build::PAD))
                    + coarse.as_ref().map_or(0, |c| 8 * c.data.len())
            }
            Table::F64(s) => 8 * s.len().saturating_sub(build::PAD),
        };
        bytes as f64 / (self.wf * self.hf)
    }

    /// The average of the wrapped texture over the box `[x0, x1) x [y0, y1)` in texel
    /// space (`uv * (W, H)`), per image channel, normalised (`1/255`, `1/65535`).
    /// Channels not stored are 0. A zero-width axis returns the texel under that edge.
    pub fn box_average(
        &self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        wrap_s: WrapMode,
        wrap_t: WrapMode,
    ) -> [f64; 4] {
        self.average_of(&self.resolve([x0, y0, x1, y1], wrap_s, wrap_t))
    }

    /// The box `[x0, y0, x1, y1]` resolved against this table's size under the modes.
    pub fn resolve(&self, b: [f64; 4], wrap_s: WrapMode, wrap_t: WrapMode) -> ResolvedBox {
        let [x0, y0, x1, y1] = b;
        let cx = cuts::axis(x0, x1, self.width, self.wf, self.inv_w, wrap_s);
        let cy = cuts::axis(y0, y1, self.height, self.hf, self.inv_h, wrap_t);
        ResolvedBox { b, size: (self.width, self.height), wrap: (wrap_s, wrap_t), cuts: cx.zip(cy) }
    }

    /// [`SummedAreaTable::box_average`] of a resolved box under the modes it was
    /// resolved with (resolved afresh when it was resolved for another size).
    pub fn resolved_average(&self, r: &ResolvedBox) -> [f64; 4] {
        if r.size != (self.width, self.height) {
            let [x0, y0, x1, y1] = r.b;
            return self.box_average(x0, y0, x1, y1, r.wrap.0, r.wrap.1);
        }
        self.average_of(r)
    }

    fn average_of(&self, r: &ResolvedBox) -> [f64; 4] {
        match self.channels {
            0 => [0.0; 4],
            1 => self.average::<1>(r),
            2 => self.average::<2>(r),
            3 => self.average::<3>(r),
            _ => self.average::<4>(r),
        }
    }

    /// The average over a box resolved for this table's size.
    fn average<const C: usize>(&self, r: &ResolvedBox) -> [f64; 4] {
        let [x0, y0, x1, y1] = r.b;
        let (ws, wt) = r.wrap;
        let (sum, extent) = match r.cuts {
            Some((cx, cy)) => (self.fast::<C>(&cx, &cy), cx.extent * cy.extent),
            None => {
                let tx = AxisTerms::new(x0, x1, self.width, ws);
                let ty = AxisTerms::new(y0, y1, self.height, wt);
                let mut sum = [0.0; 4];
                sum[..C].copy_from_slice(&self.general::<C>(&tx, &ty));
                (sum, tx.extent * ty.extent)
            }
        };
        let k = self.scale / extent;
        if C == 4 {
            // Every channel stored: slots are the identity.
            return sum.map(|v| v * k);
        }
        let mut out = [0.0; 4];
        for (v, &slot) in sum[..C].iter().zip(&self.source) {
            out[slot & 3] = v * k;
        }
        out
    }

    /// The `C` cells at column `i`, row `j` (in range by construction of the queries).
    #[inline(always)]
    fn cells<T: Copy + Default, const C: usize>(&self, s: &[T], i: u32, j: u32) -> [T; C] {
        let base = j as usize * self.stride + i as usize * C;
        let mut out = [T::default(); C];
        out.copy_from_slice(&s[base..base + C]);
        out
    }

    /// The exact prefixes at column `i`, row `j` from the wrapping table and the coarse
    /// one (module notes).
    #[inline(always)]
    fn exact<const C: usize>(&self, s: &[u32], co: &Coarse, i: u32, j: u32) -> [u64; C] {
        let cb = ((j >> co.shift) as usize * co.cols + (i >> co.shift) as usize) * C;
        let c: [u64; C] = self.cells(&co.data[cb..], 0, 0);
        let v: [u32; C] = self.cells(s, i, j);
        let mut out = [0u64; C];
        for k in 0..C {
            out[k] = c[k] + u64::from(v[k].wrapping_sub(c[k] as u32));
        }
        out
    }

    /// The box's integral per stored channel (slots `C..4` unspecified).
    fn fast<const C: usize>(&self, cx: &Cuts, cy: &Cuts) -> [f64; 4] {
        let widen = |v: [f64; C]| {
            let mut out = [0.0; 4];
            out[..C].copy_from_slice(&v);
            out
        };
        match &self.table {
            Table::U32 { s, coarse } => {
                let area = cx.span() * cy.span();
                match coarse {
                    // Every cell's sum is at most max * area < 2^31.
                    _ if area <= self.direct_area / 2 => {
                        cuts::integral_lanes::<C, true>(s, self.stride, cx, cy)
                    }
                    Some(co) if area > self.direct_area => {
                        widen(cuts::integral::<u64, C>(cx, cy, |i, j| self.exact::<C>(s, co, i, j)))
                    }
                    // Sums below 2^32: wrapping differences are exact.
                    _ => cuts::integral_lanes::<C, false>(s, self.stride, cx, cy),
                }
            }
            Table::F64(s) => widen(cuts::integral::<f64, C>(cx, cy, |i, j| self.cells(s, i, j))),
        }
    }

    fn general<const C: usize>(&self, tx: &AxisTerms, ty: &AxisTerms) -> [f64; C] {
        match &self.table {
            Table::U32 { s, coarse: Some(co) } => terms::weighted_sum::<C>(tx, ty, |i, j| {
                self.exact::<C>(s, co, i, j).map(|v| v.to_f64())
            }),
            Table::U32 { s, coarse: None } => terms::weighted_sum::<C>(tx, ty, |i, j| {
                self.cells::<u32, C>(s, i, j).map(f64::from)
            }),
            Table::F64(s) => terms::weighted_sum::<C>(tx, ty, |i, j| self.cells(s, i, j)),
        }
    }
}

#[cfg(test)]
mod tests;
