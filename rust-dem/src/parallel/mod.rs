//! The DEM decomposed over MPI ranks (docs/parallel.md). Each rank owns the
//! particles whose centres lie in its part of the domain ([`Split`]): a box
//! of a grid of equal boxes (the DEM-only runner), or the cells of its
//! processor of the decomposed mesh (the coupled solver). Behind its own
//! particles it holds ghost copies of the other ranks' particles that lie
//! within the halo of its part's bounding box.
//!
//! The particle arrays of a rank are `[owned | ghosts]`. The neighbour list
//! is built over both, so an owned particle meets every partner it can
//! touch; its force is the one it gets from all of them. A pair of an owned
//! particle and a ghost is evaluated on both ranks, each keeping the force
//! on its own particle and the pair's history as seen there. Ghosts are not
//! integrated: before every force evaluation their position, velocity, spin
//! and damping sum are sent again by their owners ([`Decomposed::forward`]).
//!
//! Ownership changes only when the neighbour list is rebuilt, on every rank
//! at once ([`Decomposed::redistribute`]): particles that left their box
//! move to the rank of their new box with the histories of their contacts,
//! and the ghosts are chosen afresh. The halo is the contact distance plus
//! the largest skin, 2 r_max + s_max: a particle farther than that from a
//! box cannot touch one of its owned particles before the next rebuild
//! (each moves less than half its skin until then), which is the Verlet
//! list's own argument.
//!
//! The whole scene is gathered on rank 0 to be written ([`Decomposed::gather`]):
//! a restart state is the serial one, read by any number of ranks.

pub mod comm;

pub use comm::Comm;
#[cfg(feature = "mpi")]
pub use comm::Universe;

use crate::Vec3;
use crate::broad_phase::verlet::NOT_BUILT;
use crate::broad_phase::skin::{shared_quantile, skins_at};
use crate::broad_phase::{ContactKey, HashMap, NeighbourList, Periodicity, WALL, spatial_order};
use crate::contact::{History, SubState};
use crate::error::{DemError, Result};
use crate::particles::Particles;
use comm::{bits, word};

/// The split of the domain: `n` equal boxes per axis over the mesh's
/// bounding box; rank `ix + nx (iy + ny iz)` owns box (ix, iy, iz).
#[derive(Debug, Clone)]
pub struct Domain {
    /// Boxes per axis.
    pub n: [usize; 3],
    /// Lower corner of the bounding box [m].
    pub lo: Vec3,
    /// Its size [m].
    pub len: Vec3,
}

/// Distance from `x` to the interval [a, b] (0 inside).
#[inline]
fn gap(x: f64, a: f64, b: f64) -> f64 {
    if x < a {
        a - x
    } else if x > b {
        x - b
    } else {
        0.0
    }
}

/// Squared distance from `x` to the box `(a, b)`, the shortest over the
/// periodic images.
pub fn box_dist2(x: &Vec3, (a, b): &(Vec3, Vec3), per: &Periodicity) -> f64 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let mut d = gap(x[k], a[k], b[k]);
        if per.axes[k] {
            let l = per.len[k];
            d = d.min(gap(x[k] + l, a[k], b[k])).min(gap(x[k] - l, a[k], b[k]));
        }
        d2 += d * d;
    }
    d2
}

/// How the domain is split over the ranks.
#[derive(Debug, Clone)]
pub enum Split {
    /// A grid of equal boxes (the DEM-only runner, from decomposeParDict's n).
    Boxes(Domain),
    /// The cells of a decomposed mesh (the coupled solver, from decomposePar):
    /// the processor of each cell of the undecomposed mesh, and the bounding
    /// box of each processor's cells (where its particles can be).
    Cells {
        /// Processor of each cell.
        processor: Vec<u32>,
        /// Bounding box of each processor's cells [m].
        bounds: Vec<(Vec3, Vec3)>,
    },
}

impl Split {
    /// Number of parts.
    pub fn ranks(&self) -> usize {
        match self {
            Split::Boxes(d) => d.ranks(),
            Split::Cells { bounds, .. } => bounds.len(),
        }
    }

    /// The rank owning a particle at `x` in `cell`.
    pub fn owner(&self, x: &Vec3, cell: usize) -> usize {
        match self {
            Split::Boxes(d) => d.owner(x),
            Split::Cells { processor, .. } => processor[cell] as usize,
        }
    }

