//! A cell list (uniform bins) over the domain, periodic where the domain
//! is: the candidate pairs closer than a cut-off, and the particles near a
//! point (for the few fast particles whose reach is longer).

use super::Periodicity;
use crate::Vec3;
use rayon::prelude::*;

/// Reusable cell list (bins sorted by counting sort).
#[derive(Debug, Default, Clone)]
pub struct CellList {
    bin_start: Vec<u32>,
    items: Vec<u32>,
    bin_of: Vec<u32>,
    /// The grid of the last [`CellList::pairs`]: lower corner [m], bins per
    /// axis, bins per metre.
    grid: Grid,
}

/// A uniform grid of bins.
#[derive(Debug, Default, Clone, Copy)]
struct Grid {
    lo: Vec3,
    nb: [usize; 3],
    inv_h: Vec3,
}

/// Particles per parallel task of [`CellList::rows`].
const ROWS_PER_TASK: usize = 1024;

impl Grid {
    /// The bin of `p` along each axis (clamped into the grid).
    #[inline]
    fn bin3(&self, p: &Vec3) -> [usize; 3] {
        let mut b = [0; 3];
        for k in 0..3 {
            b[k] = (((p[k] - self.lo[k]) * self.inv_h[k]).max(0.0) as usize).min(self.nb[k] - 1);
        }
        b
    }

    /// Flat index of a bin.
    #[inline]
    fn flat(&self, b: [usize; 3]) -> usize {
        (b[2] * self.nb[1] + b[1]) * self.nb[0] + b[0]
    }

    /// The bin of a flat index.
    #[inline]
    fn unflat(&self, f: usize) -> [usize; 3] {
        let nb = self.nb;
        [f % nb[0], (f / nb[0]) % nb[1], f / (nb[0] * nb[1])]
    }

    /// The distinct bins next to bin `c` along every axis, `c` among them
    /// (periodic wrap, no repeats), into `out`. (Bins of half the cut-off
    /// and two on either side were measured slower in the slab: more bins
    /// to visit for fewer candidates.)
    fn stencil(&self, c: [usize; 3], per: &Periodicity, out: &mut Vec<u32>) {
        let nb = self.nb;
        // The distinct bins along each axis (a periodic axis has 3 bins or
        // more, or one).
        let mut axes = [[0usize; 3]; 3];
        let mut len = [0usize; 3];
        for k in 0..3 {
            let n = nb[k] as i64;
            for d in -1i64..=1 {
                let v = c[k] as i64 + d;
                let q = if n == 1 {
                    if d != 0 {
                        continue;
                    }
                    0
                } else if v < 0 || v >= n {
                    if !per.axes[k] {
                        continue;
                    }
                    v.rem_euclid(n) as usize
                } else {
                    v as usize
                };
                axes[k][len[k]] = q;
                len[k] += 1;
            }
        }
        out.clear();
        for &z in &axes[2][..len[2]] {
            for &y in &axes[1][..len[1]] {
                for &x in &axes[0][..len[0]] {
                    out.push(self.flat([x, y, z]) as u32);
                }
            }
        }
    }
}

