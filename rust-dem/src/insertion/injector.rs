//! Insertion of particles through a patch at a set rate, without overlaps.

use crate::Vec3;
use crate::config::{InjectionProps, InjectionRate, InjectionVelocity};
use crate::error::{DemError, Result};
use crate::geometry::mesh::{FoamMesh, Location};
use crate::broad_phase::Periodicity;
use crate::particles::Particles;
use crate::rng::SplitMix64;
use crate::geometry::walls::Walls;
use serde::{Deserialize, Serialize};

/// Restartable state of an injector.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InjectorState {
    /// Particles owed but not yet placed (fractional part of rate * time plus deferred ones).
    pub owed: f64,
    /// Random generator.
    pub rng: SplitMix64,
    /// Particles placed so far.
    pub injected: u64,
    /// Insertions deferred to a later step for lack of room.
    pub deferred: u64,
    /// The seed the generator started from (absent in states written
    /// before it was kept).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// Injector for one patch (planar, axis-aligned or not).
#[derive(Debug, Clone)]
pub struct Injector {
    props: InjectionProps,
    /// Boundary faces of the patch and their owner cells.
    faces: Vec<(usize, usize)>,
    /// Patch area [m^2].
    area: f64,
    /// Centre of the patch, inward unit normal, and two in-plane axes with half-extents.
    centre: Vec3,
    inward: Vec3,
    axes: [(Vec3, f64); 2],
    /// Half-depth along z of a region injector (0 for a patch).
    depth: f64,
    /// Restartable state.
    pub state: InjectorState,
    /// The backlog [particles] above which the next deferral warning is
    /// printed (it doubles after each).
    warn_above: f64,
}

