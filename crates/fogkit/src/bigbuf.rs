//! A record-sized `f64` vector on transparent huge pages.
//!
//! A fresh 80 MB buffer (10⁷ samples) costs about 20 000 page faults of
//! 4 KiB on its first write, each zeroing its page: 80 ms on the machine of
//! BENCHMARKS.md ("session 4"). Where
//! the kernel gives transparent huge pages on request (Linux in `madvise`
//! mode, the usual default), a buffer of 2 MiB pages takes 40 faults and
//! about 22 ms for the same 80 MB. So [`F64Vec`] keeps a capacity of at
//! least [`MAPPED_MIN_BYTES`] in an anonymous mapping (`memmap2`, no
//! `unsafe` here) advised `MADV_HUGEPAGE`, and a smaller one (or one whose
//! mapping fails) in an ordinary vector. The values are the same either way.

use std::ops::{Deref, DerefMut};

/// Capacities of at least this many bytes are mapped (smaller ones come
/// from the allocator, which reuses freed memory without faults).
pub const MAPPED_MIN_BYTES: usize = 4 << 20;

/// The memory could not be had.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoMemory;

/// A growable `[f64]`, as `Vec<f64>` (the operations a record reader and
/// the phase of a record need), whose large capacities are on huge pages.
///
/// # Examples
/// ```
/// use fogkit::bigbuf::F64Vec;
/// let mut v = F64Vec::new();
/// v.try_reserve_exact(1 << 20).unwrap(); // 8 MiB: mapped
/// v.extend_from_slice(&[1.0, 2.0]);
/// v.push(3.0);
/// assert_eq!(&v[..], &[1.0, 2.0, 3.0]);
/// assert_eq!(F64Vec::zeroed(3).unwrap().into_vec(), vec![0.0; 3]);
/// assert_eq!(F64Vec::from(vec![5.0]).len(), 1);
/// ```
#[derive(Debug, Default)]
pub struct F64Vec(Store);

#[derive(Debug)]
enum Store {
    Heap(Vec<f64>),
    /// `len` values at the start of a page-aligned anonymous mapping (its
    /// capacity: as many values as it has bytes for).
    Mapped {
        map: memmap2::MmapMut,
        len: usize,
    },
}

impl Default for Store {
    fn default() -> Self {
        Store::Heap(Vec::new())
    }
}

impl From<Vec<f64>> for F64Vec {
    fn from(v: Vec<f64>) -> Self {
        F64Vec(Store::Heap(v))
    }
}

impl F64Vec {
    /// Empty, with no capacity.
    pub fn new() -> Self {
        F64Vec::default()
    }

    /// `len` zeros.
    pub fn zeroed(len: usize) -> Result<Self, NoMemory> {
        if let Some(map) = mapped(len) {
            return Ok(F64Vec(Store::Mapped { map, len }));
        }
        bytemuck::allocation::try_zeroed_vec(len)
            .map(|v| F64Vec(Store::Heap(v)))
            .map_err(|()| NoMemory)
    }

    /// Values it holds without growing.
    pub fn capacity(&self) -> usize {
        match &self.0 {
            Store::Heap(v) => v.capacity(),
            Store::Mapped { map, .. } => map.len() / 8,
        }
    }

    /// Room for `additional` more values, exactly (as
    /// `Vec::try_reserve_exact`).
    pub fn try_reserve_exact(&mut self, additional: usize) -> Result<(), NoMemory> {
        let want = self.len().checked_add(additional).ok_or(NoMemory)?;
        if want <= self.capacity() {
            return Ok(());
        }
        if let Some(mut map) = mapped(want) {
            let len = self.len();
            values_mut(&mut map)[..len].copy_from_slice(self);
            self.0 = Store::Mapped { map, len };
            return Ok(());
        }
        match &mut self.0 {
            Store::Heap(v) => v.try_reserve_exact(additional).map_err(|_| NoMemory),
            // (a larger mapping failed: so would a vector of that size)
            Store::Mapped { .. } => Err(NoMemory),
        }
    }

    /// Room for `additional` more values, growing by at least doubling (as
    /// `Vec::try_reserve`).
    pub fn try_reserve(&mut self, additional: usize) -> Result<(), NoMemory> {
        let want = self.len().checked_add(additional).ok_or(NoMemory)?;
        if want <= self.capacity() {
            return Ok(());
        }
        let grown = want.max(self.capacity().saturating_mul(2));
        self.try_reserve_exact(grown - self.len())
    }

    /// Appends `v` (grows as `try_reserve`; panics where that fails, as a
    /// vector aborts).
    pub fn extend_from_slice(&mut self, v: &[f64]) {
        self.try_reserve(v.len()).expect("memory for the values");
        match &mut self.0 {
            Store::Heap(h) => h.extend_from_slice(v),
            Store::Mapped { map, len } => {
                values_mut(map)[*len..*len + v.len()].copy_from_slice(v);
                *len += v.len();
            }
        }
    }

    /// Appends `v` (see [`F64Vec::extend_from_slice`]).
    pub fn push(&mut self, v: f64) {
        self.extend_from_slice(&[v]);
    }

    /// The values as a vector (a copy where they are mapped).
    pub fn into_vec(self) -> Vec<f64> {
        match self.0 {
            Store::Heap(v) => v,
            Store::Mapped { .. } => self.to_vec(),
        }
    }
}

