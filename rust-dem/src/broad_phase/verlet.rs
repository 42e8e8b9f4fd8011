//! The Verlet neighbour list built from the cell list, with the contact
//! history of every pair and wall contact kept across rebuilds by stable
//! particle ids.

use super::{CellList, Periodicity, spatial_order};
use crate::Vec3;
use crate::contact::History;
use crate::geometry::walls::Walls;
use crate::particles::Particles;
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

/// Key of a contact's history: (smaller id, larger id) for a pair, with the
/// history as seen from the smaller id; (id, WALL | triangle) for a wall.
pub type ContactKey = (u64, u64);

/// Marks wall partners in a [`ContactKey`].
pub const WALL: u64 = 1 << 63;

/// A particle that was not in the last build ([`NeighbourList::remap`]).
pub const NOT_BUILT: u32 = u32::MAX;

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

/// Verlet list: every pair closer than the contact distance plus the mean
/// of the two particles' skins ([`super::skin`]),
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
    /// Skin of each particle at the last build [m].
    skins: Vec<f64>,
    /// False when the list must be rebuilt (particles added, removed, read).
    pub valid: bool,
    /// Histories read from a restart, applied at the next build.
    pub pending: HashMap<ContactKey, History>,
    /// Build positions read from a restart: the first build after it uses
    /// them, so that the list (and the order of its force sums) is exactly
    /// the one of the run that wrote the state.
    pub restore_build: Option<Vec<Vec3>>,
    /// Skins read from a restart, used with `restore_build`.
    pub restore_skins: Option<Vec<f64>>,
    /// Number of builds so far.
    pub builds: u64,
    /// Build in the particles' current order, without the spatial sort (a
    /// decomposed run sorts its owned particles itself and keeps its
    /// ghosts behind them, parallel.rs).
    pub keep_order: bool,
    /// For the next build, when the particle set changed since the last
    /// one while the lists stayed valid (a decomposed run's migration and
    /// new ghosts): each particle's index at the last build, or
    /// [`NOT_BUILT`]. Histories then come from the old lists through it,
    /// except those in `pending` (a migrant's, from its old rank), which
    /// take precedence.
    pub remap: Option<Vec<u32>>,
    cells: CellList,
}

impl NeighbourList {
    /// True when some particle moved more than half its skin since the build.
    pub fn needs_rebuild(&self, pos: &[Vec3], per: &Periodicity) -> bool {
        if !self.valid || self.x_build.len() != pos.len() {
            return true;
        }
        pos.par_iter().zip(self.x_build.par_iter()).zip(self.skins.par_iter()).with_min_len(4096).any(|((x, x0), &s)| {
            let half = 0.5 * s;
            per.separation(x, x0).norm_squared() > half * half
        })
    }