    /// Squared distance from `x` to the part of rank `r` (to its bounding
    /// box, for cells), the shortest over the periodic images.
    pub fn dist2(&self, x: &Vec3, r: usize, per: &Periodicity) -> f64 {
        match self {
            Split::Boxes(d) => d.dist2(x, r, per),
            Split::Cells { bounds, .. } => box_dist2(x, &bounds[r], per),
        }
    }
}

impl Domain {
    /// The grid `n` over the box `lo`, `lo + len`.
    pub fn new(n: [usize; 3], lo: Vec3, len: Vec3) -> Domain {
        Domain { n, lo, len }
    }

    /// Number of boxes (ranks).
    pub fn ranks(&self) -> usize {
        self.n.iter().product()
    }

    /// The box of the point `x` (clamped: a point on or beyond the bounds
    /// belongs to the box at that end).
    fn index(&self, x: &Vec3) -> [usize; 3] {
        let mut ix = [0usize; 3];
        for k in 0..3 {
            let f = (x[k] - self.lo[k]) / self.len[k] * self.n[k] as f64;
            ix[k] = if f.is_finite() && f > 0.0 { (f as usize).min(self.n[k] - 1) } else { 0 };
        }
        ix
    }

    /// The rank owning the point `x`.
    pub fn owner(&self, x: &Vec3) -> usize {
        let i = self.index(x);
        i[0] + self.n[0] * (i[1] + self.n[1] * i[2])
    }

    /// Corners of the box of rank `r`.
    pub fn bounds(&self, r: usize) -> (Vec3, Vec3) {
        let i = [r % self.n[0], (r / self.n[0]) % self.n[1], r / (self.n[0] * self.n[1])];
        let mut a = Vec3::zeros();
        let mut b = Vec3::zeros();
        for k in 0..3 {
            let h = self.len[k] / self.n[k] as f64;
            a[k] = self.lo[k] + i[k] as f64 * h;
            b[k] = if i[k] + 1 == self.n[k] { self.lo[k] + self.len[k] } else { self.lo[k] + (i[k] + 1) as f64 * h };
        }
        (a, b)
    }

    /// Squared distance from `x` to the box of rank `r`, the shortest over
    /// the periodic images.
    pub fn dist2(&self, x: &Vec3, r: usize, per: &Periodicity) -> f64 {
        box_dist2(x, &self.bounds(r), per)
    }
}

/// Words of a particle that changes rank (everything it carries).
const MIGRANT_WORDS: usize = 23;
/// Words of a ghost (what a contact with it reads, and its skin).
const GHOST_WORDS: usize = 15;
/// Words of a ghost's update before each force evaluation.
const FORWARD_WORDS: usize = 10;
/// Words of one contact history with its key.
const HISTORY_WORDS: usize = 12;

fn push3(out: &mut Vec<f64>, v: &Vec3) {
    out.extend_from_slice(&[v.x, v.y, v.z]);
}

fn get3(w: &[f64]) -> Vec3 {
    Vec3::new(w[0], w[1], w[2])
}

fn pack_particle(p: &Particles, i: usize, out: &mut Vec<f64>) {
    out.push(word(p.id[i]));
    push3(out, &p.pos[i]);
    push3(out, &p.vel[i]);
    push3(out, &p.omega[i]);
    out.push(p.radius[i]);
    out.push(p.mass[i]);
    push3(out, &p.force[i]);
    push3(out, &p.torque[i]);
    out.push(word(p.cell[i] as u64));
    out.push(p.damping[i]);
    push3(out, &p.disp[i]);
}

fn unpack_particle(w: &[f64], p: &mut Particles) {
    p.push(bits(w[0]), get3(&w[1..]), get3(&w[4..]), w[10], w[11], bits(w[18]) as usize);
    let i = p.len() - 1;
    p.omega[i] = get3(&w[7..]);
    p.force[i] = get3(&w[12..]);
    p.torque[i] = get3(&w[15..]);
    p.damping[i] = w[19];
    p.disp[i] = get3(&w[20..]);
}