impl CellList {
    /// Sort the particles `pos` into bins at least `cutoff` [m] wide
    /// (periodic where `per` is), so that a particle's partners closer than
    /// `cutoff` are in its bin or the next ones; the grid is kept for the
    /// queries below.
    fn bin(&mut self, pos: &[Vec3], cutoff: f64, per: &Periodicity) {
        let n = pos.len();
        // Bins at least `cutoff` wide; along a periodic axis at least 3 of
        // them (else the stencil wraps onto itself) or one; at most ~2 n
        // bins in total.
        let mut nb = [1usize; 3];
        let mut lo = Vec3::repeat(f64::MAX);
        let mut hi = Vec3::repeat(f64::MIN);
        for p in pos {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        for k in 0..3 {
            if per.axes[k] {
                lo[k] = per.lo[k];
                hi[k] = per.lo[k] + per.len[k];
            }
            let ext = (hi[k] - lo[k]).max(cutoff);
            nb[k] = ((ext / cutoff).floor() as usize).clamp(1, 1 << 10);
            if per.axes[k] && nb[k] < 3 {
                nb[k] = 1;
            }
        }
        while nb[0] * nb[1] * nb[2] > 2 * n + 64 {
            let k = (0..3).max_by_key(|&k| nb[k]).unwrap();
            nb[k] = nb[k].div_ceil(2);
            if per.axes[k] && nb[k] < 3 {
                nb[k] = 1;
            }
        }
        let mut inv_h = Vec3::zeros();
        for k in 0..3 {
            inv_h[k] = nb[k] as f64 / (hi[k] - lo[k]).max(cutoff);
        }
        self.grid = Grid { lo, nb, inv_h };
        let total = nb[0] * nb[1] * nb[2];
        let grid = self.grid;

        // Counting sort of the particles into bins (each bin's particles in
        // increasing index order).
        self.bin_of.clear();
        self.bin_of.par_extend(pos.par_iter().with_min_len(4096).map(|p| grid.flat(grid.bin3(p)) as u32));
        self.bin_start.clear();
        self.bin_start.resize(total + 1, 0);
        for &b in &self.bin_of {
            self.bin_start[b as usize + 1] += 1;
        }
        for b in 0..total {
            self.bin_start[b + 1] += self.bin_start[b];
        }
        self.items.clear();
        self.items.resize(n, 0);
        let mut fill = self.bin_start.clone();
        for (i, &b) in self.bin_of.iter().enumerate() {
            self.items[fill[b as usize] as usize] = i as u32;
            fill[b as usize] += 1;
        }
    }

    /// All pairs (i, j), i < j, whose centres are closer than `cutoff`
    /// (under periodic images), appended to `pairs` (grouped by bin, not sorted).
    pub fn pairs(&mut self, pos: &[Vec3], cutoff: f64, per: &Periodicity, pairs: &mut Vec<(u32, u32)>) {
        pairs.clear();
        if pos.len() < 2 {
            self.bin_start.clear();
            return;
        }
        self.bin(pos, cutoff, per);
        let grid = self.grid;
        let nb = grid.nb;
        let c2 = cutoff * cutoff;
        let (bin_start, items) = (&self.bin_start, &self.items);
        // One task per z-y row of bins, rows in order: the pairs come out in
        // the same order whatever the number of threads.
        let rows: Vec<Vec<(u32, u32)>> = (0..nb[2] * nb[1])
            .into_par_iter()
            .map(|row| {
                let (bz, by) = (row / nb[1], row % nb[1]);
                let mut out = Vec::new();
                let mut stencil: Vec<u32> = Vec::with_capacity(27);
                for bx in 0..nb[0] {
                    let b = grid.flat([bx, by, bz]);
                    let (s0, s1) = (bin_start[b] as usize, bin_start[b + 1] as usize);
                    if s0 == s1 {
                        continue;
                    }
                    grid.stencil([bx, by, bz], per, &mut stencil);
                    for &i in &items[s0..s1] {
                        let p = &pos[i as usize];
                        for &nbin in &stencil {
                            let (t0, t1) = (bin_start[nbin as usize] as usize, bin_start[nbin as usize + 1] as usize);
                            for &j in &items[t0..t1] {
                                if j > i && per.separation(p, &pos[j as usize]).norm_squared() < c2 {
                                    out.push((i, j));
                                }
                            }
                        }
                    }
                }
                out
            })
            .collect();
        pairs.reserve(rows.iter().map(Vec::len).sum());
        for r in rows {
            pairs.extend(r);
        }
    }

    /// The pairs of a neighbour list in compressed rows: for every particle
    /// i in index order, the particles j > i in its and the neighbouring
    /// bins (closer than `cutoff` [m] can only be there) that `keep(i, j,
    /// |x_i - x_j|^2)` accepts, in increasing j. Row i is
    /// `pj[start[i]..start[i + 1]]`. The rows do not depend on the binning
    /// or the number of threads; each pair is tested once, from its smaller
    /// index, in parallel over the particles.
    pub fn rows(
        &mut self,
        pos: &[Vec3],
        cutoff: f64,
        per: &Periodicity,
        keep: impl Fn(u32, u32, f64) -> bool + Sync,
        start: &mut Vec<u32>,
        pj: &mut Vec<u32>,
    ) {
        let n = pos.len();
        start.clear();
        start.resize(n + 1, 0);
        pj.clear();
        if n < 2 {
            self.bin_start.clear();
            return;
        }
        self.bin(pos, cutoff, per);
        let grid = self.grid;
        let (bin_start, items, bin_of) = (&self.bin_start, &self.items, &self.bin_of);
        // Particles are spatially sorted, so neighbours in index order
        // mostly share a bin: each task keeps the stencil of its last bin.
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(ROWS_PER_TASK))
            .into_par_iter()
            .map(|c| {
                let (i0, i1) = (c * ROWS_PER_TASK, ((c + 1) * ROWS_PER_TASK).min(n));
                let mut counts = Vec::with_capacity(i1 - i0);
                let mut out = Vec::with_capacity(8 * (i1 - i0));
                let mut stencil: Vec<u32> = Vec::with_capacity(27);
                let mut last_bin = u32::MAX;
                for i in i0..i1 {
                    let b = bin_of[i];
                    if b != last_bin {
                        grid.stencil(grid.unflat(b as usize), per, &mut stencil);
                        last_bin = b;
                    }
                    let row0 = out.len();
                    let p = &pos[i];
                    let iu = i as u32;
                    for &nbin in &stencil {
                        let bin = &items[bin_start[nbin as usize] as usize..bin_start[nbin as usize + 1] as usize];
                        // A bin's particles are in increasing index order.
                        for &j in &bin[bin.partition_point(|&j| j <= iu)..] {
                            let d2 = per.separation(p, &pos[j as usize]).norm_squared();
                            if keep(iu, j, d2) {
                                out.push(j);
                            }
                        }
                    }
                    out[row0..].sort_unstable();
                    counts.push((out.len() - row0) as u32);
                }
                (counts, out)
            })
            .collect();
        pj.reserve(chunks.iter().map(|c| c.1.len()).sum());
        let mut i = 0;
        for (counts, out) in chunks {
            for c in counts {
                start[i + 1] = start[i] + c;
                i += 1;
            }
            pj.extend_from_slice(&out);
        }
    }

