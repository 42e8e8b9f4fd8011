//! Force evaluation over the neighbour list: for each contact the narrow
//! phase's geometry and the contact laws' force; pair contacts first (in
//! parallel over particle chunks, summed at once on the smaller index), then
//! per particle (in parallel over particles) gravity, fluid forces, wall
//! contacts and the gather of its pair forces in a fixed order, so that
//! results do not depend on the number of threads. The stability limit of
//! the explicit damping is in [`damping_limit`].

pub mod damping_limit;

pub use damping_limit::DAMPING_LIMIT;

use crate::Vec3;
use crate::broad_phase::{NeighbourList, Periodicity, WallSlot};
use crate::config::FluidForces;
use crate::contact::{ContactForce, ContactLaws, History};
use crate::fluid_forces::{self as fluid, FluidAtParticle, FluidProps};
use crate::geometry::walls::Walls;
use crate::narrow_phase::{self, Kinematics};
use crate::particles::Particles;
use damping_limit::damping_factor;
use rayon::prelude::*;

/// What one pair contact gives the larger index (the smaller one sums its
/// share at once).
#[derive(Debug, Clone, Copy)]
pub struct PairOut {
    /// Force on the larger index [N].
    pub force_j: Vec3,
    /// Torque on the larger index [N m].
    pub torque_j: Vec3,
    /// Normal damping coefficient the contact asks for [kg/s].
    pub damping: f64,
    /// Position correction of the larger index times its mass [kg m]
    /// (sub-cycled contacts).
    pub disp_j: Vec3,
}

const ZERO_OUT: PairOut =
    PairOut { force_j: Vec3::new(0.0, 0.0, 0.0), torque_j: Vec3::new(0.0, 0.0, 0.0), damping: 0.0, disp_j: Vec3::new(0.0, 0.0, 0.0) };

/// Per-pair results of one evaluation (scratch owned by the world).
#[derive(Debug, Default)]
pub struct PairScratch {
    /// One result per pair of the neighbour list.
    pub out: Vec<PairOut>,
    /// Per particle: the damping sum being gathered (swapped into
    /// `Particles::damping` at the end).
    pub damping: Vec<f64>,
    /// Per particle, with fluid forces on: what the fluid receives from it
    /// at this evaluation, (beta [kg/s], explicit part [N]: the lift plus
    /// beta (u_p - U_cell), the drag the interpolated velocity adds to the
    /// cell's implicit part), summed into the cells by the world.
    pub exchange: Vec<(f64, Vec3)>,
    /// Per particle: its centre and its reach within the step (radius plus
    /// the distance its speed covers in it), packed in one 32-byte entry so
    /// that the many candidates of the list that cannot touch are passed
    /// over reading one array (see [`may_touch`]).
    pub reach: Vec<[f64; 4]>,
}

/// Relative margin of the candidate filter [`may_touch`]: its bound on the
/// distance a pair can close within a step is exceeded by the exact test's
/// by far more than round-off, so it never passes over a pair the exact
/// test would keep.
const REACH_MARGIN: f64 = 1e-6;

/// The packed entry of [`may_touch`] of a particle at `x` of radius `r`
/// moving at `v` over a step `h` (0: touching now only).
#[inline(always)]
fn reach_entry(x: &Vec3, r: f64, v: &Vec3, h: f64) -> [f64; 4] {
    [x.x, x.y, x.z, r + v.norm() * h]
}

/// Can the pair of packed entries `a`, `b` (centre, reach) touch within
/// the step? False only when their shortest separation exceeds the sum of
/// their reaches: then the exact test (`narrow_phase::pair::geometry`, or
/// `geometry_ahead`, whose closing speed along the centre line is at most
/// |v_i| + |v_j|) rejects the pair too.
///
/// Returns the shortest separation a - b when they can, the one the exact
/// tests would compute from the same centres.
#[inline(always)]
fn may_touch(per: &Periodicity, a: &[f64; 4], b: &[f64; 4]) -> Option<Vec3> {
    let d = per.separation(&Vec3::new(a[0], a[1], a[2]), &Vec3::new(b[0], b[1], b[2]));
    let reach = (a[3] + b[3]) * (1.0 + REACH_MARGIN);
    (d.norm_squared() < reach * reach).then_some(d)
}

/// Pairs or particles per parallel task: large enough that the task
/// overhead is negligible, small enough to balance two to eight threads.
const CHUNK: usize = 2048;