/// A ghost: what a contact with particle `i` reads, and its skin `skin`.
fn pack_ghost(p: &Particles, i: usize, skin: f64, out: &mut Vec<f64>) {
    out.push(word(p.id[i]));
    push3(out, &p.pos[i]);
    push3(out, &p.vel[i]);
    push3(out, &p.omega[i]);
    out.extend_from_slice(&[p.radius[i], p.mass[i], word(p.cell[i] as u64), p.damping[i], skin]);
}

/// Append the ghost [`pack_ghost`] wrote in `g` to `p`; returns its skin.
fn unpack_ghost(g: &[f64], p: &mut Particles) -> f64 {
    p.push(bits(g[0]), get3(&g[1..]), get3(&g[4..]), g[10], g[11], bits(g[12]) as usize);
    let i = p.len() - 1;
    p.omega[i] = get3(&g[7..]);
    p.damping[i] = g[13];
    g[14]
}

fn pack_history(key: &ContactKey, h: &History, out: &mut Vec<f64>) {
    out.push(word(key.0));
    out.push(word(key.1));
    push3(out, &h.xi);
    out.push(h.damping);
    let s = h.sub.unwrap_or(SubState { lag: 0.0, force: 0.0, disp: 0.0, age: 0 });
    out.extend_from_slice(&[h.sub.is_some() as u8 as f64, s.lag, s.force, s.disp, s.age as f64, h.lasting as u8 as f64]);
}

fn unpack_history(w: &[f64]) -> (ContactKey, History) {
    let sub = (w[6] != 0.0).then(|| SubState { lag: w[7], force: w[8], disp: w[9], age: w[10] as u32 });
    ((bits(w[0]), bits(w[1])), History { xi: get3(&w[2..]), damping: w[5], sub, lasting: w[11] != 0.0 })
}

/// The whole scene gathered on rank 0 ([`Decomposed::gather`]).
#[derive(Debug, Default)]
pub struct Gathered {
    /// Every rank's particles, in id order.
    pub particles: Particles,
    /// Their histories, by key, each from the rank owning its first partner.
    pub history: Vec<(u64, u64, History)>,
    /// Ranks of the run.
    pub ranks: usize,
    /// Each particle's rank.
    pub rank_of: Vec<u32>,
    /// Its place among that rank's particles.
    pub order_of: Vec<u32>,
    /// Every rank's lists were built for its particles as they are (else
    /// `build` and `skins` are empty).
    pub built: bool,
    /// Each particle's position and skin at its lists' build.
    pub build: Vec<Vec3>,
    /// (As `build`.)
    pub skins: Vec<f64>,
    /// The halo of that build [m].
    pub halo: f64,
    /// Each rank's own copy of a pair whose first partner another rank owns.
    pub rank_history: Vec<(u32, u64, u64, History)>,
}

/// The lists' build a restart on as many ranks makes again.
#[derive(Debug)]
struct Restore {
    /// The particles it is for, in their order.
    ids: Vec<u64>,
    build: Vec<Vec3>,
    skins: Vec<f64>,
    halo: f64,
}

/// A message that does not parse: a fault of this code, never of the input.
fn garbled(what: &str, from: usize) -> DemError {
    DemError::State(format!("decomposed DEM: the {what} message from rank {from} is garbled (internal error; please report it)"))
}

/// This rank's part of a decomposed DEM.
#[derive(Debug)]
pub struct Decomposed {
    /// The ranks.
    pub comm: Comm,
    /// The split of the domain.
    pub split: Split,
    /// Particles `[0, owned)` are this rank's; the rest are ghosts.
    pub owned: usize,
    /// Per rank: the owned particles it holds as ghosts, in its order.
    send: Vec<Vec<u32>>,
    /// Per rank: the first ghost it sent here and how many.
    recv: Vec<(usize, usize)>,
    /// Particles this rank handed to another so far.
    pub migrated: u64,
    /// Redistributions so far.
    pub redistributions: u64,
    /// Ghost words received per forward update, summed over the updates
    /// (for the halo figures of docs/parallel.md).
    pub forward_words: u64,
    /// Forward updates so far.
    pub forwards: u64,
    /// The halo of the last redistribution [m].
    pub halo: f64,
    /// A restart's build to make again ([`Self::keep_as_written`]).
    restore: Option<Restore>,
}

