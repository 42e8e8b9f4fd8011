//! Contact forces (physics.md section 3), one sub-model per contact mode:
//!
//! * normal: Hertz (`hertz`) or linear spring (`linear`), with damping
//!   calibrated to the requested restitution ([`damping`]);
//! * tangential: incremental spring with history, rotated into the current
//!   tangent plane, Coulomb cap;
//! * rolling: constant directional torque mu_r R* |F_n|;
//! * cohesion: constant force F_C = 1.5 pi gamma R_c while in contact;
//! * lubrication: the normal restitution of each contact from its impact
//!   Stokes number (Joseph et al. 2001), fixed for the life of the contact.
//!
//! Sub-models are pure functions of an immutable [`ContactGeometry`] and the
//! contact's [`History`].

pub mod damping;

use crate::Vec3;
use crate::config::{CohesionRadius, Lubrication, NormalModel, Settings};
use damping::{DampingTable, Elastic};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Geometry of one contact, computed once per pair and step.
#[derive(Debug, Clone, Copy)]
pub struct ContactGeometry {
    /// Unit normal from the partner (particle j or the wall) to particle i.
    pub normal: Vec3,
    /// Normal overlap delta_n > 0 [m].
    pub overlap: f64,
    /// Velocity of i relative to the partner at the contact point [m/s].
    pub v_rel: Vec3,
    /// Angular velocity of i relative to the partner [rad/s].
    pub omega_rel: Vec3,
    /// Effective radius R* [m].
    pub r_eff: f64,
    /// Effective mass m* [kg].
    pub m_eff: f64,
    /// Radius of particle i [m] (for the paper's cohesion radius).
    pub r_i: f64,
}

/// What a contact remembers from step to step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Tangential spring xi_t [m], as seen from particle i.
    pub xi: Vec3,
    /// Normal damping coefficient c of this contact (set at its first step,
    /// from the restitution or the lubrication model); negative: not yet set.
    pub damping: f64,
}

impl Default for History {
    fn default() -> Self {
        History { xi: Vec3::zeros(), damping: -1.0 }
    }
}

impl History {
    /// The same contact seen from the partner (the spring changes sign).
    pub fn mirrored(&self) -> History {
        History { xi: -self.xi, damping: self.damping }
    }
}

/// Elastic normal law with its stiffness parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normal {
    /// Hertz: F = 4/3 E* sqrt(R*) delta^(3/2); Mindlin tangential stiffness
    /// S_t = 8 G* sqrt(R* delta).
    Hertz {
        /// E* [Pa].
        e_star: f64,
        /// G* [Pa].
        g_star: f64,
    },
    /// Linear spring-dashpot: F = k_n delta, tangential k_t.
    Linear {
        /// Normal stiffness [N/m].
        k_n: f64,
        /// Tangential stiffness [N/m].
        k_t: f64,
    },
}

/// Lubrication-reduced restitution (Joseph et al., J. Fluid Mech. 433, 2001):
/// St_0 = m* |v_n| / (6 pi mu R*^2); e = e_dry + coefficient ln(x_c/x_0) / St_0
/// for St_0 > St_c, else e_low.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joseph {
    /// Dry restitution e_dry [-].
    pub dry_restitution: f64,
    /// The coefficient in front of ln(x_c/x_0)/St_0 [-].
    pub coefficient: f64,
    /// Roughness ratio x_c / x_0 [-].
    pub roughness_ratio: f64,
    /// Critical Stokes number St_c [-].
    pub critical_stokes: f64,
    /// Restitution at or below St_c [-].
    pub low_restitution: f64,
}

impl Joseph {
    /// Restitution of a contact that starts with normal speed `v_n` [m/s].
    pub fn restitution(&self, v_n: f64, m_eff: f64, r_eff: f64, mu: f64) -> f64 {
        let st = m_eff * v_n.abs() / (6.0 * PI * mu * r_eff * r_eff);
        if st > self.critical_stokes {
            (self.dry_restitution + self.coefficient * self.roughness_ratio.ln() / st).clamp(self.low_restitution, 1.0)
        } else {
            self.low_restitution
        }
    }
}

