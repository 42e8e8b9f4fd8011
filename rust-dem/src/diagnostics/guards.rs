//! Run-time guards of the DEM step (the set-up check against the Rayleigh
//! time is in [`crate::config`]):
//!
//! * the contact time at the speed of the fastest particle against the step:
//!   a warning below 5 (`WARN_STEPS_PER_CONTACT`) steps per contact, an error
//!   below 2 (`MIN_STEPS_PER_CONTACT`);
//! * a particle moving more than its radius in one step (it can pass through
//!   a wall or another particle): a warning;
//! * a particle whose centre crossed a wall triangle in one step (tunnelled):
//!   detected by the world in the drift, reported with its id and removed.
//!
//! Why these thresholds (measured with `rust-dem/tests/extremes.rs`, wall
//! impacts of a 400 um sphere, e = 0.5, E 1e4-1e10 Pa, 0.1-10 m/s): with 4.4
//! or more steps per Hertz contact the restitution stays within 7 % of the
//! requested value; with 2.8 it came out 0.83 instead of 0.5, and with 1.1-2.2
//! steps the particle gained energy (e up to 2.9) or passed through the wall.
//! The Rayleigh time alone cannot say this: the Hertz contact time falls
//! with the impact speed as v^(-1/5), so the same step is safe for a resting
//! pile and unstable for a fast impact.

use crate::contact::Normal;
use crate::error::{DemError, Result};
use std::f64::consts::PI;

/// Fewer steps per contact than this at the fastest particle's speed: warning.
const WARN_STEPS_PER_CONTACT: f64 = 5.0;

/// Fewer steps per contact than this at the fastest particle's speed: the
/// run stops (energy is gained, particles pass through walls).
const MIN_STEPS_PER_CONTACT: f64 = 2.0;

/// Duration of an elastic Hertz impact [s]: t_c = 2.8683 (m*^2 / (R* E*^2
/// v))^(1/5) (Johnson, Contact Mechanics, eq. 11.24), for effective mass m*
/// [kg], radius R* [m], modulus E* [Pa] and normal impact speed v [m/s].
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    2.8683 * (m_eff * m_eff / (r_eff * e_star * e_star * v.max(1e-300))).powf(0.2)
}

/// Contact duration of the elastic law `normal` at impact speed `v` [s]; for
/// the linear spring pi sqrt(m* / k_n), whatever the speed.
pub fn contact_time(normal: &Normal, m_eff: f64, r_eff: f64, v: f64) -> f64 {
    match *normal {
        Normal::Hertz { e_star, .. } => hertz_contact_time(m_eff, r_eff, e_star, v),
        Normal::Linear { k_n, .. } => PI * (m_eff / k_n).sqrt(),
    }
}

/// Impact speed [m/s] at which a contact of `normal` lasts `steps` steps of
/// `h` [s]: the Hertz contact time inverted, v = (2.8683 (m*^2 / (R*
/// E*^2))^(1/5) / (steps h))^5. Infinite for the linear spring, whose
/// contact time does not depend on the speed.
pub fn speed_for_steps(normal: &Normal, m_eff: f64, r_eff: f64, steps: f64, h: f64) -> f64 {
    match *normal {
        Normal::Hertz { .. } => {
            // t_c(v) = t_c(1 m/s) v^(-1/5).
            let t1 = contact_time(normal, m_eff, r_eff, 1.0);
            (t1 / (steps * h)).powi(5)
        }
        Normal::Linear { .. } => f64::INFINITY,
    }
}

/// The fastest particle of a step.
#[derive(Debug, Clone, Copy)]
pub struct Fastest {
    /// Its id.
    pub id: u64,
    /// Its speed [m/s].
    pub speed: f64,
    /// Its radius [m].
    pub radius: f64,
    /// Its mass [kg].
    pub mass: f64,
}

/// What the guards found so far (counts) and which warnings were printed.
#[derive(Debug, Clone, Default)]
pub struct Guards {
    /// DEM steps in which the fastest particle moved more than its radius.
    pub fast_steps: u64,
    /// DEM steps in which a contact at the fastest particle's speed would last
    /// fewer than 5 (`WARN_STEPS_PER_CONTACT`) DEM steps.
    pub under_resolved_steps: u64,
    /// Particles whose centre crossed a wall in one step (also counted as lost).
    pub crossings: u64,
    warned_fast: bool,
    warned_resolution: bool,
}

impl Guards {
    /// Speed [m/s] above which a particle of radius `r` [m] and mass `m` [kg]
    /// needs [`Guards::check_step`] at step `h` [s]: the lowest of the speeds
    /// at which a pair (relative speed twice this) or a wall contact lasts
    /// 5 (`WARN_STEPS_PER_CONTACT`) steps, and of r / h (a radius per step).
    /// The drift compares every particle's speed with it, which costs one
    /// comparison per particle and step.
    pub fn watch_speed(h: f64, pp: &Normal, pw: &Normal, r: f64, m: f64) -> f64 {
        let pair = 0.5 * speed_for_steps(pp, 0.5 * m, 0.5 * r, WARN_STEPS_PER_CONTACT, h);
        let wall = speed_for_steps(pw, m, r, WARN_STEPS_PER_CONTACT, h);
        pair.min(wall).min(r / h)
    }

