//! The parallel bulk path of [`Hampel`](super::Hampel): whole final blocks
//! that lie inside one input slice are despiked on rayon's pool, straight
//! into the output vector, with the same per-block functions as the serial
//! path (so the same numbers).

use super::{block_limit, block_medians, despiked, Despiked, HampelConfig, Scratch};
use rayon::iter::plumbing::{
    bridge, Consumer, Folder, Producer, ProducerCallback, UnindexedConsumer,
};
use rayon::iter::{IndexedParallelIterator, ParallelIterator};

/// Despike `nb` whole final blocks of `block_len` from global index
/// `first`, all inside `xs` (global indices from `base`), in parallel:
/// rayon writes the outputs in place; each parallel piece computes the
/// blocks it touches with the same functions as `Hampel::process_block`.
pub(super) fn bulk(
    cfg: &HampelConfig,
    xs: &[f64],
    base: usize,
    first: usize,
    nb: usize,
    out: &mut Vec<Despiked>,
) {
    use rayon::prelude::*;
    out.par_extend(Bulk {
        cfg,
        xs,
        base,
        first,
        a: first,
        b: first + nb * cfg.block_len,
    });
}

/// Whether [`bulk`] of `nb` blocks runs in more than one piece (rayon
/// splits a piece in two only where both halves keep
/// [`Producer::min_len`]); in one, it would only add rayon's per-sample
/// folding to the serial path's work.
pub(super) fn splits(cfg: &HampelConfig, nb: usize) -> bool {
    nb * cfg.block_len >= 2 * min_len(cfg)
}

/// [`Producer::min_len`] of [`Bulk`]: pieces of at least 8 blocks (and
/// 16384 samples), so that the blocks computed twice at piece boundaries
/// cost little.
fn min_len(cfg: &HampelConfig) -> usize {
    (8 * cfg.block_len).max(1 << 14)
}

/// Outputs for global samples `[a, b)` of the whole blocks from `first`.
#[derive(Clone, Copy)]
pub(super) struct Bulk<'a> {
    pub(super) cfg: &'a HampelConfig,
    pub(super) xs: &'a [f64],
    pub(super) base: usize,
    pub(super) first: usize,
    pub(super) a: usize,
    pub(super) b: usize,
}

impl<'a> ParallelIterator for Bulk<'a> {
    type Item = Despiked;
    fn drive_unindexed<C: UnindexedConsumer<Despiked>>(self, consumer: C) -> C::Result {
        bridge(self, consumer)
    }
    fn opt_len(&self) -> Option<usize> {
        Some(self.b - self.a)
    }
}

impl<'a> IndexedParallelIterator for Bulk<'a> {
    fn len(&self) -> usize {
        self.b - self.a
    }
    fn drive<C: Consumer<Despiked>>(self, consumer: C) -> C::Result {
        bridge(self, consumer)
    }
    fn with_producer<CB: ProducerCallback<Despiked>>(self, callback: CB) -> CB::Output {
        callback.callback(self)
    }
}

impl<'a> Producer for Bulk<'a> {
    type Item = Despiked;
    type IntoIter = BulkIter<'a>;
    fn into_iter(self) -> BulkIter<'a> {
        BulkIter {
            p: self,
            front: Loaded::default(),
            back: Loaded::default(),
            sc: Scratch::default(),
        }
    }
    fn min_len(&self) -> usize {
        min_len(self.cfg)
    }
    fn split_at(self, index: usize) -> (Self, Self) {
        let mid = self.a + index;
        (Bulk { b: mid, ..self }, Bulk { a: mid, ..self })
    }
    /// Block by block: the outputs of a block's part in `[a, b)` go to
    /// the folder as one slice-backed iterator.
    fn fold_with<F: Folder<Despiked>>(self, mut folder: F) -> F {
        let mut l = Loaded::default();
        let mut sc = Scratch::default();
        let mut i = self.a;
        while i < self.b && !folder.full() {
            self.load(i, &mut l, &mut sc);
            let e = l.end.min(self.b);
            let x = &self.xs[i - self.base..e - self.base];
            let m = &l.med[i - l.start..e - l.start];
            let limit = l.limit;
            folder = folder.consume_iter(x.iter().zip(m).map(|(&xi, &mi)| despiked(xi, mi, limit)));
            i = e;
        }
        folder
    }
}

