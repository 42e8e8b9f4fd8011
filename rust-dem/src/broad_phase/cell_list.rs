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

impl CellList {
    /// All pairs (i, j), i < j, whose centres are closer than `cutoff`
    /// (under periodic images), appended to `pairs` (grouped by bin, not sorted).
    pub fn pairs(&mut self, pos: &[Vec3], cutoff: f64, per: &Periodicity, pairs: &mut Vec<(u32, u32)>) {
        pairs.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        // Bins at least `cutoff` wide; at least 3 along a periodic axis
        // (else neighbouring bins coincide); at most ~2 n bins in total.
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
        let bin3 = |p: &Vec3| -> [usize; 3] {
            let mut b = [0; 3];
            for k in 0..3 {
                b[k] = (((p[k] - lo[k]) * inv_h[k]).max(0.0) as usize).min(nb[k] - 1);
            }
            b
        };
        let flat = |b: [usize; 3]| (b[2] * nb[1] + b[1]) * nb[0] + b[0];

        // Counting sort of the particles into bins.
        self.bin_of.clear();
        self.bin_of.extend(pos.iter().map(|p| flat(bin3(p)) as u32));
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
                    let b = flat([bx, by, bz]);
                    let (s0, s1) = (bin_start[b] as usize, bin_start[b + 1] as usize);
                    if s0 == s1 {
                        continue;
                    }
                    // The distinct neighbouring bins (periodic wrap, no repeats).
                    stencil.clear();
                    for dz in -1i64..=1 {
                        for dy in -1i64..=1 {
                            for dx in -1i64..=1 {
                                let (d, c) = ([dx, dy, dz], [bx, by, bz]);
                                let mut q = [0usize; 3];
                                let mut ok = true;
                                for k in 0..3 {
                                    let v = c[k] as i64 + d[k];
                                    if nb[k] == 1 {
                                        ok &= d[k] == 0;
                                    } else if v < 0 || v >= nb[k] as i64 {
                                        ok &= per.axes[k];
                                        q[k] = v.rem_euclid(nb[k] as i64) as usize;
                                    } else {
                                        q[k] = v as usize;
                                    }
                                }
                                let f = flat(q) as u32;
                                if ok && !stencil.contains(&f) {
                                    stencil.push(f);
                                }
                            }
                        }
                    }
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

    /// Calls `f` with every particle of the last [`CellList::pairs`] whose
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