/// Coefficients of one kind of contact (particle-particle or particle-wall).
#[derive(Debug, Clone)]
pub struct ContactLaw {
    /// Elastic law.
    pub normal: Normal,
    /// Normal damping coefficient for the dry restitution.
    pub damping_dry: f64,
    /// Tangential damping coefficient.
    pub damping_t: f64,
    /// Sliding friction coefficient [-].
    pub friction: f64,
    /// Rolling resistance coefficient [-].
    pub rolling: f64,
    /// Work of cohesion or adhesion gamma [J/m^2] (0: none).
    pub cohesion_energy: f64,
    /// Choice of R_c in F_C = 1.5 pi gamma R_c.
    pub cohesion_radius: CohesionRadius,
    /// Lubrication model, if on.
    pub lubrication: Option<Joseph>,
    /// Fluid viscosity for the lubrication Stokes number [Pa s].
    pub viscosity: f64,
    /// sqrt(S_t / S_n): 4 G*/E* for Hertz-Mindlin, k_t/k_n for linear.
    sqrt_stiffness_ratio: f64,
    table: &'static DampingTable,
}

impl Normal {
    fn sqrt_stiffness_ratio(&self) -> f64 {
        match *self {
            Normal::Hertz { e_star, g_star } => (4.0 * g_star / e_star).sqrt(),
            Normal::Linear { k_n, k_t } => (k_t / k_n).sqrt(),
        }
    }
}

/// Forces of one contact on particle i (the partner gets the opposite).
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    /// Total force on i [N].
    pub force: Vec3,
    /// Tangential part of `force` [N]; it acts at the contact point, so it
    /// gives i the torque -(r_i - delta/2) n x F_t and the partner
    /// -(r_j - delta/2) n x F_t.
    pub tangential: Vec3,
    /// Rolling-resistance torque on i [N m]; the partner gets minus this.
    pub rolling: Vec3,
    /// Normal force magnitude without cohesion (repulsive part) [N].
    pub normal_repulsive: f64,
    /// Normal damping coefficient gamma_n this contact asks for, before any
    /// limit [kg/s] (summed per particle for the next step's limit).
    pub damping_rate: f64,
}

impl ContactForce {
    /// Torque on a particle of radius `r` from the tangential force, for the
    /// contact normal `n` pointing towards that particle's centre side as for i.
    #[inline]
    pub fn tangential_torque(&self, n: &Vec3, r: f64, overlap: f64) -> Vec3 {
        (-n * (r - 0.5 * overlap)).cross(&self.tangential)
    }
}

/// The closed-form damping coefficient c = -2 sqrt(5/6) beta(e), beta = ln e /
/// sqrt(ln^2 e + pi^2) (used for the tangential damping).
pub fn damping_closed_form(e: f64) -> f64 {
    let l = e.ln();
    -2.0 * (5.0f64 / 6.0).sqrt() * l / (l * l + PI * PI).sqrt()
}

/// Damping table of an elastic law, built once per process.
pub fn table(law: Elastic) -> &'static DampingTable {
    static HERTZ: OnceLock<DampingTable> = OnceLock::new();
    static LINEAR: OnceLock<DampingTable> = OnceLock::new();
    match law {
        Elastic::Hertz => HERTZ.get_or_init(|| DampingTable::new(Elastic::Hertz)),
        Elastic::Linear => LINEAR.get_or_init(|| DampingTable::new(Elastic::Linear)),
    }
}