    /// For the linear spring the contact time does not depend on the speed:
    /// check it once against the step `h` [s] (an error below
    /// 2 (`MIN_STEPS_PER_CONTACT`) steps, a warning below 5 (`WARN_STEPS_PER_CONTACT`)).
    pub fn check_linear(&mut self, h: f64, pp: &Normal, pw: &Normal, r: f64, m: f64) -> Result<()> {
        if !matches!(pp, Normal::Linear { .. }) {
            return Ok(());
        }
        let (min, warn) = (MIN_STEPS_PER_CONTACT, WARN_STEPS_PER_CONTACT);
        let t_c = contact_time(pp, 0.5 * m, 0.5 * r, 1.0).min(contact_time(pw, m, r, 1.0));
        let steps = t_c / h;
        if steps < min {
            return Err(DemError::Physics(format!(
                "the DEM step {h:.3e} s is above the stability limit of the linear contact: a contact lasts {t_c:.3e} s, \
                 only {steps:.2} steps (at least {min}); set timeStep deltaT <= {:.3e} s or lower normalStiffness",
                t_c / warn
            )));
        }
        if steps < warn && !self.warned_resolution {
            self.warned_resolution = true;
            crate::diagnostics::messages::warning(&format!(
                "a linear contact lasts {t_c:.3e} s, only {steps:.2} DEM steps of {h:.3e} s; \
                 set timeStep deltaT <= {:.3e} s for a sound restitution. Printed once.",
                t_c / warn
            ));
        }
        Ok(())
    }

    /// Check the DEM step `h` [s] against the fastest particle at time `t`:
    /// head-on against a particle like itself (relative speed 2 v) with the
    /// pair law `pp`, and against a wall with `pw`; the shorter contact
    /// counts. `rayleigh_time` [s] turns the advice into a rayleighFraction.
    /// An error below 2 (`MIN_STEPS_PER_CONTACT`) steps per contact; warnings
    /// (each printed once) for fewer than 5 (`WARN_STEPS_PER_CONTACT`) and for
    /// a displacement above the radius per step.
    pub fn check_step(&mut self, fast: &Fastest, h: f64, pp: &Normal, pw: &Normal, rayleigh_time: f64, t: f64) -> Result<()> {
        if fast.speed <= 0.0 {
            return Ok(());
        }
        let (min, warn) = (MIN_STEPS_PER_CONTACT, WARN_STEPS_PER_CONTACT);
        let (r, m, v) = (fast.radius, fast.mass, fast.speed);
        let pair = contact_time(pp, 0.5 * m, 0.5 * r, 2.0 * v);
        let wall = contact_time(pw, m, r, v);
        let (t_c, with) = if pair < wall { (pair, "another particle (head-on)") } else { (wall, "a wall") };
        let steps = t_c / h;
        let advice = |n: f64| {
            let dt = t_c / n;
            format!("deltaT <= {dt:.3e} s (rayleighFraction <= {:.3})", dt / rayleigh_time)
        };
        if steps < min {
            return Err(DemError::Physics(format!(
                "the DEM step {h:.3e} s is above the stability limit at t = {t} s: particle {} moves at {v:.3e} m/s, and a \
                 contact with {with} at that speed lasts {t_c:.3e} s, only {steps:.2} steps (at least {min} \
                 are needed, {warn} for a sound restitution); set timeStep {} or find out why the particle is this fast",
                fast.id,
                advice(warn)
            )));
        }
        if steps < warn {
            self.under_resolved_steps += 1;
            if !self.warned_resolution {
                self.warned_resolution = true;
                crate::diagnostics::messages::warning(&format!(
                    "at t = {t} s particle {} moves at {v:.3e} m/s: a contact with {with} at that speed \
                     lasts {t_c:.3e} s, only {steps:.2} DEM steps of {h:.3e} s (restitution is off by more than 10 % below \
                     {warn}, energy is gained below about 3); for such speeds set timeStep {}. Printed once.",
                    fast.id,
                    advice(warn)
                ));
            }
        }
        if v * h > r {
            self.fast_steps += 1;
            if !self.warned_fast {
                self.warned_fast = true;
                crate::diagnostics::messages::warning(&format!(
                    "at t = {t} s particle {} moves {:.2} radii per DEM step ({v:.3e} m/s, step {h:.3e} s): \
                     it can pass through a wall or another particle in one step; keep v deltaT below the radius \
                     (deltaT < {:.3e} s at this speed). Printed once.",
                    fast.id,
                    v * h / r,
                    r / v
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hertz contact time of the paper's ice on itself at 1 m/s: m* = m/2,
    /// R* = r/2, E* = E / (2 (1 - nu^2)); 2.8683 (m*^2/(R* E*^2 v))^(1/5) by hand.
    #[test]
    fn hertz_contact_time_of_ice_pair() {
        let m = 916.0 * 4.0 / 3.0 * PI * 2e-4f64.powi(3);
        let e_star = 1e5 / (2.0 * (1.0 - 0.36 * 0.36));
        let t = hertz_contact_time(0.5 * m, 1e-4, e_star, 1.0);
        let by_hand = 2.8683 * ((0.5 * m).powi(2) / (1e-4 * e_star * e_star)).powf(0.2);
        assert!((t / by_hand - 1.0).abs() < 1e-14);
        assert!((1.6e-4..1.9e-4).contains(&t), "{t}");
    }

    #[test]
    fn too_few_steps_per_contact_is_an_error_naming_the_particle() {
        let n = Normal::Hertz { e_star: 5.74e4, g_star: 2e4 };
        let w = Normal::Hertz { e_star: 1.15e5, g_star: 4e4 };
        let fast = Fastest { id: 42, speed: 1.0, radius: 2e-4, mass: 3.07e-8 };
        let mut g = Guards::default();
        let e = g.check_step(&fast, 1e-4, &n, &w, 1.06e-4, 0.5).unwrap_err().to_string();
        assert!(e.contains("particle 42") && e.contains("stability limit") && e.contains("rayleighFraction"), "{e}");
        g.check_step(&fast, 1e-5, &n, &w, 1.06e-4, 0.5).unwrap();
        assert_eq!((g.under_resolved_steps, g.fast_steps), (0, 0));
    }
}