/// One block's running medians and limit `T · s_b`.
#[derive(Default)]
struct Loaded {
    start: usize,
    end: usize,
    med: Vec<f64>,
    limit: f64,
}

impl Bulk<'_> {
    /// Load the block that holds sample `i` into `l`.
    fn load(&self, i: usize, l: &mut Loaded, sc: &mut Scratch) {
        let len = self.cfg.block_len;
        let s = self.first + (i - self.first) / len * len;
        l.med.clear();
        l.med.resize(len, 0.0);
        block_medians(
            self.xs,
            self.base,
            s,
            None,
            self.cfg.window,
            &mut l.med,
            &mut sc.sorted,
        );
        let x = &self.xs[s - self.base..s + len - self.base];
        l.limit = block_limit(self.cfg, x, &l.med, &mut sc.abs);
        l.start = s;
        l.end = s + len;
    }
}

/// Sequential iterator of one piece, block by block.
pub(super) struct BulkIter<'a> {
    p: Bulk<'a>,
    front: Loaded,
    back: Loaded,
    sc: Scratch,
}

impl Iterator for BulkIter<'_> {
    type Item = Despiked;
    #[inline]
    fn next(&mut self) -> Option<Despiked> {
        let i = self.p.a;
        if i == self.p.b {
            return None;
        }
        if i >= self.front.end || self.front.med.is_empty() {
            self.p.load(i, &mut self.front, &mut self.sc);
        }
        self.p.a = i + 1;
        let f = &self.front;
        Some(despiked(
            self.p.xs[i - self.p.base],
            f.med[i - f.start],
            f.limit,
        ))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.p.b - self.p.a;
        (n, Some(n))
    }
}

impl ExactSizeIterator for BulkIter<'_> {}

impl DoubleEndedIterator for BulkIter<'_> {
    fn next_back(&mut self) -> Option<Despiked> {
        if self.p.a == self.p.b {
            return None;
        }
        let i = self.p.b - 1;
        if i < self.back.start || i >= self.back.end || self.back.med.is_empty() {
            self.p.load(i, &mut self.back, &mut self.sc);
        }
        self.p.b = i;
        let l = &self.back;
        Some(despiked(
            self.p.xs[i - self.p.base],
            l.med[i - l.start],
            l.limit,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Hampel, HampelConfig};
    use super::*;
    use crate::Stage;

    #[test]
    fn bulk_path_matches_serial_blocks() {
        use rayon::prelude::*;
        let cfg = HampelConfig {
            block_len: 50,
            threshold: 3.0,
            ..Default::default()
        };
        let x: Vec<f64> = (0..10_000)
            .map(|i| (((i * 7919) % 101) as f64 - 50.0) + if i % 97 == 0 { 400.0 } else { 0.0 })
            .collect();
        let serial = Hampel::new(cfg).unwrap().run(&x); // too few blocks to split
        let nb = (x.len() - 50 - 25) / 50 + 1;
        // from the record start, and from block 3 of a slice starting at 120
        for (base, first) in [(0, 0), (120, 150)] {
            let nbk = nb - first / 50;
            let mut out = Vec::new();
            bulk(&cfg, &x[base..], base, first, nbk, &mut out);
            assert_eq!(out.len(), nbk * 50);
            assert_eq!(out[..], serial[first..first + nbk * 50]);
        }
        // the reverse iterator agrees too
        let it = Bulk {
            cfg: &cfg,
            xs: &x,
            base: 0,
            first: 0,
            a: 0,
            b: nb * 50,
        };
        let mut rev: Vec<Despiked> = it.rev().collect();
        rev.reverse();
        assert_eq!(rev[..], serial[..nb * 50]);
    }
}