/// Everything the force evaluation reads besides the particles.
pub struct ForceInputs<'a> {
    /// Cell centres [m] (for the interpolated fluid velocity).
    pub centres: &'a [Vec3],
    /// Contact laws (pairs and walls).
    pub laws: &'a ContactLaws,
    /// Wall triangles.
    pub walls: &'a Walls,
    /// Periodic box.
    pub per: &'a Periodicity,
    /// Gravity [m/s^2].
    pub gravity: Vec3,
    /// Fluid forces switched on.
    pub forces: FluidForces,
    /// Fluid state per cell.
    pub fluid: &'a [FluidAtParticle],
    /// Fluid properties.
    pub fluid_props: &'a FluidProps,
    /// Step [s] (advances the tangential springs).
    pub dt: f64,
    /// Subtract each particle's own wake `Particles::wake[i].r` from the
    /// fluid velocity it sees (coupling::self_induced).
    pub wake_on: bool,
    /// Particles `[0, owned)` are counted in the statistics; the rest are
    /// ghosts of a decomposed run (parallel.rs), whose contacts another rank
    /// counts. All of them in a serial run.
    pub owned: usize,
}

/// Contact statistics of one evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactStats {
    /// Active contacts (pairs and walls).
    pub contacts: usize,
    /// Largest overlap / radius.
    pub max_overlap_ratio: f64,
    /// Contacts whose normal damping was scaled down by [`DAMPING_LIMIT`].
    pub damping_limited: usize,
    /// Largest dt (sum of gamma_n) / m over the particles, before the limit.
    pub damping_number: f64,
    /// Largest gamma_n dt / m* of a single contact, before the limit: above
    /// 1 the explicit step overshoots the damping within one step, and the
    /// contact rebounds more than its set restitution.
    pub contact_damping: f64,
}

/// What one task of a pass counts; merged over the tasks.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    /// Contacts.
    contacts: usize,
    /// Largest overlap / radius.
    max_overlap_ratio: f64,
    /// Contacts whose damping was scaled down.
    limited: usize,
    /// Largest dt (sum of gamma_n) / m of a particle.
    damping_number: f64,
    /// Largest gamma_n dt / m* of a contact.
    contact_damping: f64,
}

impl Tally {
    fn merge(self, o: Tally) -> Tally {
        Tally {
            contacts: self.contacts + o.contacts,
            max_overlap_ratio: self.max_overlap_ratio.max(o.max_overlap_ratio),
            limited: self.limited + o.limited,
            damping_number: self.damping_number.max(o.damping_number),
            contact_damping: self.contact_damping.max(o.contact_damping),
        }
    }
}

/// Compute all forces and torques into `p.force`, `p.torque`. The model
/// combination is dispatched once here; the loops are compiled for it.
pub fn evaluate(p: &mut Particles, list: &mut NeighbourList, scratch: &mut PairScratch, inp: &ForceInputs<'_>) -> ContactStats {
    match (inp.laws.cohesion_on(), inp.laws.rolling_on()) {
        (false, false) => evaluate_with::<false, false>(p, list, scratch, inp),
        (true, false) => evaluate_with::<true, false>(p, list, scratch, inp),
        (false, true) => evaluate_with::<false, true>(p, list, scratch, inp),
        (true, true) => evaluate_with::<true, true>(p, list, scratch, inp),
    }
}