impl Decomposed {
    /// This rank of `comm` in the split `domain` (as many boxes as ranks).
    pub fn new(comm: Comm, split: Split) -> Result<Decomposed> {
        if split.ranks() != comm.size() {
            return Err(DemError::Input(format!("the domain is split into {} parts, but the run has {} ranks", split.ranks(), comm.size())));
        }
        let size = comm.size();
        Ok(Decomposed {
            comm,
            split,
            owned: 0,
            send: vec![Vec::new(); size],
            recv: vec![(0, 0); size],
            migrated: 0,
            redistributions: 0,
            forward_words: 0,
            forwards: 0,
            halo: 0.0,
            restore: None,
        })
    }

    /// Keep the particles this rank owns out of a whole scene (every rank
    /// read the same one); their histories stay for the next build.
    pub fn keep_owned(&mut self, p: &mut Particles, list: &mut NeighbourList) {
        list.invalidate(p);
        let me = self.comm.rank();
        let remove: Vec<bool> = p.pos.iter().zip(&p.cell).map(|(x, &c)| self.split.owner(x, c) != me).collect();
        p.retain(&remove);
        self.owned = p.len();
        self.send.iter_mut().for_each(Vec::clear);
        self.recv.iter_mut().for_each(|r| *r = (0, 0));
        list.restore_build = None;
        list.restore_skins = None;
        list.keep_order = true;
    }

    /// True when this rank needs the lists rebuilt: they are invalid, or an
    /// owned particle moved more than half its skin since the build.
    pub fn needs_rebuild(&self, list: &NeighbourList, p: &Particles, per: &Periodicity) -> bool {
        list.needs_rebuild_first(&p.pos, per, self.owned)
    }