/// Bytes between the writes of [`F64Vec::prefault`]: a 4 KiB page (with
/// huge pages, the first of a 2 MiB page's writes faults it in whole).
const PAGE: usize = 4096;

impl F64Vec {
    /// Touches every page of the mapped capacity beyond the values, on all
    /// threads, before a reader fills it: the faults that zero the pages
    /// are then taken in parallel rather than one page at a time by the
    /// reader's copies. Each touch writes a 0 byte where the zeroed mapping
    /// has one, so no value changes; a heap store is left as it is.
    ///
    /// # Examples
    /// ```
    /// use fogkit::bigbuf::F64Vec;
    /// let mut v = F64Vec::new();
    /// v.try_reserve_exact(1 << 20).unwrap();
    /// v.extend_from_slice(&[1.0]);
    /// v.prefault();
    /// v.extend_from_slice(&vec![2.0; (1 << 20) - 1]);
    /// assert_eq!((v[0], v[1], v.len()), (1.0, 2.0, 1 << 20));
    /// ```
    pub fn prefault(&mut self) {
        use rayon::prelude::*;
        if let Store::Mapped { map, len } = &mut self.0 {
            map[*len * 8..]
                .par_chunks_mut(512 * PAGE)
                .for_each(|c| c.iter_mut().step_by(PAGE).for_each(|b| *b = 0));
        }
    }
}

/// An anonymous zeroed mapping of `len` f64, advised for huge pages; `None`
/// below [`MAPPED_MIN_BYTES`] or where it cannot be had.
fn mapped(len: usize) -> Option<memmap2::MmapMut> {
    let bytes = len.checked_mul(8)?;
    if bytes < MAPPED_MIN_BYTES {
        return None;
    }
    let mut m = memmap2::MmapOptions::new().len(bytes).map_anon().ok()?;
    // (advice only: without huge pages the buffer still works, on 4 KiB pages)
    #[cfg(target_os = "linux")]
    let _ = m.advise(memmap2::Advice::HugePage);
    // (a mapping's start is page-aligned, so this cast cannot fail; the
    // other casts of it rely on this check)
    bytemuck::try_cast_slice_mut::<u8, f64>(&mut m[..]).ok()?;
    Some(m)
}

/// A mapping from [`mapped`] as the values it has room for.
fn values_mut(map: &mut memmap2::MmapMut) -> &mut [f64] {
    bytemuck::cast_slice_mut(&mut map[..])
}

impl Deref for F64Vec {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        match &self.0 {
            Store::Heap(v) => v,
            Store::Mapped { map, len } => &bytemuck::cast_slice(&map[..])[..*len],
        }
    }
}

impl DerefMut for F64Vec {
    fn deref_mut(&mut self) -> &mut [f64] {
        match &mut self.0 {
            Store::Heap(v) => v,
            Store::Mapped { map, len } => &mut values_mut(map)[..*len],
        }
    }
}

impl Clone for F64Vec {
    fn clone(&self) -> Self {
        let mut c = F64Vec::new();
        if c.try_reserve_exact(self.len()).is_err() {
            return F64Vec(Store::Heap(self.to_vec()));
        }
        c.extend_from_slice(self);
        c
    }
}

impl PartialEq for F64Vec {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapped_and_heap_vectors_hold_what_is_written() {
        let big = MAPPED_MIN_BYTES / 8;
        for len in [0, 1, 1000, big - 1, big + 3] {
            let mut b = F64Vec::zeroed(len).unwrap();
            assert_eq!(b.len(), len);
            assert!(b.iter().all(|&v| v.to_bits() == 0));
            for (i, v) in b.iter_mut().enumerate() {
                *v = i as f64;
            }
            assert_eq!(b.clone(), b);
            let v = b.into_vec();
            assert_eq!(v.len(), len);
            assert!(v.iter().enumerate().all(|(i, &x)| x == i as f64));
        }
        assert!(matches!(
            F64Vec::zeroed(big).unwrap().0,
            Store::Mapped { .. }
        ));
        assert!(matches!(F64Vec::zeroed(10).unwrap().0, Store::Heap(_)));
        assert_eq!(F64Vec::zeroed(usize::MAX / 4), Err(NoMemory));
    }

    #[test]
    fn grows_from_heap_to_mapped_keeping_the_values() {
        let mut v = F64Vec::new();
        let mut want = Vec::new();
        for k in 0..(MAPPED_MIN_BYTES / 8 / 1000 * 3) {
            let chunk: Vec<f64> = (0..1000).map(|i| (k * 1000 + i) as f64).collect();
            v.try_reserve(chunk.len()).unwrap();
            v.extend_from_slice(&chunk);
            want.extend_from_slice(&chunk);
        }
        v.push(-1.0);
        want.push(-1.0);
        assert!(matches!(v.0, Store::Mapped { .. }));
        assert!(v.capacity() >= v.len());
        assert_eq!(&v[..], &want[..]);
        let mut exact = F64Vec::new();
        exact.try_reserve_exact(MAPPED_MIN_BYTES / 8 + 1).unwrap();
        assert_eq!(exact.capacity(), MAPPED_MIN_BYTES / 8 + 1);
        assert_eq!(exact.try_reserve_exact(usize::MAX), Err(NoMemory));
    }
}