fn evaluate_with<const COH: bool, const ROLL: bool>(
    p: &mut Particles,
    list: &mut NeighbourList,
    scratch: &mut PairScratch,
    inp: &ForceInputs<'_>,
) -> ContactStats {
    let n = p.len();
    let n_pairs = list.pi.len();
    scratch.out.resize(n_pairs, ZERO_OUT);
    scratch.damping.clear();
    scratch.damping.resize(n, 0.0);
    debug_assert_eq!(p.damping.len(), n, "damping sums out of step with the particles (io::read_state normalises old states)");
    debug_assert_eq!(p.disp.len(), n, "position corrections out of step with the particles");
    // Pairs that meet within the step are found only when sub-cycled.
    let ahead = inp.laws.pair.integration == crate::contact::NormalIntegration::Subcycled && inp.dt > 0.0;
    let h_ahead = if ahead { inp.dt } else { 0.0 };
    scratch.reach.clear();
    scratch.reach.par_extend(p.pos.par_iter().zip(p.radius.par_iter()).zip(p.vel.par_iter()).with_min_len(CHUNK).map(|((x, &r), v)| reach_entry(x, r, v, h_ahead)));
    let reach = &scratch.reach;

    // Split the pair arrays at the particle-chunk boundaries: the task of
    // particles [c CHUNK, (c + 1) CHUNK) owns their pairs (CSR by the smaller index).
    let mut hist_chunks = Vec::with_capacity(n / CHUNK + 1);
    let mut out_chunks = Vec::with_capacity(n / CHUNK + 1);
    {
        let (mut h, mut o) = (&mut list.hist[..], &mut scratch.out[..]);
        let mut done = 0usize;
        for c in 0..n.div_ceil(CHUNK) {
            let end = list.start[((c + 1) * CHUNK).min(n)] as usize;
            let (h0, h1) = h.split_at_mut(end - done);
            let (o0, o1) = o.split_at_mut(end - done);
            hist_chunks.push(h0);
            out_chunks.push(o0);
            h = h1;
            o = o1;
            done = end;
        }
    }

    // --- Pass 1: pair contacts, summed at once on the smaller index.
    let (pos, vel, omega, radius, mass, damp) = (&p.pos, &p.vel, &p.omega, &p.radius, &p.mass, &p.damping);
    let kin = Kinematics { pos, vel, omega, radius, mass };
    let (start, pj) = (&list.start, &list.pj);
    let dt = inp.dt;
    let (ids, owned) = (&p.id, inp.owned);
    let pair_stats = p
        .force
        .par_chunks_mut(CHUNK)
        .zip(p.torque.par_chunks_mut(CHUNK))
        .zip(scratch.damping.par_chunks_mut(CHUNK).zip(p.disp.par_chunks_mut(CHUNK)))
        .zip(hist_chunks.into_par_iter().zip(out_chunks.into_par_iter()))
        .enumerate()
        .map(|(c, (((force, torque), (dsum, disp)), (hist, out)))| {
            let mut st = Tally::default();
            let k0 = start[c * CHUNK] as usize;
            for (m, (((force, torque), dsum), disp)) in force.iter_mut().zip(torque.iter_mut()).zip(dsum.iter_mut()).zip(disp.iter_mut()).enumerate() {
                let i = c * CHUNK + m;
                let (mut fi, mut ti, mut xi) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
                let mut di = 0.0;
                let fac_i = damping_factor(damp[i], mass[i], dt);
                for k in start[i] as usize..start[i + 1] as usize {
                    let (h, o) = (&mut hist[k - k0], &mut out[k - k0]);
                    let j = pj[k] as usize;
                    let settling = h.sub.is_some_and(|s| s.lag != 0.0);
                    let near = if settling { Some(inp.per.separation(&pos[i], &pos[j])) } else { may_touch(inp.per, &reach[i], &reach[j]) };
                    let g = match near {
                        None => None,
                        Some(d) if ahead => narrow_phase::pair::geometry_ahead_at(&kin, i, j, &d, dt, settling),
                        Some(d) => narrow_phase::pair::geometry_at(&kin, i, j, &d),
                    };
                    let Some(g) = g else {
                        if h.damping >= 0.0 {
                            *h = History::default();
                        }
                        *o = ZERO_OUT;
                        continue;
                    };
                    let (n, overlap, ri, rj) = (g.normal, g.overlap, radius[i], radius[j]);
                    let fac = fac_i.min(damping_factor(damp[j], mass[j], dt));
                    let (cf, dx): (ContactForce, Vec3) = inp.laws.pair.force_any::<COH, ROLL>(&g, h, dt, fac);
                    fi += cf.force;
                    ti += cf.tangential_torque(&n, ri, overlap) + cf.rolling;
                    di += cf.damping_rate;
                    xi += dx;
                    *o = PairOut {
                        force_j: -cf.force,
                        torque_j: cf.tangential_torque(&n, rj, overlap) - cf.rolling,
                        damping: cf.damping_rate,
                        disp_j: -dx,
                    };
                    // A pair with a ghost is counted by the rank of its smaller id.
                    let counted = i < owned && (j < owned || ids[i] < ids[j]);
                    st.contacts += (overlap > 0.0 && counted) as usize;
                    st.max_overlap_ratio = st.max_overlap_ratio.max(overlap / ri.min(rj));
                    st.limited += (fac < 1.0 && counted) as usize;
                    st.contact_damping = st.contact_damping.max(cf.damping_rate * dt / g.m_eff);
                }
                *force = fi;
                *torque = ti;
                *dsum = di;
                *disp = xi;
            }
            st
        })
        .reduce(Tally::default, Tally::merge);

    // --- Pass 2, per particle: body and fluid forces, walls, and the
    // gather of the pair forces on the larger index, in a fixed order.
    let (rev_start, rev) = (&list.rev_start, &list.rev);
    let po = &scratch.out;
    let cell = &p.cell;
    let fluid_on = inp.forces.drag || inp.forces.pressure_gradient || inp.forces.lift;
    let wake = &p.wake;
    let wake_on = inp.wake_on;
    scratch.exchange.clear();
    scratch.exchange.resize(if fluid_on { n } else { 0 }, (0.0, Vec3::zeros()));
    // Chunks of the exchange output, empty ones when the fluid is off.
    let mut exchange_chunks: Vec<&mut [(f64, Vec3)]> = if fluid_on {
        scratch.exchange.chunks_mut(CHUNK).collect()
    } else {
        (0..n.div_ceil(CHUNK)).map(|_| <&mut [(f64, Vec3)]>::default()).collect()
    };
    let wall_stats = p
        .force
        .par_chunks_mut(CHUNK)
        .zip(p.torque.par_chunks_mut(CHUNK))
        .zip(list.walls.par_chunks_mut(CHUNK))
        .zip(scratch.damping.par_chunks_mut(CHUNK).zip(p.disp.par_chunks_mut(CHUNK)))
        .zip(exchange_chunks.par_iter_mut())
        .enumerate()
        .map(|(chunk, ((((force, torque), walls), (dsum, disp)), exch))| {
            let mut st = Tally::default();
            for (m, ((((force, torque), slots), dsum), disp)) in
                force.iter_mut().zip(torque.iter_mut()).zip(walls.iter_mut()).zip(dsum.iter_mut()).zip(disp.iter_mut()).enumerate()
            {
                let i = chunk * CHUNK + m;
                let fac = damping_factor(damp[i], mass[i], dt);
                let mut d = *dsum;
                let mut f = *force + inp.gravity * mass[i];
                if fluid_on {
                    let c = cell[i];
                    let mut at = fluid::at_particle(&inp.fluid[c], &(pos[i] - inp.centres[c]), inp.forces.interpolate);
                    let interp = at.u - inp.fluid[c].u;
                    if wake_on {
                        // The undisturbed velocity: the cell's less the
                        // particle's own wake (coupling::self_induced); the
                        // fluid gets it back through Us = v + R.
                        at.u -= wake[i].r;
                    }
                    let fl = fluid::fluid_force(&inp.forces, &at, &vel[i], radius[i], inp.fluid_props);
                    f += fl.pressure + (at.u - vel[i]) * fl.beta + fl.explicit;
                    exch[m] = (fl.beta, fl.explicit + interp * fl.beta);
                }
                let mut t = *torque;
                let mut x = *disp;
                for &k in &rev[rev_start[i] as usize..rev_start[i + 1] as usize] {
                    let o = &po[k as usize];
                    f += o.force_j;
                    t += o.torque_j;
                    d += o.damping;
                    x += o.disp_j;
                }
                let w = wall_contacts::<COH, ROLL>(slots, pos[i], vel[i], omega[i], radius[i], mass[i], inp, fac, &mut f, &mut t, &mut x);
                *force = f;
                *torque = t;
                *disp = x;
                d += w.damping;
                *dsum = d;
                if i < inp.owned {
                    st.contacts += w.contacts;
                }
                st.max_overlap_ratio = st.max_overlap_ratio.max(w.max_overlap_ratio);
                if fac < 1.0 && i < inp.owned {
                    st.limited += w.contacts;
                }
                st.damping_number = st.damping_number.max(d * dt / mass[i]);
                st.contact_damping = st.contact_damping.max(w.max_contact_damping);
            }
            st
        })
        .reduce(Tally::default, Tally::merge);
    std::mem::swap(&mut p.damping, &mut scratch.damping);

    let all = pair_stats.merge(wall_stats);
    ContactStats {
        contacts: all.contacts,
        max_overlap_ratio: all.max_overlap_ratio,
        damping_limited: all.limited,
        damping_number: all.damping_number,
        contact_damping: all.contact_damping,
    }
}