    /// The collective step of a rebuild, on every rank at once: drop the
    /// ghosts, hand the particles that left this box to their new ranks
    /// with their contact histories, sort the owned ones spatially and take
    /// the ghosts of the halo from the other ranks. `skin` [m] is the shared
    /// skin; `adaptive` the DEM step [s] when skins follow the speeds
    /// ([`particle_skins`]). Returns the skin of every particle (owned, then
    /// ghosts: the owner's) when adaptive. The histories wait in
    /// `list.pending` for the build that follows.
    pub fn redistribute(&mut self, p: &mut Particles, list: &mut NeighbourList, per: &Periodicity, skin: f64, adaptive: Option<f64>) -> Result<Option<Vec<f64>>> {
        let (me, size) = (self.comm.rank(), self.comm.size());
        // While the lists are valid (no particle added or removed since the
        // build), the histories stay in them and the build after this takes
        // them through each particle's index at the last build; otherwise
        // they were kept by id (NeighbourList::invalidate).
        let fast = list.valid && list.build_positions().len() == p.len();
        let was: Option<HashMap<u64, u32>> = fast.then(|| p.id.iter().enumerate().map(|(k, &id)| (id, k as u32)).collect());
        if !fast {
            list.invalidate(p);
        }

        // Particles that left their part, with every history they take part in.
        let dest: Vec<usize> = p.pos[..self.owned].iter().zip(&p.cell).map(|(x, &c)| self.split.owner(x, c)).collect();
        let leaving: HashMap<u64, usize> = (0..self.owned).filter(|&i| dest[i] != me).map(|i| (p.id[i], dest[i])).collect();
        let mut hist: HashMap<u64, Vec<(ContactKey, History)>> = HashMap::default();
        if !leaving.is_empty() {
            if fast {
                for i in (0..self.owned).filter(|&i| dest[i] != me) {
                    hist.insert(p.id[i], list.histories_of(p, i));
                }
            } else {
                for (k, h) in &list.pending {
                    if leaving.contains_key(&k.0) {
                        hist.entry(k.0).or_default().push((*k, *h));
                    }
                    if k.1 & WALL == 0 && leaving.contains_key(&k.1) {
                        hist.entry(k.1).or_default().push((*k, *h));
                    }
                }
            }
        }
        p.truncate(self.owned);
        let mut send: Vec<Vec<f64>> = vec![Vec::new(); size];
        if !leaving.is_empty() {
            let mut remove = vec![false; p.len()];
            for i in 0..p.len() {
                if dest[i] == me {
                    continue;
                }
                let out = &mut send[dest[i]];
                pack_particle(p, i, out);
                let hs = hist.get(&p.id[i]).map_or(&[][..], |v| &v[..]);
                out.push(hs.len() as f64);
                for (k, h) in hs {
                    pack_history(k, h, out);
                }
                remove[i] = true;
            }
            self.migrated += leaving.len() as u64;
            p.retain(&remove);
        }
        let got = self.comm.exchange(&send)?;
        for (from, w) in got.iter().enumerate() {
            let mut at = 0;
            while at < w.len() {
                if at + MIGRANT_WORDS + 1 > w.len() {
                    return Err(garbled("migration", from));
                }
                unpack_particle(&w[at..at + MIGRANT_WORDS], p);
                let k = w[at + MIGRANT_WORDS] as usize;
                at += MIGRANT_WORDS + 1;
                if at + k * HISTORY_WORDS > w.len() {
                    return Err(garbled("migration", from));
                }
                for _ in 0..k {
                    // The old owner's histories are the ones that were
                    // evaluated with this particle owned: they win over any
                    // this rank kept of it as a ghost.
                    let (key, h) = unpack_history(&w[at..at + HISTORY_WORDS]);
                    list.pending.insert(key, h);
                    at += HISTORY_WORDS;
                }
            }
        }
        self.owned = p.len();

        // The owned particles in spatial order (the serial build sorts the
        // whole scene; here the ghosts stay behind, in the order received).
        let r_local = p.radius.iter().cloned().fold(0.0, f64::max);
        if !p.is_empty() {
            let order = spatial_order(&p.pos, 2.0 * r_local + skin);
            p.permute(&order);
        }
        // Skins from the speeds' quantile over every rank's particles: the
        // serial run's, so that the lists are rebuilt as often.
        let mut skins = match adaptive {
            Some(h) => {
                let speed: Vec<f64> = p.vel.iter().map(|v| v.norm()).collect();
                let send = vec![speed.clone(); self.comm.size()];
                let all: Vec<f64> = self.comm.exchange(&send)?.concat();
                Some(match shared_quantile(&all) {
                    Some(v_q) => skins_at(&speed, skin, h, v_q),
                    None => Vec::new(),
                })
            }
            None => None,
        };
        let s_local = skins.as_ref().map_or(skin, |s| s.iter().cloned().fold(skin, f64::max));
        let mut reach = [r_local, s_local];
        self.comm.max(&mut reach);
        let halo = 2.0 * reach[0] + reach[1];
        self.halo = halo;

        // Ghosts: every owned particle within the halo of another box.
        for s in self.send.iter_mut() {
            s.clear();
        }
        let mut out: Vec<Vec<f64>> = vec![Vec::new(); size];
        for i in 0..p.len() {
            for r in (0..size).filter(|&r| r != me) {
                if self.split.dist2(&p.pos[i], r, per) < halo * halo {
                    self.send[r].push(i as u32);
                    pack_ghost(p, i, skins.as_ref().map_or(skin, |s| s[i]), &mut out[r]);
                }
            }
        }
        let got = self.comm.exchange(&out)?;
        for (from, w) in got.iter().enumerate() {
            if w.len() % GHOST_WORDS != 0 {
                return Err(garbled("ghost", from));
            }
            self.recv[from] = (p.len(), w.len() / GHOST_WORDS);
            for g in w.chunks_exact(GHOST_WORDS) {
                let s = unpack_ghost(g, p);
                if let Some(skins) = skins.as_mut() {
                    skins.push(s);
                }
            }
        }
        if let Some(was) = was {
            list.remap = Some(p.id.iter().map(|id| was.get(id).copied().unwrap_or(NOT_BUILT)).collect());
        }
        self.redistributions += 1;
        Ok(skins)
    }

    /// Send the owners' state of every ghost again (before a force
    /// evaluation without a rebuild): position, velocity, spin, damping sum.
    pub fn forward(&mut self, p: &mut Particles) -> Result<()> {
        let size = self.comm.size();
        let mut out: Vec<Vec<f64>> = vec![Vec::new(); size];
        for (r, list) in self.send.iter().enumerate() {
            let o = &mut out[r];
            o.reserve(list.len() * FORWARD_WORDS);
            for &i in list {
                let i = i as usize;
                push3(o, &p.pos[i]);
                push3(o, &p.vel[i]);
                push3(o, &p.omega[i]);
                o.push(p.damping[i]);
            }
        }
        let got = self.comm.exchange(&out)?;
        for (from, w) in got.iter().enumerate() {
            let (first, count) = self.recv[from];
            if w.len() != count * FORWARD_WORDS || first + count > p.len() {
                return Err(garbled("ghost update", from));
            }
            for (k, g) in w.chunks_exact(FORWARD_WORDS).enumerate() {
                let i = first + k;
                p.pos[i] = get3(g);
                p.vel[i] = get3(&g[3..]);
                p.omega[i] = get3(&g[6..]);
                p.damping[i] = g[9];
            }
            self.forward_words += w.len() as u64;
        }
        self.forwards += 1;
        Ok(())
    }