impl ContactLaw {
    /// Particle-particle and particle-wall laws from the settings.
    pub fn from_settings(s: &Settings) -> (ContactLaw, ContactLaw) {
        let p = &s.particles;
        let w = &s.walls;
        let c = &s.contact;
        let g_p = p.shear_modulus();
        let g_w = w.youngs_modulus / (2.0 * (1.0 + w.poissons_ratio));
        let one_p = (1.0 - p.poissons_ratio.powi(2)) / p.youngs_modulus;
        let one_w = (1.0 - w.poissons_ratio.powi(2)) / w.youngs_modulus;
        let two_p = (2.0 - p.poissons_ratio) / g_p;
        let two_w = (2.0 - w.poissons_ratio) / g_w;
        let (normal_pp, normal_pw, elastic) = match c.normal {
            NormalModel::Hertz => (
                Normal::Hertz { e_star: 1.0 / (2.0 * one_p), g_star: 1.0 / (2.0 * two_p) },
                Normal::Hertz { e_star: 1.0 / (one_p + one_w), g_star: 1.0 / (two_p + two_w) },
                Elastic::Hertz,
            ),
            NormalModel::Linear { k_n, k_t } => (Normal::Linear { k_n, k_t }, Normal::Linear { k_n, k_t }, Elastic::Linear),
        };
        let table = table(elastic);
        let lubrication = match c.lubrication {
            Lubrication::None => None,
            Lubrication::Joseph { dry_restitution, coefficient, roughness_ratio, critical_stokes, low_restitution } => {
                Some(Joseph { dry_restitution, coefficient, roughness_ratio, critical_stokes, low_restitution })
            }
        };
        let (gamma, gamma_w) = match c.cohesion {
            crate::config::CohesionModel::None => (0.0, 0.0),
            crate::config::CohesionModel::Constant { energy, wall_energy, .. } => (energy, wall_energy),
        };
        let make = |normal: Normal, friction, energy| ContactLaw {
            normal,
            damping_dry: table.coefficient(c.restitution),
            damping_t: damping_closed_form(c.tangential_restitution),
            friction,
            rolling: c.rolling_friction,
            cohesion_energy: energy,
            cohesion_radius: match c.cohesion {
                crate::config::CohesionModel::Constant { radius, .. } => radius,
                crate::config::CohesionModel::None => CohesionRadius::Particle,
            },
            lubrication,
            viscosity: s.fluid_viscosity,
            sqrt_stiffness_ratio: normal.sqrt_stiffness_ratio(),
            table,
        };
        (make(normal_pp, c.friction, gamma), make(normal_pw, c.wall_friction, gamma_w))
    }

    /// Normal damping coefficient of a contact that starts now.
    pub fn start_damping(&self, g: &ContactGeometry) -> f64 {
        match &self.lubrication {
            Some(j) => {
                let e = j.restitution(g.v_rel.dot(&g.normal), g.m_eff, g.r_eff, self.viscosity);
                self.table.coefficient(e)
            }
            None => self.damping_dry,
        }
    }

    /// Cohesion force F_C = 1.5 pi gamma R_c [N].
    #[inline]
    pub fn cohesion_force(&self, g: &ContactGeometry) -> f64 {
        let rc = match self.cohesion_radius {
            CohesionRadius::Effective => g.r_eff,
            CohesionRadius::Particle => g.r_i,
        };
        1.5 * PI * self.cohesion_energy * rc
    }