/// What the wall contacts of one particle give besides forces.
struct WallOut {
    /// Distinct wall contacts.
    contacts: usize,
    /// Largest overlap / radius among them.
    max_overlap_ratio: f64,
    /// Sum of their normal damping coefficients [kg/s].
    damping: f64,
    /// Largest gamma_n dt / m among them.
    max_contact_damping: f64,
}

/// Wall contacts of one particle: their geometry from the narrow phase
/// ([`narrow_phase::wall`]), their forces added to `f` and `t`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn wall_contacts<const COH: bool, const ROLL: bool>(
    slots: &mut [WallSlot],
    x: Vec3,
    v: Vec3,
    w: Vec3,
    r: f64,
    m: f64,
    inp: &ForceInputs<'_>,
    damping_scale: f64,
    f: &mut Vec3,
    t: &mut Vec3,
    disp: &mut Vec3,
) -> WallOut {
    if slots.is_empty() {
        return WallOut { contacts: 0, max_overlap_ratio: 0.0, damping: 0.0, max_contact_damping: 0.0 };
    }
    narrow_phase::wall::update_slots(slots, &x, r, inp.walls);
    // Faces met within the step are sub-cycled from the approach (edges and
    // corners from the touch: their duplicates are sorted out only there).
    let ahead = inp.laws.wall.integration == crate::contact::NormalIntegration::Subcycled && inp.dt > 0.0;
    // Forces.
    let (mut n_contacts, mut ratio, mut damping, mut max_d) = (0, 0.0f64, 0.0, 0.0f64);
    for s in slots.iter_mut() {
        let settle = s.hist.sub.is_some_and(|s| s.lag != 0.0);
        if s.overlap <= 0.0 && !(ahead && (settle || s.interior && narrow_phase::wall::meets_within(s, &x, &v, inp.dt))) {
            if s.hist.damping >= 0.0 {
                s.hist = History::default();
            }
            continue;
        }
        let g = narrow_phase::wall::geometry(s, &x, &v, &w, r, m, inp.walls);
        let n = g.normal;
        let (c, dx) = inp.laws.wall.force_any::<COH, ROLL>(&g, &mut s.hist, inp.dt, damping_scale);
        damping += c.damping_rate;
        max_d = max_d.max(c.damping_rate * inp.dt / m);
        *f += c.force;
        *t += c.tangential_torque(&n, r, s.overlap) + c.rolling;
        *disp += dx;
        if s.overlap > 0.0 {
            n_contacts += 1;
            ratio = ratio.max(s.overlap / r);
        }
    }
    WallOut { contacts: n_contacts, max_overlap_ratio: ratio, damping, max_contact_damping: max_d }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// The candidate filter never passes over a pair that the exact tests
    /// keep: random pairs across the periodic seam and around the contact
    /// distance, at rest and approaching, with and without the step ahead.
    #[test]
    fn may_touch_keeps_every_pair_the_exact_tests_keep() {
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(0.2, 0.022, 1.2e-3), axes: [false, false, true] };
        let mut rng = SplitMix64::new(7);
        let (mut kept, mut passed_over) = (0usize, 0usize);
        for _ in 0..200_000 {
            let r = [rng.range(1e-4, 2e-4), rng.range(1e-4, 2e-4)];
            let xi = Vec3::new(rng.range(0.05, 0.06), rng.range(0.01, 0.011), rng.range(0.0, 1.2e-3));
            // Centres 0.5 to 1.3 contact distances apart, velocities up to 3 m/s per
            // component: over a 2e-5 s step the approaching ones can close the gap.
            let dir = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize();
            let dist = (r[0] + r[1]) * rng.range(0.5, 1.3);
            let mut xj = xi + dir * dist;
            per.wrap(&mut xj);
            let pos = [xi, xj];
            let vel = [
                Vec3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)),
                Vec3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)),
            ];
            let omega = [Vec3::zeros(), Vec3::zeros()];
            let mass = [1e-8, 2e-8];
            let kin = Kinematics { pos: &pos, vel: &vel, omega: &omega, radius: &r, mass: &mass };
            for h in [0.0, 2e-5] {
                let pack = |k: usize| reach_entry(&pos[k], r[k], &vel[k], h);
                let exact = if h > 0.0 {
                    narrow_phase::pair::geometry_ahead(&kin, &per, 0, 1, h, false).is_some()
                } else {
                    narrow_phase::pair::geometry(&kin, &per, 0, 1).is_some()
                };
                let near = may_touch(&per, &pack(0), &pack(1));
                if let Some(d) = near {
                    assert_eq!(d, per.separation(&pos[0], &pos[1]), "the filter's separation is the exact tests' one");
                }
                let filter = near.is_some();
                assert!(filter || !exact, "passed over a pair the exact test keeps: {pos:?} {vel:?} {r:?} h {h}");
                kept += exact as usize;
                passed_over += !filter as usize;
            }
        }
        // Both outcomes occur, so the check above saw pairs on both sides.
        assert!(kept > 50_000 && passed_over > 50_000, "kept {kept}, passed over {passed_over}");
    }
}
