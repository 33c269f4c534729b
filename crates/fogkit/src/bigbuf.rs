//! A zeroed, record-sized `f64` buffer on transparent huge pages.
//!
//! A fresh 80 MB buffer (the phase of 10⁷ samples) costs about 20 000
//! page faults of 4 KiB on its first write, each zeroing its page: 80 ms
//! on the machine of BENCHMARKS.md ("session 4"), a quarter of an Allan
//! curve's time. Where the kernel gives transparent huge pages on request
//! (Linux in `madvise` mode, the usual default), a buffer of 2 MiB pages
//! takes 40 faults and about 22 ms for the same 80 MB. So a buffer of at
//! least [`MAPPED_MIN_BYTES`] is an anonymous mapping (`memmap2`, no
//! `unsafe` here) advised `MADV_HUGEPAGE`; a smaller one, or one whose
//! mapping fails, is an ordinary zeroed vector. The contents are the same
//! either way: zeros, then what the caller writes.

use std::ops::{Deref, DerefMut};

/// Buffers of at least this many bytes are mapped (smaller ones come from
/// the allocator, which reuses freed memory without faults).
pub const MAPPED_MIN_BYTES: usize = 4 << 20;

/// A zeroed `[f64]` of a fixed length ([`ZeroedF64::new`]).
#[derive(Debug)]
pub struct ZeroedF64(Store);

#[derive(Debug)]
enum Store {
    Heap(Vec<f64>),
    /// `len` values at the start of a page-aligned anonymous mapping.
    Mapped(memmap2::MmapMut, usize),
}

impl ZeroedF64 {
    /// `len` zeros; `None` if the memory cannot be had.
    ///
    /// # Examples
    /// ```
    /// use fogkit::bigbuf::ZeroedF64;
    /// let mut b = ZeroedF64::new(1 << 20).unwrap(); // 8 MiB: mapped
    /// assert!(b.iter().all(|&v| v == 0.0));
    /// b[7] = 2.5;
    /// assert_eq!((b.len(), b[7]), (1 << 20, 2.5));
    /// assert_eq!(ZeroedF64::new(3).unwrap().to_vec(), vec![0.0; 3]);
    /// ```
    pub fn new(len: usize) -> Option<Self> {
        let bytes = len.checked_mul(8)?;
        if bytes >= MAPPED_MIN_BYTES {
            if let Some(m) = mapped(bytes) {
                return Some(ZeroedF64(Store::Mapped(m, len)));
            }
        }
        bytemuck::allocation::try_zeroed_vec(len)
            .ok()
            .map(|v| ZeroedF64(Store::Heap(v)))
    }

    /// The values as a vector (a copy for a mapped buffer).
    pub fn into_vec(self) -> Vec<f64> {
        match self.0 {
            Store::Heap(v) => v,
            Store::Mapped(..) => self.to_vec(),
        }
    }
}

/// An anonymous mapping of `bytes`, advised for huge pages, whose start is
/// aligned for `f64` (as a mapping's page-aligned start always is).
fn mapped(bytes: usize) -> Option<memmap2::MmapMut> {
    let mut m = memmap2::MmapOptions::new().len(bytes).map_anon().ok()?;
    // (advice only: without huge pages the buffer still works, on 4 KiB pages)
    #[cfg(target_os = "linux")]
    let _ = m.advise(memmap2::Advice::HugePage);
    bytemuck::try_cast_slice_mut::<u8, f64>(&mut m[..]).ok()?;
    Some(m)
}

impl Deref for ZeroedF64 {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        match &self.0 {
            Store::Heap(v) => v,
            // (the cast cannot fail: checked in `mapped`)
            Store::Mapped(m, len) => &bytemuck::cast_slice(&m[..])[..*len],
        }
    }
}

impl DerefMut for ZeroedF64 {
    fn deref_mut(&mut self) -> &mut [f64] {
        match &mut self.0 {
            Store::Heap(v) => v,
            Store::Mapped(m, len) => &mut bytemuck::cast_slice_mut(&mut m[..])[..*len],
        }
    }
}

impl Clone for ZeroedF64 {
    fn clone(&self) -> Self {
        match ZeroedF64::new(self.len()) {
            Some(mut b) => {
                b.copy_from_slice(self);
                b
            }
            None => ZeroedF64(Store::Heap(self.to_vec())),
        }
    }
}

impl PartialEq for ZeroedF64 {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapped_and_heap_buffers_hold_what_is_written() {
        for len in [0, 1, 1000, MAPPED_MIN_BYTES / 8 - 1, MAPPED_MIN_BYTES / 8 + 3] {
            let mut b = ZeroedF64::new(len).unwrap();
            assert_eq!(b.len(), len);
            assert!(b.iter().all(|&v| v.to_bits() == 0));
            for (i, v) in b.iter_mut().enumerate() {
                *v = i as f64;
            }
            let v = b.into_vec();
            assert_eq!(v.len(), len);
            assert!(v.iter().enumerate().all(|(i, &x)| x == i as f64));
        }
        assert!(matches!(
            ZeroedF64::new(MAPPED_MIN_BYTES / 8).unwrap().0,
            Store::Mapped(..)
        ));
        assert!(matches!(ZeroedF64::new(10).unwrap().0, Store::Heap(_)));
        assert!(ZeroedF64::new(usize::MAX / 4).is_none());
    }
}
