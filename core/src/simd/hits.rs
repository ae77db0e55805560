//! The buffer of hits a neighbour search fills ([`Hits`]) and the vector passes read, in
//! groups of four.

use glam::DVec3;

/// Hits [`Hits`] holds (a multiple of the vector lanes' 4, and at least a batch).
pub(crate) const HIT_CAPACITY: usize = 128;

/// Scratch for [`crate::grid::GridView::scan`]: compacted hits, up to [`HIT_CAPACITY`], as
/// partner index and separation (`r²` is recomputed from it: a store costs more). Make one per
/// task and reuse it (clearing it per call would cost more than the scan of a short run). Its
/// indices start at 0, so they stay valid for any non-empty particle array a scan fills them
/// from.
#[derive(Clone, Debug)]
pub struct Hits {
    pub(crate) len: usize,
    pub(crate) j: [u32; HIT_CAPACITY],
    pub(crate) dx: [f64; HIT_CAPACITY],
    pub(crate) dy: [f64; HIT_CAPACITY],
    pub(crate) dz: [f64; HIT_CAPACITY],
}

impl Hits {
    /// Hands the hits up to the last whole group of four to `flush`, then keeps only the rest
    /// (at most three), moved to the front. So every hit is handed over at an index that is
    /// its count among a particle's hits modulo four, wherever the flushes fall: the lanes of
    /// the partial sums in [`crate::simd`] do not depend on when the buffer fills.
    #[inline(always)]
    pub(crate) fn flush_groups<F: FnMut(&Hits) + ?Sized>(&mut self, flush: &mut F) {
        let (len, whole) = (self.len, self.len & !3);
        self.len = whole;
        flush(self);
        for (to, from) in (whole..len).enumerate() {
            self.j[to] = self.j[from];
            self.dx[to] = self.dx[from];
            self.dy[to] = self.dy[from];
            self.dz[to] = self.dz[from];
        }
        self.len = len - whole;
    }

    /// `r²` of hit `k`, as the search rounded it (`DVec3::dot`: `(dx² + dy²) + dz²`).
    #[inline(always)]
    pub(crate) fn r2(&self, k: usize) -> f64 {
        let d = self.d(k);
        d.dot(d)
    }

    /// Replaces these hits by those of `from` whose partner passes `keep`, in order (without
    /// a branch per hit). Every index stays one of `from`'s.
    #[inline(always)]
    pub(crate) fn keep_from<F: Fn(usize) -> bool>(&mut self, from: &Hits, keep: F) {
        let mut m = 0;
        for k in 0..from.len {
            let j = from.j[k];
            self.j[m] = j;
            (self.dx[m], self.dy[m], self.dz[m]) = (from.dx[k], from.dy[k], from.dz[k]);
            m += keep(j as usize) as usize;
        }
        self.len = m;
    }

    /// The separation `x_i - x_j` of hit `k`.
    #[inline(always)]
    pub(crate) fn d(&self, k: usize) -> DVec3 {
        DVec3::new(self.dx[k], self.dy[k], self.dz[k])
    }
}

impl Default for Hits {
    fn default() -> Self {
        Hits {
            len: 0,
            j: [0; HIT_CAPACITY],
            dx: [0.0; HIT_CAPACITY],
            dy: [0.0; HIT_CAPACITY],
            dz: [0.0; HIT_CAPACITY],
        }
    }
}