impl Injector {
    /// Set up on the named patch of `mesh`.
    pub fn new(props: &InjectionProps, mesh: &FoamMesh, source: &str) -> Result<Injector> {
        if let Some((lo, hi)) = props.region {
            // A box: centre and three half-axes; no patch, no flow rate.
            let centre = 0.5 * (lo + hi);
            let half = 0.5 * (hi - lo);
            // Some of it must be fluid: the centre or a point of a 5 x 5 x 5
            // lattice over the box inside the mesh (not all in a plate, not
            // outside the domain), else every insertion would be deferred
            // and the warning would blame the rate.
            let inside = (0..125).any(|k| {
                let f = Vec3::new((k % 5) as f64, ((k / 5) % 5) as f64, (k / 25) as f64) / 4.0;
                mesh.search(&(lo + (hi - lo).component_mul(&f))).is_some()
            });
            if !inside && mesh.search(&centre).is_none() {
                return Err(DemError::Input(format!(
                    "{source}, dictionary 'injection': region ({:?} {:?}) has no point inside the mesh (bounds {:?} to {:?}): \
                     it lies outside the domain or inside a solid part of it; move it into the fluid",
                    lo.as_slice(),
                    hi.as_slice(),
                    mesh.bounds.0.as_slice(),
                    mesh.bounds.1.as_slice()
                )));
            }
            return Ok(Injector {
                props: props.clone(),
                faces: Vec::new(),
                area: 0.0,
                centre,
                inward: Vec3::zeros(),
                axes: [(Vec3::x(), half.x), (Vec3::y(), half.y)],
                depth: half.z,
                state: InjectorState { owed: 0.0, rng: SplitMix64::new(props.seed), injected: 0, deferred: 0, seed: Some(props.seed) },
                warn_above: 0.0,
            });
        }
        let Some(pi) = mesh.patch_index(&props.patch) else {
            let have: Vec<&str> = mesh.patches.iter().map(|p| p.name.as_str()).collect();
            return Err(DemError::Input(format!(
                "{source}, dictionary 'injection': patch '{}' is not in the mesh; the mesh has patches: {}",
                props.patch,
                have.join(", ")
            )));
        };
        let p = &mesh.patches[pi];
        if p.kind == "wall" || p.kind == "empty" || p.kind == "cyclic" || p.kind == "symmetry" || p.kind == "symmetryPlane" {
            return Err(DemError::Input(format!(
                "{source}, dictionary 'injection': patch '{}' is of type {}, through which no fluid enters; \
                 inject through an inlet patch (type patch) or into a 'region'",
                p.name, p.kind
            )));
        }
        if p.size == 0 {
            return Err(DemError::Input(format!("{source}: injection patch '{}' has no faces", p.name)));
        }
        let faces = p.start..p.start + p.size;
        let inward = -faces.clone().map(|f| mesh.face_normals[f]).sum::<Vec3>().normalize();
        let pts: Vec<Vec3> = faces.flat_map(|f| mesh.face(f).collect::<Vec<_>>()).collect();
        let centre = pts.iter().sum::<Vec3>() / pts.len() as f64;
        // In-plane axes: the two coordinate axes most orthogonal to the normal.
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| inward[a].abs().partial_cmp(&inward[b].abs()).unwrap());
        let mut axes = [(Vec3::zeros(), 0.0); 2];
        for (k, &a) in order[..2].iter().enumerate() {
            let mut e = Vec3::zeros();
            e[a] = 1.0;
            let e = (e - inward * inward.dot(&e)).normalize();
            let half = pts.iter().map(|q| (q - centre).dot(&e).abs()).fold(0.0, f64::max);
            axes[k] = (e, half);
        }
        let faces: Vec<(usize, usize)> = (p.start..p.start + p.size).map(|f| (f, mesh.owner[f])).collect();
        let area: f64 = faces.iter().map(|&(f, _)| face_area(mesh, f)).sum();
        Ok(Injector {
            props: props.clone(),
            faces,
            area,
            centre,
            inward,
            axes,
            depth: 0.0,
            state: InjectorState { owed: 0.0, rng: SplitMix64::new(props.seed), injected: 0, deferred: 0, seed: Some(props.seed) },
            warn_above: 0.0,
        })
    }

    /// Take the generator state of a restart. Before anything was injected
    /// (a restart from the start-up) the case's `seed` holds, so that a
    /// changed seed gives another realisation; after that the saved
    /// sequence continues (the restart stays exact), with a warning when the
    /// case names another seed. `source` names the settings file.
    pub fn restore(&mut self, saved: InjectorState, source: &str) {
        let seed = self.props.seed;
        if saved.injected == 0 && saved.deferred == 0 {
            if saved.seed.is_some_and(|s| s != seed) || (saved.seed.is_none() && saved.rng != SplitMix64::new(seed)) {
                crate::diagnostics::messages::info(&format!(
                    "{source}: injection/seed {seed}: no particle was injected before this restart, so the injection starts from this seed"
                ));
            }
            self.state = InjectorState { rng: SplitMix64::new(seed), seed: Some(seed), ..saved };
            return;
        }
        if let Some(s) = saved.seed.filter(|&s| s != seed) {
            crate::diagnostics::messages::warning(&format!(
                "{source}: injection/seed is {seed}, but the injection of the restart state started from seed {s} and has placed {} particles: \
                 it continues seed {s}'s sequence (a new seed takes effect from a state before the injection started)",
                saved.injected
            ));
        }
        self.state = saved;
    }

    /// Fluid flow rate into the domain through the patch [m^3/s], from the
    /// velocity of the cells next to it.
    pub fn flow_rate(&self, mesh: &FoamMesh, fluid_u: &dyn Fn(usize) -> Vec3) -> f64 {
        self.faces.iter().map(|&(f, c)| (-fluid_u(c).dot(&mesh.face_normals[f])).max(0.0) * face_area(mesh, f)).sum()
    }

    /// Particles per second now.
    pub fn rate(&self, mesh: &FoamMesh, fluid_u: &dyn Fn(usize) -> Vec3, particle_volume: f64) -> f64 {
        match self.props.rate {
            InjectionRate::Fixed(r) => r,
            InjectionRate::SolidsFraction(phi) => phi / (1.0 - phi) * self.flow_rate(mesh, fluid_u) / particle_volume,
        }
    }

    /// True when particles are due over (t, t + dt] at `rate` (the caller
    /// must then expect the particle indices to change).
    pub fn due(&self, t: f64, dt: f64, rate: f64) -> bool {
        let (t0, t1) = (t.max(self.props.start_time), (t + dt).min(self.props.end_time));
        self.state.owed + rate * (t1 - t0).max(0.0) >= 1.0
    }

    /// Insert the particles due over (t, t + dt] at `rate` [1/s]. `fluid_u`
    /// gives the fluid velocity of a cell; `next_id` is advanced for each new particle.
    #[allow(clippy::too_many_arguments)]
    pub fn inject(
        &mut self,
        t: f64,
        dt: f64,
        p: &mut Particles,
        mesh: &FoamMesh,
        walls: &Walls,
        per: &Periodicity,
        (radius, mass): (f64, f64),
        fluid_u: &dyn Fn(usize) -> Vec3,
        rate: f64,
        next_id: &mut u64,
    ) -> usize {
        let (t0, t1) = (t.max(self.props.start_time), (t + dt).min(self.props.end_time));
        if t1 > t0 {
            self.state.owed += rate * (t1 - t0);
        }
        let mean = self.inward * (self.flow_rate(mesh, fluid_u) / self.area.max(1e-300));
        let mut placed = 0;
        while self.state.owed >= 1.0 {
            match self.try_place(p, mesh, walls, per, radius) {
                Some((x, c)) => {
                    let v = match &self.props.velocity {
                        InjectionVelocity::Fluid => fluid_u(c),
                        InjectionVelocity::MeanFlow => mean,
                        InjectionVelocity::Fixed(v) => *v,
                    };
                    p.push(*next_id, x, v, radius, mass, c);
                    *next_id += 1;
                    self.state.owed -= 1.0;
                    self.state.injected += 1;
                    placed += 1;
                }
                None => {
                    // No room now: keep what is owed for the next step.
                    self.state.deferred += 1;
                    break;
                }
            }
        }
        // A backlog that keeps growing means the place cannot take the rate
        // in steps of dt (particles enter one layer per step): said when it
        // first appears and each time it has doubled since, with the cause.
        let backlog = self.state.owed.floor();
        if backlog >= 1.0 && backlog > self.warn_above {
            let first = self.warn_above == 0.0;
            self.warn_above = (2.0 * backlog).max(2.0 * rate * dt);
            let place = if self.props.region.is_some() { "into its region".to_string() } else { format!("through patch '{}'", self.props.patch) };
            let what = if self.props.region.is_some() { "region" } else { "patch" };
            crate::diagnostics::messages::warning(&format!(
                "injection {place} {}: {backlog:.0} particles wait for room at t = {:.6} s ({placed} placed in this step \
                 of {dt:e} s, {:.0} asked for by the rate {rate:.3e} /s; {} entered so far). They are deferred, never \
                 dropped, but the {what} takes only a layer per step: with fewer particles per step (a smaller CFD \
                 step, deltaT in system/controlDict) or a lower rate they keep up. Said again if the backlog doubles.",
                if first { "falls behind" } else { "still falls behind" },
                t + dt,
                rate * dt,
                self.state.injected
            ));
        }
        placed
    }

    /// The box holding every position at which a particle of radius `r` can
    /// be placed (before wrapping): a particle farther than the two radii
    /// from it cannot stand in the way of a placement.
    pub fn reach(&self, r: f64) -> (Vec3, Vec3) {
        let mut half = Vec3::zeros();
        for (e, h) in &self.axes {
            let h = (h - 1.05 * r).max(0.0);
            half += e.abs() * h;
        }
        if self.depth > 0.0 {
            half.z += (self.depth - 1.05 * r).max(0.0);
        }
        let c = self.centre + self.inward * (1.05 * r);
        (c - half, c + half)
    }

    /// Particles owed and not yet placed (deferred for lack of room).
    pub fn backlog(&self) -> f64 {
        self.state.owed
    }

    fn try_place(&mut self, p: &Particles, mesh: &FoamMesh, walls: &Walls, per: &Periodicity, r: f64) -> Option<(Vec3, usize)> {
        for _ in 0..50 {
            let mut x = self.centre + self.inward * (1.05 * r);
            for (e, half) in &self.axes {
                let h = (half - 1.05 * r).max(0.0);
                x += e * self.state.rng.range(-h, h);
            }
            if self.depth > 0.0 {
                let h = (self.depth - 1.05 * r).max(0.0);
                x.z += self.state.rng.range(-h, h);
            }
            per.wrap(&mut x);
            let c = match mesh.search(&x) {
                Some(c) => c,
                None => match mesh.locate(&x, 0) {
                    Location::Cell(c) => c,
                    Location::Outside { .. } => continue,
                },
            };
            let clear_of_particles = (0..p.len()).all(|j| per.separation(&x, &p.pos[j]).norm() >= r + p.radius[j]);
            let clear_of_walls = walls.candidates(&x).iter().all(|&k| (x - walls.triangles[k].closest_point(&x)).norm() >= r);
            if clear_of_particles && clear_of_walls {
                return Some((x, c));
            }
        }
        None
    }
}

/// Area of face `f` [m^2] (Newell's method).
fn face_area(mesh: &FoamMesh, f: usize) -> f64 {
    let pts: Vec<Vec3> = mesh.face(f).collect();
    let mut a = Vec3::zeros();
    for k in 0..pts.len() {
        a += pts[k].cross(&pts[(k + 1) % pts.len()]);
    }
    0.5 * a.norm()
}
