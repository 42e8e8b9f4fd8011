//! Broad phase: a cell list (uniform bins) over the domain, periodic where
//! the domain is, giving the candidate pairs closer than a cut-off; and the
//! Verlet neighbour list built from it, with the contact history of every
//! pair and wall contact kept across rebuilds by stable particle ids.

use crate::Vec3;
use crate::contact::History;
use crate::particles::Particles;
use crate::walls::Walls;
use rayon::prelude::*;
use std::collections::HashMap as StdHashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Hasher for contact keys (pairs of u64 ids): a multiply-rotate mix, far
/// cheaper than the default SipHash (these maps are internal, not exposed to
/// untrusted keys). The maps' contents and lookups do not depend on it.
#[derive(Default, Clone, Copy)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(*b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// Map from contact keys to histories.
pub type HashMap<K, V> = StdHashMap<K, V, BuildHasherDefault<KeyHasher>>;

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
                // Both points lie in the box, so |d| < L: one shift at most.
                let l = self.len[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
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

/// Reusable cell list (bins sorted by counting sort).
#[derive(Debug, Default, Clone)]
pub struct CellList {
    bin_start: Vec<u32>,
    items: Vec<u32>,
    bin_of: Vec<u32>,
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
}

/// Key of a contact's history: (smaller id, larger id) for a pair, with the
/// history as seen from the smaller id; (id, WALL | triangle) for a wall.
pub type ContactKey = (u64, u64);

/// Marks wall partners in a [`ContactKey`].
pub const WALL: u64 = 1 << 63;

/// One candidate wall triangle of a particle, with its contact history and
/// the scratch of the current step.
#[derive(Debug, Clone, Copy)]
pub struct WallSlot {
    /// Triangle index in [`Walls`].
    pub tri: u32,
    /// Contact history (default: not in contact).
    pub hist: History,
    /// Closest point of the triangle this step [m].
    pub closest: Vec3,
    /// Overlap this step [m] (<= 0: no contact).
    pub overlap: f64,
    /// The closest point is inside the face (not on an edge or vertex).
    pub interior: bool,
}

/// Verlet list: every pair closer than the contact distance plus the skin,
/// stored by the smaller index (CSR), with a reverse index for gathering the
/// forces on the larger one; and the candidate wall triangles per particle.
#[derive(Debug, Default)]
pub struct NeighbourList {
    /// First pair of particle i (n + 1 entries).
    pub start: Vec<u32>,
    /// Smaller index of each pair.
    pub pi: Vec<u32>,
    /// Larger index of each pair.
    pub pj: Vec<u32>,
    /// History of each pair, as seen from `pi`.
    pub hist: Vec<History>,
    /// For particle j: offsets into `rev` (n + 1 entries).
    pub rev_start: Vec<u32>,
    /// Pairs in which the particle is `pj`.
    pub rev: Vec<u32>,
    /// Candidate wall triangles per particle.
    pub walls: Vec<Vec<WallSlot>>,
    /// Positions at the last build.
    x_build: Vec<Vec3>,
    /// False when the list must be rebuilt (particles added, removed, read).
    pub valid: bool,
    /// Histories read from a restart, applied at the next build.
    pub pending: HashMap<ContactKey, History>,
    /// Build positions read from a restart: the first build after it uses
    /// them, so that the list (and the order of its force sums) is exactly
    /// the one of the run that wrote the state.
    pub restore_build: Option<Vec<Vec3>>,
    /// Number of builds so far.
    pub builds: u64,
    cells: CellList,
    scratch: Vec<(u32, u32)>,
}

impl NeighbourList {
    /// True when some particle moved more than half the skin since the build.
    pub fn needs_rebuild(&self, pos: &[Vec3], skin: f64, per: &Periodicity) -> bool {
        if !self.valid || self.x_build.len() != pos.len() {
            return true;
        }
        let lim2 = 0.25 * skin * skin;
        pos.par_iter().zip(self.x_build.par_iter()).with_min_len(4096).any(|(x, x0)| per.separation(x, x0).norm_squared() > lim2)
    }

    /// Histories of the contacts active now, by key.
    pub fn active(&self, p: &Particles) -> HashMap<ContactKey, History> {
        let mut map = self.pending.clone();
        if self.x_build.len() != p.len() {
            // Indices are stale (particles were added or removed since the
            // build): the lists were invalidated and their ids taken already.
            return map;
        }
        let (pi, pj, id) = (&self.pi, &self.pj, &p.id);
        let pairs: Vec<(ContactKey, History)> = self
            .hist
            .par_iter()
            .enumerate()
            .filter(|(_, h)| h.damping >= 0.0)
            .map(|(k, h)| {
                let (a, b) = (id[pi[k] as usize], id[pj[k] as usize]);
                (if a < b { (a, b) } else { (b, a) }, if a < b { *h } else { h.mirrored() })
            })
            .collect();
        map.reserve(pairs.len());
        map.extend(pairs);
        for (i, slots) in self.walls.iter().enumerate() {
            for s in slots {
                if s.hist.damping >= 0.0 {
                    map.insert((p.id[i], WALL | s.tri as u64), s.hist);
                }
            }
        }
        map
    }

    /// Keep the active histories by id before the particle indices change
    /// (removal, insertion); the next build restores them.
    pub fn invalidate(&mut self, p: &Particles) {
        if self.valid {
            self.pending = self.active(p);
        }
        self.valid = false;
    }

    /// A particle that wrapped across a periodic plane needs the wall
    /// triangles of its new side as candidates too (its old ones stay until
    /// the next build, so their histories can pass on).
    pub fn add_wall_candidates(&mut self, i: usize, x: &Vec3, reach: f64, walls: &Walls) {
        if !self.valid || i >= self.walls.len() {
            return;
        }
        for &t in walls.candidates(x) {
            let slots = &mut self.walls[i];
            if slots.iter().all(|s| s.tri as usize != t) && (x - walls.triangles[t].closest_point(x)).norm_squared() < reach * reach {
                slots.push(WallSlot { tri: t as u32, hist: History::default(), closest: Vec3::zeros(), overlap: 0.0, interior: false });
            }
        }
    }

    /// Positions the list was built from (for the restart state).
    pub fn build_positions(&self) -> &[Vec3] {
        &self.x_build
    }

    /// Sort the particles spatially and rebuild the lists; histories follow
    /// their contacts by particle id.
    pub fn rebuild(&mut self, p: &mut Particles, walls: &Walls, skin: f64, per: &Periodicity) {
        // Histories follow their contacts. While no particle was added or
        // removed since the last build (the usual case: a rebuild because
        // particles moved), each new pair is looked up in the old lists
        // through the permutation of the spatial sort, with no hashing;
        // otherwise by particle ids from `pending`, kept by `invalidate`.
        let reuse = self.valid && self.x_build.len() == p.len();
        let known = if reuse { HashMap::default() } else { std::mem::take(&mut self.pending) };
        self.pending.clear();
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let cutoff = 2.0 * r_max + skin;
        let mut build_pos = match self.restore_build.take() {
            Some(x) if x.len() == p.len() => x,
            _ => p.pos.clone(),
        };
        let order = spatial_order(&build_pos, cutoff);
        p.permute(&order);
        let old = reuse.then(|| OldLists {
            start: std::mem::take(&mut self.start),
            pj: std::mem::take(&mut self.pj),
            hist: std::mem::take(&mut self.hist),
            walls: std::mem::take(&mut self.walls),
        });
        build_pos = order.iter().map(|&i| build_pos[i as usize]).collect();
        let n = p.len();

        self.cells.pairs(&build_pos, cutoff, per, &mut self.scratch);
        // Group by the smaller index (CSR), then by the larger: a fixed order
        // of the force sums whatever the binning.
        // Keep only pairs within their own contact distance plus the skin.
        let (pos, rad) = (&build_pos, &p.radius);
        self.scratch.retain(|&(i, j)| {
            let (i, j) = (i as usize, j as usize);
            let lim = rad[i] + rad[j] + skin;
            per.separation(&pos[i], &pos[j]).norm_squared() < lim * lim
        });
        // Counting sort by i, then each particle's short list by j: the order
        // (and so the order of the force sums) is fixed whatever the binning.
        {
            let mut count = vec![0u32; n + 1];
            for &(i, _) in &self.scratch {
                count[i as usize + 1] += 1;
            }
            for i in 0..n {
                count[i + 1] += count[i];
            }
            let seg = count.clone();
            let mut sorted = vec![(0u32, 0u32); self.scratch.len()];
            for &(i, j) in &self.scratch {
                let slot = &mut count[i as usize];
                sorted[*slot as usize] = (i, j);
                *slot += 1;
            }
            for i in 0..n {
                sorted[seg[i] as usize..seg[i + 1] as usize].sort_unstable_by_key(|&(_, j)| j);
            }
            self.scratch = sorted;
        }
        self.pi.clear();
        self.pj.clear();
        self.hist.clear();
        self.start.clear();
        self.start.resize(n + 1, 0);
        let mut count_j = vec![0u32; n + 1];
        for &(i, j) in &self.scratch {
            self.pi.push(i);
            self.pj.push(j);
            self.start[i as usize + 1] += 1;
            count_j[j as usize + 1] += 1;
        }
        let id = &p.id;
        self.hist = self
            .scratch
            .par_iter()
            .map(|&(i, j)| match &old {
                Some(o) => o.pair(order[i as usize], order[j as usize]),
                None => {
                    let (a, b) = (id[i as usize], id[j as usize]);
                    let h = if a < b { known.get(&(a, b)).copied() } else { known.get(&(b, a)).map(|h| h.mirrored()) };
                    h.unwrap_or_default()
                }
            })
            .collect();
        for i in 0..n {
            self.start[i + 1] += self.start[i];
            count_j[i + 1] += count_j[i];
        }
        self.rev_start = count_j.clone();
        self.rev.clear();
        self.rev.resize(self.pi.len(), 0);
        for (k, &j) in self.pj.iter().enumerate() {
            let slot = &mut count_j[j as usize];
            self.rev[*slot as usize] = k as u32;
            *slot += 1;
        }

        let (bp, rad) = (&build_pos, &p.radius);
        self.walls = (0..n)
            .into_par_iter()
            .map(|i| {
                let x = bp[i];
                let reach = rad[i] + skin;
                let mut slots = Vec::new();
                for &t in walls.candidates(&x) {
                    if (x - walls.triangles[t].closest_point(&x)).norm_squared() < reach * reach {
                        let hist = match &old {
                            Some(o) => o.wall(order[i], t as u32),
                            None => known.get(&(id[i], WALL | t as u64)).copied().unwrap_or_default(),
                        };
                        slots.push(WallSlot { tri: t as u32, hist, closest: Vec3::zeros(), overlap: 0.0, interior: false });
                    }
                }
                slots
            })
            .collect();
        self.x_build = build_pos;
        self.valid = true;
        self.builds += 1;
    }
}

/// The lists of the previous build, indexed by the particle order of that
/// build.
struct OldLists {
    start: Vec<u32>,
    pj: Vec<u32>,
    hist: Vec<History>,
    walls: Vec<Vec<WallSlot>>,
}

impl OldLists {
    /// History of the contact of old particles `a` and `b`, oriented from `a`
    /// to `b`; the default when they were not in contact.
    fn pair(&self, a: u32, b: u32) -> History {
        let (row, col) = if a < b { (a, b) } else { (b, a) };
        let (s, e) = (self.start[row as usize] as usize, self.start[row as usize + 1] as usize);
        match self.pj[s..e].binary_search(&col) {
            Ok(k) if self.hist[s + k].damping >= 0.0 => {
                let h = self.hist[s + k];
                if a < b { h } else { h.mirrored() }
            }
            _ => History::default(),
        }
    }

    /// History of old particle `a` with wall triangle `tri`.
    fn wall(&self, a: u32, tri: u32) -> History {
        self.walls[a as usize].iter().find(|w| w.tri == tri && w.hist.damping >= 0.0).map_or_else(History::default, |w| w.hist)
    }
}

/// A permutation that sorts particles by the bins of a grid of spacing `h`,
/// with the longest axis of the particle cloud varying slowest, so that
/// particles near in space are near in memory (random memory order was
/// measured 6x slower for the pair forces).
pub fn spatial_order(pos: &[Vec3], h: f64) -> Vec<u32> {
    if pos.is_empty() {
        return Vec::new();
    }
    let mut lo = Vec3::repeat(f64::MAX);
    let mut hi = Vec3::repeat(f64::MIN);
    for p in pos {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let ext = hi - lo;
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&a, &b| ext[b].partial_cmp(&ext[a]).unwrap_or(std::cmp::Ordering::Equal));
    let n: Vec<u64> = (0..3).map(|a| ((ext[a] / h) as u64).clamp(0, 1 << 20) + 1).collect();
    let key = |p: &Vec3| -> u64 {
        let b = |a: usize| (((p[a] - lo[a]) / h) as u64).min(n[a] - 1);
        (b(axes[0]) * n[axes[1]] + b(axes[1])) * n[axes[2]] + b(axes[2])
    };
    let mut keyed: Vec<(u64, u32)> = pos.par_iter().enumerate().map(|(i, p)| (key(p), i as u32)).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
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
