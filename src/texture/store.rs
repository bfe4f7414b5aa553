//! Where large texture data lives: summed-area tables and decoded texels of 2 MiB and
//! more in an anonymous memory map advised for transparent huge pages
//! (`madvise(MADV_HUGEPAGE)`), smaller ones in a `Vec`.
//!
//! Mapping matters twice. Dropping a map returns its pages to the kernel at once,
//! whereas glibc keeps freed heap blocks of a few tens of MB: its mmap threshold rises
//! to the size of the last large block freed (up to 32 MiB) and its trim threshold to
//! twice that, so a decoded 2048 x 2048 image freed after its table is built stays in
//! the process (DamagedHelmet at 1080p: ~36 MB of the peak before texels were mapped).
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

/// `len` cells of `T` (texels or table cells), mapped when large. Dereferences to a
/// slice; compares, clones and prints as one.
pub struct Store<T: Pod> {
    cells: Cells<T>,
}

enum Cells<T> {
    Heap(Vec<T>),
    Mapped { map: MmapMut, len: usize, cell: PhantomData<T> },
}

impl<T: Pod> Store<T> {
    /// `len` zero cells, mapped in huge pages when large enough (else, or when the map
    /// fails, on the heap).
    pub fn zeroed(len: usize) -> Self {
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

impl<T: Pod> From<Vec<T>> for Store<T> {
    /// Keeps the vector as it is, on the heap (no copy).
    fn from(v: Vec<T>) -> Self {
        Self { cells: Cells::Heap(v) }
    }
}

impl<T: Pod> FromIterator<T> for Store<T> {
    /// Collects on the heap (as `Vec`).
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        Vec::from_iter(iter).into()
    }
}

impl<T: Pod> From<&[T]> for Store<T> {
    /// A copy of `values`, mapped when large.
    fn from(values: &[T]) -> Self {
        let mut s = Self::zeroed(values.len());
        s.copy_from_slice(values);
        s
    }
}

impl<T: Pod + PartialEq> PartialEq for Store<T> {
    fn eq(&self, other: &Self) -> bool {
        self[..] == other[..]
    }
}

impl<T: Pod> Clone for Store<T> {
    fn clone(&self) -> Self {
        Self::from(&self[..])
    }
}

impl<T: Pod + std::fmt::Debug> std::fmt::Debug for Store<T> {
    /// Small stores print their values (test failures show them); large ones their shape.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mapped = matches!(self.cells, Cells::Mapped { .. });
        if self.len() <= 64 {
            return f.debug_list().entries(self.iter()).finish();
        }
        f.debug_struct("Store").field("len", &self.len()).field("mapped", &mapped).finish()
    }
}

impl<T: Pod> Deref for Store<T> {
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

impl<T: Pod> DerefMut for Store<T> {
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
            let mut s = Store::<u32>::zeroed(len);
            assert_eq!(s.len(), len);
            assert!(s.iter().all(|&c| c == 0));
            for (k, c) in s.iter_mut().enumerate() {
                *c = k as u32 * 3;
            }
            assert!(s.iter().enumerate().all(|(k, &c)| c == k as u32 * 3));
        }
        let big = Store::<f64>::zeroed(MAP_MIN_BYTES / 8);
        assert!(matches!(big.cells, Cells::Mapped { .. }), "a large table is mapped");
        assert_eq!(big[MAP_MIN_BYTES / 8 - 1], 0.0);
    }

    #[test]
    fn copies_into_a_map_equal_the_vector_they_came_from() {
        let values: Vec<u16> =
            (0..MAP_MIN_BYTES as u32).map(|k| k.wrapping_mul(7919) as u16).collect();
        let mapped = Store::from(&values[..]);
        assert!(matches!(mapped.cells, Cells::Mapped { .. }));
        let heap = Store::from(values);
        assert!(matches!(heap.cells, Cells::Heap(_)));
        assert!(mapped == heap && mapped.clone() == heap);
        let mut other = heap.clone();
        other[12345] ^= 1;
        assert!(other != mapped, "one differing value makes the stores differ");
    }
}