    /// Calls `f` with every particle of the last [`CellList::pairs`] or
    /// [`CellList::rows`] whose
    /// bin meets the box of half-width `range` [m] around `x` (periodic where
    /// `per` is), each once: a superset of those within `range` of `x`.
    pub fn for_each_near(&self, x: &Vec3, range: f64, per: &Periodicity, mut f: impl FnMut(u32)) {
        let Grid { lo, nb, inv_h } = self.grid;
        if self.bin_start.len() < 2 {
            return;
        }
        // The distinct bins along each axis.
        let mut axes: [Vec<usize>; 3] = Default::default();
        for k in 0..3 {
            let a = ((x[k] - range - lo[k]) * inv_h[k]).floor() as i64;
            let b = ((x[k] + range - lo[k]) * inv_h[k]).floor() as i64;
            let n = nb[k] as i64;
            axes[k] = if per.axes[k] {
                if b - a + 1 >= n { (0..nb[k]).collect() } else { (a..=b).map(|v| v.rem_euclid(n) as usize).collect() }
            } else {
                (a.clamp(0, n - 1)..=b.clamp(0, n - 1)).map(|v| v as usize).collect()
            };
        }
        for &bz in &axes[2] {
            for &by in &axes[1] {
                for &bx in &axes[0] {
                    let bin = (bz * nb[1] + by) * nb[0] + bx;
                    for &j in &self.items[self.bin_start[bin] as usize..self.bin_start[bin + 1] as usize] {
                        f(j);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn cell_list_finds_exactly_the_brute_force_pairs() {
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(1.0, 1.0, 0.12), axes: [false, false, true] };
        let mut rng = SplitMix64::new(3);
        let pos: Vec<Vec3> = (0..500).map(|_| Vec3::new(rng.uniform(), rng.uniform(), 0.12 * rng.uniform())).collect();
        let cut = 0.05;
        let mut got = Vec::new();
        CellList::default().pairs(&pos, cut, &per, &mut got);
        let mut want = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if per.separation(&pos[i], &pos[j]).norm() < cut {
                    want.push((i as u32, j as u32));
                }
            }
        }
        got.sort();
        assert_eq!(got, want);
        assert!(!want.is_empty());
    }

    #[test]
    fn rows_are_exactly_the_brute_force_pairs_in_order() {
        // Periodic along x and z (z three bins thick, x many), walls in y;
        // enough particles for several parallel tasks.
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(1.0, 1.0, 0.16), axes: [true, false, true] };
        let mut rng = SplitMix64::new(11);
        let pos: Vec<Vec3> = (0..3000).map(|_| Vec3::new(rng.uniform(), rng.uniform(), 0.16 * rng.uniform())).collect();
        let cut = 0.05;
        // A filter that drops some pairs, as the neighbour list's does.
        let keep = |i: u32, j: u32, d2: f64| d2 < cut * cut && !(i + j).is_multiple_of(5);
        let (mut start, mut pj) = (Vec::new(), Vec::new());
        CellList::default().rows(&pos, cut, &per, keep, &mut start, &mut pj);
        let mut want_start = vec![0u32];
        let mut want = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if keep(i as u32, j as u32, per.separation(&pos[i], &pos[j]).norm_squared()) {
                    want.push(j as u32);
                }
            }
            want_start.push(want.len() as u32);
        }
        assert!(want.len() > 3000, "too few pairs to test: {}", want.len());
        assert_eq!(start, want_start);
        assert_eq!(pj, want);
    }

    #[test]
    fn box_query_finds_every_particle_within_its_range() {
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(1.0, 1.0, 0.12), axes: [true, false, true] };
        let mut rng = SplitMix64::new(5);
        let pos: Vec<Vec3> = (0..800).map(|_| Vec3::new(rng.uniform(), rng.uniform(), 0.12 * rng.uniform())).collect();
        let mut cells = CellList::default();
        cells.pairs(&pos, 0.05, &per, &mut Vec::new());
        for (q, range) in [(0usize, 0.05), (1, 0.17), (2, 0.4), (3, 0.01)] {
            let x = pos[q];
            let mut got = Vec::new();
            cells.for_each_near(&x, range, &per, |j| got.push(j));
            let n = got.len();
            got.sort();
            got.dedup();
            assert_eq!(got.len(), n, "a particle was visited twice");
            let want: Vec<u32> = (0..pos.len() as u32).filter(|&j| per.separation(&x, &pos[j as usize]).norm() < range).collect();
            assert!(!want.is_empty());
            for j in want {
                assert!(got.binary_search(&j).is_ok(), "particle {j} within {range} of particle {q} not visited");
            }
        }
    }

}