    /// Contact force on particle i; advances the history `h` by `dt`.
    /// `damping_scale` (at most 1) multiplies the normal damping: the
    /// per-particle stability limit of the explicit integration (forces.rs).
    /// `COHESION` and `ROLLING` select at compile time whether those
    /// sub-models run, so a scene pays only for what it switches on.
    #[inline]
    pub fn force<const COHESION: bool, const ROLLING: bool>(
        &self,
        g: &ContactGeometry,
        h: &mut History,
        dt: f64,
        damping_scale: f64,
    ) -> ContactForce {
        if h.damping < 0.0 {
            h.damping = self.start_damping(g);
        }
        let n = g.normal;
        let delta = g.overlap;
        // Elastic force, normal stiffness S_n (for damping) and tangential stiffness S_t.
        let (f_el, s_n, s_t, t_by_n) = match self.normal {
            Normal::Hertz { e_star, g_star } => {
                let a = (g.r_eff * delta).sqrt();
                let s_n = 2.0 * e_star * a;
                (2.0 / 3.0 * s_n * delta, s_n, 8.0 * g_star * a, self.sqrt_stiffness_ratio)
            }
            Normal::Linear { k_n, k_t } => (k_n * delta, k_n, k_t, self.sqrt_stiffness_ratio),
        };
        // gamma = c sqrt(S m*); sqrt(S_t m*) = sqrt(S_t / S_n) sqrt(S_n m*),
        // and S_t / S_n is a constant of the law.
        let root = (s_n * g.m_eff).sqrt();
        let gamma_wanted = h.damping * root;
        let gamma_n = gamma_wanted * damping_scale;
        let gamma_t = self.damping_t * t_by_n * root;

        let v_n = g.v_rel.dot(&n);
        let v_t = g.v_rel - n * v_n;
        // Repulsive part: elastic plus damping, never pulling.
        let f_rep = (f_el - gamma_n * v_n).max(0.0);
        let f_c = if COHESION { self.cohesion_force(g) } else { 0.0 };

        // Rotate the spring into the tangent plane, keeping its length.
        let xn = h.xi.dot(&n);
        if xn != 0.0 {
            let len2 = h.xi.norm_squared();
            let proj = h.xi - n * xn;
            let pl2 = len2 - xn * xn;
            h.xi = if pl2 > 1e-12 * len2 { proj * (len2 / pl2).sqrt() } else { Vec3::zeros() };
        }
        h.xi += v_t * dt;
        let mut f_t = -h.xi * s_t - v_t * gamma_t;
        // Coulomb: |F_t| <= f |F_n|, with F_n the repulsive (elastic plus
        // damping) normal force, as LIGGGHTS does with cohesion.
        let cap = self.friction * f_rep;
        let ft2 = f_t.norm_squared();
        if ft2 > cap * cap {
            let ft = ft2.sqrt();
            f_t *= cap / ft;
            // On slip the spring alone carries the capped force (as LIGGGHTS
            // does), so that it always points against the slip; including the
            // damping here would leave a spring pushing along the slip.
            h.xi = if s_t > 0.0 { -f_t * (1.0 / s_t) } else { Vec3::zeros() };
        }

        let force = n * (f_rep - f_c) + f_t;
        let mut rolling = Vec3::zeros();
        if ROLLING && self.rolling > 0.0 {
            // Constant torque mu_r R* |F_n| against the relative rolling velocity.
            let w = g.omega_rel - n * g.omega_rel.dot(&n);
            let wn = w.norm();
            if wn > 1e-12 {
                rolling = -w * (self.rolling * g.r_eff * f_rep / wn);
            }
        }
        ContactForce { force, tangential: f_t, rolling, normal_repulsive: f_rep, damping_rate: gamma_wanted }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(e: f64) -> ContactLaw {
        let t = table(Elastic::Hertz);
        ContactLaw {
            normal: Normal::Hertz { e_star: 1e7, g_star: 4e6 },
            damping_dry: t.coefficient(e),
            damping_t: damping_closed_form(e),
            friction: 0.5,
            rolling: 0.0,
            cohesion_energy: 0.0,
            cohesion_radius: CohesionRadius::Particle,
            lubrication: None,
            viscosity: 1e-3,
            sqrt_stiffness_ratio: (1.6f64).sqrt(),
            table: t,
        }
    }

    #[test]
    fn cohesion_pulls_with_the_constant_force() {
        let mut l = law(0.5);
        l.cohesion_energy = 0.5;
        let g = ContactGeometry {
            normal: Vec3::x(),
            overlap: 1e-12,
            v_rel: Vec3::zeros(),
            omega_rel: Vec3::zeros(),
            r_eff: 1e-4,
            m_eff: 1e-7,
            r_i: 2e-4,
        };
        let f = l.force::<true, false>(&g, &mut History::default(), 1e-6, 1.0).force.x;
        let fc = 1.5 * PI * 0.5 * 2e-4;
        assert!((f + fc).abs() < 1e-3 * fc, "{f} vs {fc}");
    }

    #[test]
    fn joseph_restitution_follows_the_stokes_number() {
        let j = Joseph { dry_restitution: 0.8, coefficient: 1.8, roughness_ratio: 1e-3, critical_stokes: 17.0, low_restitution: 0.05 };
        let (m, r, mu) = (1e-8, 1e-4, 1e-3);
        // St = m v / (6 pi mu r^2): v for St = 100.
        let v = 100.0 * 6.0 * PI * mu * r * r / m;
        let want = 0.8 + 1.8 * (1e-3f64).ln() / 100.0;
        assert!((j.restitution(-v, m, r, mu) - want).abs() < 1e-12);
        assert_eq!(j.restitution(-v / 10.0, m, r, mu), 0.05);
    }
}
