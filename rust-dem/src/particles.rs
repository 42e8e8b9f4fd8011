//! Particle state, stored as a structure of arrays.

use crate::Vec3;
use crate::coupling::self_induced::Wake;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// All particles of a world. Index `i` refers to the same particle in every
/// array; `id` is the stable identity (kept across removal and re-sorting).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Particles {
    /// Stable ids.
    pub id: Vec<u64>,
    /// Centre positions [m].
    pub pos: Vec<Vec3>,
    /// Velocities [m/s].
    pub vel: Vec<Vec3>,
    /// Angular velocities [rad/s].
    pub omega: Vec<Vec3>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Masses [kg].
    pub mass: Vec<f64>,
    /// Total force of the last evaluation [N] (kept for the next half kick).
    pub force: Vec<Vec3>,
    /// Total torque of the last evaluation [N m].
    pub torque: Vec<Vec3>,
    /// Mesh cell holding the centre.
    pub cell: Vec<usize>,
    /// Sum of the normal damping coefficients gamma_n of the particle's
    /// contacts at the last evaluation [kg/s]: sets the damping limit of the
    /// next one (forces.rs). Empty in states written before it existed.
    #[serde(default)]
    pub damping: Vec<f64>,
    /// Position correction of the next drift, times the mass [kg m]: what
    /// the sub-cycled normal contacts of the last evaluation move the
    /// particle beyond the kick's velocity (contact::subcycle). Empty in
    /// states written before it existed, and not written while all zero
    /// (explicit contacts).
    #[serde(default, skip_serializing_if = "all_zero")]
    pub disp: Vec<Vec3>,
    /// The particle's own wake (coupling::self_induced): its force history
    /// and the self-induced velocity of the current step. Default entries
    /// while the correction is off; not written while all empty.
    #[serde(default, skip_serializing_if = "no_wake")]
    pub wake: Vec<Wake>,
}

/// True when no particle has a wake history (nothing to save).
fn no_wake(v: &[Wake]) -> bool {
    v.iter().all(Wake::is_empty)
}

/// True when every vector is zero (nothing to save).
fn all_zero(v: &[Vec3]) -> bool {
    v.iter().all(|x| *x == Vec3::zeros())
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Append one particle at rest in force.
    pub fn push(&mut self, id: u64, pos: Vec3, vel: Vec3, radius: f64, mass: f64, cell: usize) {
        self.id.push(id);
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.cell.push(cell);
        self.damping.push(0.0);
        self.disp.push(Vec3::zeros());
        self.wake.push(Wake::default());
    }

    /// Keep the first `n` particles only.
    pub fn truncate(&mut self, n: usize) {
        let Particles { id, pos, vel, omega, radius, mass, force, torque, cell, damping, disp, wake } = self;
        id.truncate(n);
        pos.truncate(n);
        vel.truncate(n);
        omega.truncate(n);
        radius.truncate(n);
        mass.truncate(n);
        force.truncate(n);
        torque.truncate(n);
        cell.truncate(n);
        damping.truncate(n);
        disp.truncate(n);
        wake.truncate(n);
    }

    /// Remove the particles whose flag is set, keeping the order of the rest.
    pub fn retain(&mut self, remove: &[bool]) {
        fn keep<T: Clone>(v: &mut Vec<T>, remove: &[bool]) {
            let mut k = 0;
            v.retain(|_| {
                let r = !remove[k];
                k += 1;
                r
            });
        }
        keep(&mut self.id, remove);
        keep(&mut self.pos, remove);
        keep(&mut self.vel, remove);
        keep(&mut self.omega, remove);
        keep(&mut self.radius, remove);
        keep(&mut self.mass, remove);
        keep(&mut self.force, remove);
        keep(&mut self.torque, remove);
        keep(&mut self.cell, remove);
        keep(&mut self.damping, remove);
        keep(&mut self.disp, remove);
        keep(&mut self.wake, remove);
    }

    /// Reorder all arrays: the particle at `order[k]` moves to index k. The
    /// arrays are reordered in parallel (a copy each: no arithmetic).
    pub fn permute(&mut self, order: &[u32]) {
        fn apply<T: Clone + Send + Sync>(v: &mut Vec<T>, order: &[u32]) {
            let old = std::mem::take(v);
            *v = order.par_iter().with_min_len(4096).map(|&i| old[i as usize].clone()).collect();
        }
        let Particles { id, pos, vel, omega, radius, mass, force, torque, cell, damping, disp, wake } = self;
        // Wakes are moved, not copied (their histories are on the heap).
        let mut old = std::mem::take(wake);
        *wake = order.iter().map(|&i| std::mem::take(&mut old[i as usize])).collect();
        rayon::join(
            || rayon::join(|| (apply(id, order), apply(pos, order)), || (apply(vel, order), apply(omega, order))),
            || {
                rayon::join(
                    || (apply(radius, order), apply(mass, order), apply(cell, order)),
                    || (apply(force, order), apply(torque, order), (apply(damping, order), apply(disp, order))),
                )
            },
        );
    }

    /// Moment of inertia of particle `i`, solid sphere: I = 2/5 m r^2 [kg m^2].
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass[i] * self.radius[i] * self.radius[i]
    }

    /// Total kinetic energy, translation and rotation [J].
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| 0.5 * self.mass[i] * self.vel[i].norm_squared() + 0.5 * self.inertia(i) * self.omega[i].norm_squared())
            .sum::<f64>()
            + 0.0
    }

    /// Total volume [m^3].
    pub fn total_volume(&self) -> f64 {
        self.radius.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).sum()
    }
}