    /// On every rank: the owned particles of all ranks for which `keep`
    /// holds (by index), with their ids, positions and radii only, in id
    /// order (what an injection must keep clear of).
    pub fn gather_where(&self, p: &Particles, keep: impl Fn(usize) -> bool) -> Result<Particles> {
        let mut msg = Vec::new();
        for i in (0..self.owned).filter(|&i| keep(i)) {
            msg.push(word(p.id[i]));
            push3(&mut msg, &p.pos[i]);
            msg.push(p.radius[i]);
        }
        let send = vec![msg; self.comm.size()];
        let got = self.comm.exchange(&send)?;
        let mut all: Vec<(u64, Vec3, f64)> = Vec::new();
        for (from, w) in got.iter().enumerate() {
            if w.len() % 5 != 0 {
                return Err(garbled("injection", from));
            }
            all.extend(w.chunks_exact(5).map(|g| (bits(g[0]), get3(&g[1..]), g[4])));
        }
        all.sort_by_key(|a| a.0);
        let mut out = Particles::default();
        for (id, x, r) in all {
            out.push(id, x, Vec3::zeros(), r, 1.0, 0);
        }
        Ok(out)
    }

    /// The whole scene on rank 0 (None on the others): every rank's owned
    /// particles, in id order, and the histories of their contacts, each
    /// from the rank that owns its first partner (`active`: this rank's
    /// histories by key); with what a restart on as many ranks needs to
    /// continue to the last bit (each particle's rank and place there, the
    /// lists' build positions and skins, each rank's own copy of the pairs
    /// it shares with another).
    pub fn gather(&self, p: &Particles, list: &NeighbourList, active: &HashMap<ContactKey, History>) -> Result<Option<Gathered>> {
        let size = self.comm.size();
        let owned_ids: std::collections::HashSet<u64> = p.id[..self.owned].iter().copied().collect();
        let built = list.valid && list.build_positions().len() == p.len();
        let mut msg = vec![self.owned as f64, built as u8 as f64, self.halo];
        for i in 0..self.owned {
            pack_particle(p, i, &mut msg);
            msg.push(i as f64);
            let (x, s) = if built { (list.build_positions()[i], list.build_skins()[i]) } else { (Vec3::zeros(), 0.0) };
            push3(&mut msg, &x);
            msg.push(s);
        }
        let mine: Vec<(&ContactKey, &History)> = active.iter().filter(|(k, _)| owned_ids.contains(&k.0)).collect();
        let copies: Vec<(&ContactKey, &History)> =
            active.iter().filter(|(k, _)| !owned_ids.contains(&k.0) && k.1 & WALL == 0 && owned_ids.contains(&k.1)).collect();
        for set in [mine, copies] {
            msg.push(set.len() as f64);
            for (k, h) in set {
                pack_history(k, h, &mut msg);
            }
        }
        let mut send: Vec<Vec<f64>> = vec![Vec::new(); size];
        send[0] = msg;
        let got = self.comm.exchange(&send)?;
        if !self.comm.is_master() {
            return Ok(None);
        }
        let mut g = Gathered { ranks: size, built: true, ..Default::default() };
        const EXTRA: usize = 5;
        for (from, w) in got.iter().enumerate() {
            if w.len() < 3 {
                return Err(garbled("gather", from));
            }
            let n = w[0] as usize;
            g.built &= w[1] != 0.0;
            g.halo = g.halo.max(w[2]);
            let mut at = 3;
            if at + n * (MIGRANT_WORDS + EXTRA) + 1 > w.len() {
                return Err(garbled("gather", from));
            }
            for _ in 0..n {
                unpack_particle(&w[at..at + MIGRANT_WORDS], &mut g.particles);
                at += MIGRANT_WORDS;
                g.rank_of.push(from as u32);
                g.order_of.push(w[at] as u32);
                g.build.push(get3(&w[at + 1..]));
                g.skins.push(w[at + 4]);
                at += EXTRA;
            }
            for copies in [false, true] {
                let k = *w.get(at).ok_or_else(|| garbled("gather", from))? as usize;
                at += 1;
                if at + k * HISTORY_WORDS > w.len() {
                    return Err(garbled("gather", from));
                }
                for _ in 0..k {
                    let (key, h) = unpack_history(&w[at..at + HISTORY_WORDS]);
                    if copies {
                        g.rank_history.push((from as u32, key.0, key.1, h));
                    } else {
                        g.history.push((key.0, key.1, h));
                    }
                    at += HISTORY_WORDS;
                }
            }
            if at != w.len() {
                return Err(garbled("gather", from));
            }
        }
        let mut order: Vec<u32> = (0..g.particles.len() as u32).collect();
        order.sort_by_key(|&i| g.particles.id[i as usize]);
        g.particles.permute(&order);
        let by = |v: &Vec<u32>| order.iter().map(|&i| v[i as usize]).collect::<Vec<u32>>();
        g.rank_of = by(&g.rank_of);
        g.order_of = by(&g.order_of);
        g.build = order.iter().map(|&i| g.build[i as usize]).collect();
        g.skins = order.iter().map(|&i| g.skins[i as usize]).collect();
        if !g.built {
            g.build.clear();
            g.skins.clear();
        }
        g.history.sort_by_key(|h| (h.0, h.1));
        g.rank_history.sort_by_key(|h| (h.0, h.1, h.2));
        Ok(Some(g))
    }