    /// True when the list is invalid or one of the first `n` particles
    /// moved more than half its skin since the build (a decomposed run asks
    /// for its owned particles; their ghosts elsewhere move with them).
    pub fn needs_rebuild_first(&self, pos: &[Vec3], per: &Periodicity, n: usize) -> bool {
        if !self.valid || self.x_build.len() != pos.len() || n > pos.len() {
            return true;
        }
        pos[..n].par_iter().zip(self.x_build[..n].par_iter()).zip(self.skins[..n].par_iter()).with_min_len(4096).any(|((x, x0), &s)| {
            let half = 0.5 * s;
            per.separation(x, x0).norm_squared() > half * half
        })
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

    /// The active histories of particle `i` (its pairs and walls), by key
    /// as [`Self::active`] gives them; empty unless the lists are valid for
    /// the particles as they are.
    pub fn histories_of(&self, p: &Particles, i: usize) -> Vec<(ContactKey, History)> {
        let mut out = Vec::new();
        if !self.valid || self.x_build.len() != p.len() || i >= p.len() {
            return out;
        }
        let id = &p.id;
        let mut pair = |k: usize| {
            let h = self.hist[k];
            if h.damping >= 0.0 {
                let (a, b) = (id[self.pi[k] as usize], id[self.pj[k] as usize]);
                out.push(if a < b { ((a, b), h) } else { ((b, a), h.mirrored()) });
            }
        };
        for k in self.start[i] as usize..self.start[i + 1] as usize {
            pair(k);
        }
        for &k in &self.rev[self.rev_start[i] as usize..self.rev_start[i + 1] as usize] {
            pair(k as usize);
        }
        for s in &self.walls[i] {
            if s.hist.damping >= 0.0 {
                out.push(((id[i], WALL | s.tri as u64), s.hist));
            }
        }
        out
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
    /// `r` is the particle's radius [m].
    pub fn add_wall_candidates(&mut self, i: usize, x: &Vec3, r: f64, walls: &Walls) {
        if !self.valid || i >= self.walls.len() {
            return;
        }
        let reach = r + self.skins[i];
        let mut near = Vec::new();
        walls.candidates_within(x, reach, &mut near);
        for &t in &near {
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

    /// Skins the list was built with (for the restart state).
    pub fn build_skins(&self) -> &[f64] {
        &self.skins
    }

    /// Sort the particles spatially and rebuild the lists; histories follow
    /// their contacts by particle id. `skin` [m] is the shared skin and
    /// `skins` the skin of each particle (in the current order, at least
    /// `skin`; [`super::particle_skins`]), or None: all share `skin`.
    ///
    /// Returns true when the build was the one of a restart (the lists of
    /// the run that wrote the state, from its build positions and skins):
    /// the caller then asks [`Self::needs_rebuild`] again, as that run did
    /// with those lists.
    pub fn rebuild(&mut self, p: &mut Particles, walls: &Walls, skin: f64, skins: Option<&[f64]>, per: &Periodicity) -> bool {
        // Histories follow their contacts. While no particle was added or
        // removed since the last build (the usual case: a rebuild because
        // particles moved), each new pair is looked up in the old lists
        // through the permutation of the spatial sort, with no hashing;
        // otherwise by particle ids from `pending`, kept by `invalidate`.
        let remap = self.remap.take();
        let reuse = self.valid && (remap.is_some() || self.x_build.len() == p.len());
        let known = if reuse && remap.is_none() { HashMap::default() } else { std::mem::take(&mut self.pending) };
        self.pending.clear();
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let cutoff = 2.0 * r_max + skin;
        let (mut build_pos, mut build_skins, restored) = match (self.restore_build.take(), self.restore_skins.take()) {
            (Some(x), Some(s)) if x.len() == p.len() && s.len() == p.len() => (x, s, true),
            (Some(x), None) if x.len() == p.len() => (x, vec![skin; p.len()], true),
            _ => (p.pos.clone(), skins.map_or_else(|| vec![skin; p.len()], <[f64]>::to_vec), false),
        };
        let order: Vec<u32> = if self.keep_order { (0..p.len() as u32).collect() } else { spatial_order(&build_pos, cutoff) };
        if !self.keep_order {
            p.permute(&order);
        }
        let old = reuse.then(|| OldLists {
            start: std::mem::take(&mut self.start),
            pj: std::mem::take(&mut self.pj),
            hist: std::mem::take(&mut self.hist),
            walls: std::mem::take(&mut self.walls),
        });
        build_pos = order.par_iter().with_min_len(4096).map(|&i| build_pos[i as usize]).collect();
        build_skins = order.par_iter().with_min_len(4096).map(|&i| build_skins[i as usize]).collect();
        let n = p.len();
        let fast: Vec<bool> = build_skins.iter().map(|&s| s > skin).collect();
        let any_fast = fast.iter().any(|&f| f);

        // The pairs within their own contact distance plus the skin, of two
        // particles with the shared skin, in rows by the smaller index.
        let (pos, rad) = (&build_pos, &p.radius);
        let fast_ref = &fast;
        let keep = |i: u32, j: u32, d2: f64| {
            let (i, j) = (i as usize, j as usize);
            let lim = rad[i] + rad[j] + skin;
            !(any_fast && (fast_ref[i] || fast_ref[j])) && d2 < lim * lim
        };
        self.cells.rows(pos, cutoff, per, keep, &mut self.start, &mut self.pj);
        if any_fast {
            // The pairs of a fast particle, within r_i + r_j + (s_i + s_j) / 2,
            // from a search around it as wide as its longest pair can be; a
            // pair of two fast particles from the smaller index. Merged into
            // the rows in increasing j.
            let s_max = build_skins.iter().cloned().fold(0.0, f64::max);
            let (cells, sk) = (&self.cells, &build_skins);
            let fast_idx: Vec<u32> = (0..n as u32).filter(|&i| fast[i as usize]).collect();
            let mut extra: Vec<(u32, u32)> = fast_idx
                .par_iter()
                .flat_map_iter(|&f| {
                    let fi = f as usize;
                    let mut out = Vec::new();
                    let range = rad[fi] + r_max + 0.5 * (sk[fi] + s_max);
                    cells.for_each_near(&pos[fi], range, per, |j| {
                        let ju = j as usize;
                        if j == f || (fast[ju] && j < f) {
                            return;
                        }
                        let lim = rad[fi] + rad[ju] + 0.5 * (sk[fi] + sk[ju]);
                        if per.separation(&pos[fi], &pos[ju]).norm_squared() < lim * lim {
                            out.push(if f < j { (f, j) } else { (j, f) });
                        }
                    });
                    out.into_iter()
                })
                .collect();
            extra.par_sort_unstable();
            merge_rows(&mut self.start, &mut self.pj, &extra);
        }
        self.pi.clear();
        self.pi.resize(self.pj.len(), 0);
        {
            let start = &self.start;
            let mut rest = &mut self.pi[..];
            let mut rows = Vec::with_capacity(n);
            for i in 0..n {
                let (row, tail) = rest.split_at_mut((start[i + 1] - start[i]) as usize);
                rows.push((i as u32, row));
                rest = tail;
            }
            rows.into_par_iter().with_min_len(1024).for_each(|(i, row)| row.fill(i));
        }
        let mut count_j = vec![0u32; n + 1];
        for &j in &self.pj {
            count_j[j as usize + 1] += 1;
        }
        let id = &p.id;
        let by_id = |i: u32, j: u32| {
            let (a, b) = (id[i as usize], id[j as usize]);
            if a < b { known.get(&(a, b)).copied() } else { known.get(&(b, a)).map(|h| h.mirrored()) }
        };
        // The index of new particle k at the last build.
        let was = |k: u32| match &remap {
            Some(m) => m[order[k as usize] as usize],
            None => order[k as usize],
        };
        self.hist = self
            .pi
            .par_iter()
            .zip(self.pj.par_iter())
            .map(|(&i, &j)| match &old {
                Some(o) if remap.is_none() => o.pair(order[i as usize], order[j as usize]),
                Some(o) => {
                    let h = if known.is_empty() { None } else { by_id(i, j) };
                    h.unwrap_or_else(|| {
                        let (a, b) = (was(i), was(j));
                        if a == NOT_BUILT || b == NOT_BUILT { History::default() } else { o.pair(a, b) }
                    })
                }
                None => by_id(i, j).unwrap_or_default(),
            })
            .collect();
        for i in 0..n {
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

        let (bp, rad, sk) = (&build_pos, &p.radius, &build_skins);
        self.walls = (0..n)
            .into_par_iter()
            .map(|i| {
                let x = bp[i];
                let reach = rad[i] + sk[i];
                let mut slots = Vec::new();
                let mut near = Vec::new();
                let candidates = if sk[i] > skin {
                    walls.candidates_within(&x, reach, &mut near);
                    &near[..]
                } else {
                    walls.candidates(&x)
                };
                for &t in candidates {
                    if (x - walls.triangles[t].closest_point(&x)).norm_squared() < reach * reach {
                        let by_id = || known.get(&(id[i], WALL | t as u64)).copied();
                        let hist = match &old {
                            Some(o) if remap.is_none() => o.wall(order[i], t as u32),
                            Some(o) => by_id().unwrap_or_else(|| match remap.as_ref().map(|m| m[order[i] as usize]) {
                                Some(a) if a != NOT_BUILT => o.wall(a, t as u32),
                                _ => History::default(),
                            }),
                            None => by_id().unwrap_or_default(),
                        };
                        slots.push(WallSlot { tri: t as u32, hist, closest: Vec3::zeros(), overlap: 0.0, interior: false });
                    }
                }
                slots
            })
            .collect();
        self.x_build = build_pos;
        self.skins = build_skins;
        self.valid = true;
        self.builds += 1;
        restored
    }
}

/// Merge the pairs `extra` (sorted, i < j, none of them in the rows) into
/// the compressed rows `start`, `pj`, each row staying in increasing j.
fn merge_rows(start: &mut [u32], pj: &mut Vec<u32>, extra: &[(u32, u32)]) {
    let n = start.len() - 1;
    let mut merged = Vec::with_capacity(pj.len() + extra.len());
    let mut e = 0;
    let mut row_start = 0u32;
    for i in 0..n {
        let row = &pj[start[i] as usize..start[i + 1] as usize];
        let e0 = e;
        while e < extra.len() && extra[e].0 as usize == i {
            e += 1;
        }
        let (mut a, mut b) = (row.iter().peekable(), extra[e0..e].iter().map(|&(_, j)| j).peekable());
        loop {
            match (a.peek(), b.peek()) {
                (Some(&&x), Some(&y)) => {
                    if x < y {
                        merged.push(x);
                        a.next();
                    } else {
                        merged.push(y);
                        b.next();
                    }
                }
                (Some(&&x), None) => {
                    merged.push(x);
                    a.next();
                }
                (None, Some(&y)) => {
                    merged.push(y);
                    b.next();
                }
                (None, None) => break,
            }
        }
        start[i] = row_start;
        row_start = merged.len() as u32;
    }
    start[n] = row_start;
    *pj = merged;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_rows_keep_increasing_partners() {
        // Rows 0: [2, 5], 1: [], 2: [4], 3: []; extra (0, 1), (0, 7), (1, 3), (3, 4).
        let mut start = vec![0, 2, 2, 3, 3];
        let mut pj = vec![2, 5, 4];
        merge_rows(&mut start, &mut pj, &[(0, 1), (0, 7), (1, 3), (3, 4)]);
        assert_eq!(start, vec![0, 4, 5, 6, 7]);
        assert_eq!(pj, vec![1, 2, 5, 7, 3, 4, 4]);
    }
}
