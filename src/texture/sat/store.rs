//! Where a table's cells live: large tables in an anonymous memory map advised for
//! transparent huge pages (`madvise(MADV_HUGEPAGE)`), small ones in a `Vec`.
//!
//! A 2048 x 2048 RGBA table is 67 MB. In 4 KiB pages, building it takes 16,000 page
//! faults (the kernel zeroing and mapping each page cost about three quarters of the
//! build), and a box query's four rows, 32 KB apart, are four TLB misses. In 2 MiB
//! pages both nearly vanish (criterion, one thread, 2048 x 2048 RGBA8, measured with
//! glibc's huge-page tunable before this store existed: build 59 -> 14 ms, single box
//! 135 -> 98 ns). Mapped pages come zeroed from the kernel, as `vec![0; n]` would, and
//! the advice is only advice: where the kernel has no transparent huge pages the map
//! behaves as ordinary memory.

use bytemuck::Pod;
use memmap2::{Advice, MmapMut, MmapOptions};
use std::marker::PhantomData;
use std::ops::{Deref, DerefMut};

/// Tables at least this large are mapped (one huge page: smaller ones cannot use any).
const MAP_MIN_BYTES: usize = 2 << 20;

/// `len` zero-initialised cells of `T`.
pub(crate) struct CellStore<T: Pod> {
    cells: Cells<T>,
}

enum Cells<T> {
    Heap(Vec<T>),
    Mapped { map: MmapMut, len: usize, cell: PhantomData<T> },
}

impl<T: Pod> CellStore<T> {
    /// `len` zero cells, mapped in huge pages when large enough (else, or when the map
    /// fails, on the heap).
    pub(crate) fn zeroed(len: usize) -> Self {
        let bytes = len.saturating_mul(std::mem::size_of::<T>());
        if bytes >= MAP_MIN_BYTES && bytes < isize::MAX as usize {
            if let Ok(map) = MmapOptions::new().len(bytes).map_anon() {
                // Advice only: without transparent huge pages the map is plain memory.
                let _ = map.advise(Advice::HugePage);
                return Self { cells: Cells::Mapped { map, len, cell: PhantomData } };
            }
        }
        Self { cells: Cells::Heap(vec![T::zeroed(); len]) }
    }
}

impl<T: Pod> Clone for CellStore<T> {
    fn clone(&self) -> Self {
        let mut copy = Self::zeroed(self.len());
        copy.copy_from_slice(self);
        copy
    }
}

impl<T: Pod> std::fmt::Debug for CellStore<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mapped = matches!(self.cells, Cells::Mapped { .. });
        f.debug_struct("CellStore").field("len", &self.len()).field("mapped", &mapped).finish()
    }
}

impl<T: Pod> Deref for CellStore<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        match &self.cells {
            Cells::Heap(v) => v,
            // A map is page-aligned and `len * size_of::<T>()` bytes long: the cast
            // cannot fail.
            Cells::Mapped { map, len, .. } => {
                bytemuck::cast_slice(&map[..len * std::mem::size_of::<T>()])
            }
        }
    }
}

impl<T: Pod> DerefMut for CellStore<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        match &mut self.cells {
            Cells::Heap(v) => v,
            Cells::Mapped { map, len, .. } => {
                bytemuck::cast_slice_mut(&mut map[..*len * std::mem::size_of::<T>()])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_and_mapped_stores_start_zero_and_keep_what_is_written() {
        for len in [0usize, 5, (MAP_MIN_BYTES / 4) + 3] {
            let mut s = CellStore::<u32>::zeroed(len);
            assert_eq!(s.len(), len);
            assert!(s.iter().all(|&c| c == 0));
            for (k, c) in s.iter_mut().enumerate() {
                *c = k as u32 * 3;
            }
            assert!(s.iter().enumerate().all(|(k, &c)| c == k as u32 * 3));
        }
        let big = CellStore::<f64>::zeroed(MAP_MIN_BYTES / 8);
        assert!(matches!(big.cells, Cells::Mapped { .. }), "a large table is mapped");
        assert_eq!(big[MAP_MIN_BYTES / 8 - 1], 0.0);
    }
}