    /// Take this rank's part of a scene a run on as many ranks wrote
    /// (`rank_of`, `order_of` per particle of `p`, which holds them all):
    /// its particles in their order there, and, when `build` (their lists'
    /// build positions and skins, and the halo) is given, the ghosts and
    /// lists of that build, made at the next force evaluation. The
    /// histories (`list.pending`, every rank's) take this rank's own copies
    /// from `rank_history`.
    #[allow(clippy::too_many_arguments)]
    pub fn keep_as_written(
        &mut self,
        p: &mut Particles,
        list: &mut NeighbourList,
        rank_of: &[u32],
        order_of: &[u32],
        build: Option<(&[Vec3], &[f64], f64)>,
        rank_history: &[(u32, u64, u64, History)],
    ) {
        let me = self.comm.rank() as u32;
        let mut mine: Vec<u32> = (0..p.len() as u32).filter(|&i| rank_of[i as usize] == me).collect();
        mine.sort_by_key(|&i| order_of[i as usize]);
        self.restore = build.map(|(x, s, halo)| Restore {
            ids: mine.iter().map(|&i| p.id[i as usize]).collect(),
            build: mine.iter().map(|&i| x[i as usize]).collect(),
            skins: mine.iter().map(|&i| s[i as usize]).collect(),
            halo,
        });
        p.permute(&mine);
        for &(r, a, b, h) in rank_history {
            if r == me {
                list.pending.insert((a, b), h);
            }
        }
        list.valid = false;
        list.restore_build = None;
        list.restore_skins = None;
        list.keep_order = true;
        self.owned = p.len();
        self.send.iter_mut().for_each(Vec::clear);
        self.recv.iter_mut().for_each(|r| *r = (0, 0));
    }

