//! Broad phase: a cell list (uniform bins) over the domain, periodic where
//! the domain is, giving the candidate pairs closer than a cut-off.

use crate::Vec3;

/// Periodic box: which axes are periodic and their lengths.
#[derive(Debug, Clone, Copy)]
pub struct Periodicity {
    /// Lower corner of the domain [m].
    pub lo: Vec3,
    /// Domain length per axis [m].
    pub len: Vec3,
    /// Periodic axes.
    pub axes: [bool; 3],
}

impl Periodicity {
    /// Shortest separation `a - b` under the periodic images.
    #[inline]
    pub fn separation(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = a - b;
        for k in 0..3 {
            if self.axes[k] {
                d[k] -= self.len[k] * (d[k] / self.len[k]).round();
            }
        }
        d
    }

    /// Map `x` into the primary box along the periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vec3) {
        for k in 0..3 {
            if self.axes[k] {
                let s = ((x[k] - self.lo[k]) / self.len[k]).floor();
                x[k] -= s * self.len[k];
                // Round-off can leave x exactly at the upper bound.
                if x[k] >= self.lo[k] + self.len[k] {
                    x[k] = self.lo[k];
                }
            }
        }
    }
}

/// Reusable cell list.
#[derive(Debug, Default, Clone)]
pub struct CellList {
    head: Vec<u32>,
    next: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl CellList {
    /// All pairs (i, j), i < j, whose centres are closer than `cutoff`
    /// (under periodic images), appended to `pairs`.
    pub fn pairs(&mut self, pos: &[Vec3], cutoff: f64, per: &Periodicity, pairs: &mut Vec<(u32, u32)>) {
        pairs.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        // Bins at least `cutoff` wide; at least 3 along a periodic axis
        // (else neighbouring bins coincide); at most ~2 n bins in total.
        let mut nb = [1usize; 3];
        let mut h = Vec3::zeros();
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
            h[k] = ext / nb[k] as f64;
        }
        while nb[0] * nb[1] * nb[2] > 2 * n + 64 {
            let k = (0..3).max_by_key(|&k| nb[k]).unwrap();
            nb[k] = nb[k].div_ceil(2);
            h[k] = (hi[k] - lo[k]).max(cutoff) / nb[k] as f64;
            if per.axes[k] && nb[k] < 3 {
                nb[k] = 1;
                h[k] = per.len[k];
            }
        }
        let total = nb[0] * nb[1] * nb[2];
        self.head.clear();
        self.head.resize(total, NONE);
        self.next.clear();
        self.next.resize(n, NONE);
        let bin_of = |p: &Vec3| -> [usize; 3] {
            let mut b = [0; 3];
            for k in 0..3 {
                b[k] = (((p[k] - lo[k]) / h[k]).max(0.0) as usize).min(nb[k] - 1);
            }
            b
        };
        let flat = |b: [usize; 3]| (b[2] * nb[1] + b[1]) * nb[0] + b[0];
        for (i, p) in pos.iter().enumerate() {
            let b = flat(bin_of(p));
            self.next[i] = self.head[b];
            self.head[b] = i as u32;
        }
        let c2 = cutoff * cutoff;
        let mut neighbours: Vec<usize> = Vec::with_capacity(27);
        for (i, p) in pos.iter().enumerate() {
            let b = bin_of(p);
            neighbours.clear();
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let d = [dx, dy, dz];
                        let mut q = [0usize; 3];
                        let mut ok = true;
                        for k in 0..3 {
                            let v = b[k] as i64 + d[k];
                            if nb[k] == 1 {
                                if d[k] != 0 {
                                    ok = false;
                                }
                                q[k] = 0;
                            } else if v < 0 || v >= nb[k] as i64 {
                                if per.axes[k] {
                                    q[k] = v.rem_euclid(nb[k] as i64) as usize;
                                } else {
                                    ok = false;
                                }
                            } else {
                                q[k] = v as usize;
                            }
                        }
                        if ok {
                            let f = flat(q);
                            if !neighbours.contains(&f) {
                                neighbours.push(f);
                            }
                        }
                    }
                }
            }
            for &f in &neighbours {
                let mut j = self.head[f];
                while j != NONE {
                    if (j as usize) > i && per.separation(p, &pos[j as usize]).norm_squared() < c2 {
                        pairs.push((i as u32, j));
                    }
                    j = self.next[j as usize];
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
    fn wrap_maps_into_the_box() {
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(1.0, 1.0, 2.0), axes: [false, false, true] };
        let mut x = Vec3::new(5.0, 0.5, -0.5);
        per.wrap(&mut x);
        assert_eq!(x, Vec3::new(5.0, 0.5, 1.5));
    }
}