    /// After [`Self::keep_as_written`] with a build: the ghosts of that
    /// build (chosen from the build positions with its halo, in the order
    /// it had them), with the owners' state of now. Returns the build
    /// positions and skins of every particle, for the lists' restore; None
    /// when there is none to make, or when particles were added or removed
    /// since the state was read on any rank (the run that wrote it rebuilt
    /// its lists then too, from its particles as they were).
    pub fn restore_ghosts(&mut self, p: &mut Particles, per: &Periodicity) -> Result<Option<(Vec<Vec3>, Vec<f64>)>> {
        let Some(r) = self.restore.take() else { return Ok(None) };
        let (me, size) = (self.comm.rank(), self.comm.size());
        let same = r.ids.len() == self.owned && p.id[..self.owned] == r.ids[..];
        if !self.comm.all(same) {
            return Ok(None);
        }
        p.truncate(self.owned);
        for s in self.send.iter_mut() {
            s.clear();
        }
        let mut out: Vec<Vec<f64>> = vec![Vec::new(); size];
        for i in 0..p.len() {
            for q in (0..size).filter(|&q| q != me) {
                if self.split.dist2(&r.build[i], q, per) < r.halo * r.halo {
                    self.send[q].push(i as u32);
                    let o = &mut out[q];
                    pack_ghost(p, i, r.skins[i], o);
                    push3(o, &r.build[i]);
                }
            }
        }
        let got = self.comm.exchange(&out)?;
        let (mut build, mut skins) = (r.build, r.skins);
        const W: usize = GHOST_WORDS + 3;
        for (from, w) in got.iter().enumerate() {
            if w.len() % W != 0 {
                return Err(garbled("restart ghost", from));
            }
            self.recv[from] = (p.len(), w.len() / W);
            for g in w.chunks_exact(W) {
                skins.push(unpack_ghost(g, p));
                build.push(get3(&g[GHOST_WORDS..]));
            }
        }
        self.halo = r.halo;
        Ok(Some((build, skins)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn per(axes: [bool; 3]) -> Periodicity {
        Periodicity { lo: Vec3::zeros(), len: Vec3::new(1.0, 2.0, 1.0), axes }
    }

    #[test]
    fn owners_tile_the_box() {
        let d = Domain::new([2, 1, 2], Vec3::zeros(), Vec3::new(1.0, 2.0, 1.0));
        assert_eq!(d.owner(&Vec3::new(0.1, 0.5, 0.1)), 0);
        assert_eq!(d.owner(&Vec3::new(0.9, 0.5, 0.1)), 1);
        assert_eq!(d.owner(&Vec3::new(0.1, 1.9, 0.9)), 2);
        assert_eq!(d.owner(&Vec3::new(0.9, 0.5, 0.9)), 3);
        // On the far bounds and beyond: the end boxes.
        assert_eq!(d.owner(&Vec3::new(1.0, 2.0, 1.0)), 3);
        assert_eq!(d.owner(&Vec3::new(-0.1, 0.0, -1.0)), 0);
        for r in 0..4 {
            let (a, b) = d.bounds(r);
            assert_eq!(d.owner(&(0.5 * (a + b))), r);
        }
    }

    #[test]
    fn halo_distance_takes_the_periodic_image() {
        let d = Domain::new([2, 1, 1], Vec3::zeros(), Vec3::new(1.0, 2.0, 1.0));
        let x = Vec3::new(0.02, 1.0, 0.5);
        // Rank 1 is [0.5, 1]: 0.48 away directly, 0.02 through x = 0 = 1.
        assert!((d.dist2(&x, 1, &per([false; 3])) - 0.48f64.powi(2)).abs() < 1e-15);
        assert!((d.dist2(&x, 1, &per([true, false, false])) - 0.02f64.powi(2)).abs() < 1e-15);
        assert_eq!(d.dist2(&x, 0, &per([true, false, false])), 0.0);
    }

    #[test]
    fn particles_and_histories_travel_unchanged() {
        let mut p = Particles::default();
        p.push(u64::MAX - 3, Vec3::new(1.0, -2.0, 3.5), Vec3::new(0.1, 0.2, -0.3), 1e-3, 2e-6, 4_000_000_007);
        p.omega[0] = Vec3::new(7.0, 8.0, -9.0);
        p.force[0] = Vec3::new(1e-9, 0.0, -1.0);
        p.torque[0] = Vec3::new(0.5, 0.25, 0.125);
        p.damping[0] = 3.25;
        p.disp[0] = Vec3::new(1e-20, -1e-21, 0.0);
        let mut w = Vec::new();
        pack_particle(&p, 0, &mut w);
        assert_eq!(w.len(), MIGRANT_WORDS);
        let mut q = Particles::default();
        unpack_particle(&w, &mut q);
        assert_eq!(format!("{p:?}"), format!("{q:?}"));
        let h = History { xi: Vec3::new(1e-7, -2e-7, 0.0), damping: 0.01, sub: Some(SubState { lag: 0.5, force: 2.0, disp: -1e-9, age: 17 }), lasting: true };
        let mut w = Vec::new();
        pack_history(&(5, WALL | 12), &h, &mut w);
        assert_eq!(w.len(), HISTORY_WORDS);
        assert_eq!(unpack_history(&w), ((5, WALL | 12), h));
    }
}
