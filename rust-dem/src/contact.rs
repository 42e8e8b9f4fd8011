//! Contact forces: Hertz-Mindlin with tangential history, Coulomb cap,
//! constant-torque rolling resistance and constant-force cohesion
//! (physics.md section 3). Sub-models are pure functions of an immutable
//! contact geometry and the pair's history.

use crate::Vec3;
use crate::config::{CohesionModel, CohesionRadius, Settings};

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

/// Coefficients of one kind of contact (particle-particle or particle-wall).
#[derive(Debug, Clone, Copy)]
pub struct ContactLaw {
    /// E* [Pa].
    pub e_star: f64,
    /// G* [Pa].
    pub g_star: f64,
    /// beta = ln(e) / sqrt(ln(e)^2 + pi^2) [-] (negative).
    pub beta: f64,
    /// Sliding friction coefficient [-].
    pub friction: f64,
    /// Rolling resistance coefficient [-].
    pub rolling: f64,
    /// Work of cohesion or adhesion gamma [J/m^2] (0: none).
    pub cohesion_energy: f64,
    /// Choice of R_c in F_C = 1.5 pi gamma R_c.
    pub cohesion_radius: CohesionRadius,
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
}

impl ContactForce {
    /// Torque on a particle of radius `r` from the tangential force, for the
    /// contact normal `n` pointing towards that particle's centre side as for i.
    pub fn tangential_torque(&self, n: &Vec3, r: f64, overlap: f64) -> Vec3 {
        (-n * (r - 0.5 * overlap)).cross(&self.tangential)
    }
}

fn damping_beta(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

impl ContactLaw {
    /// Particle-particle and particle-wall laws from the settings.
    pub fn from_settings(s: &Settings) -> (ContactLaw, ContactLaw) {
        let p = &s.particles;
        let w = &s.walls;
        let g_p = p.shear_modulus();
        let g_w = w.youngs_modulus / (2.0 * (1.0 + w.poissons_ratio));
        let one_p = (1.0 - p.poissons_ratio.powi(2)) / p.youngs_modulus;
        let one_w = (1.0 - w.poissons_ratio.powi(2)) / w.youngs_modulus;
        let two_p = (2.0 - p.poissons_ratio) / g_p;
        let two_w = (2.0 - w.poissons_ratio) / g_w;
        let beta = damping_beta(s.contact.restitution);
        let (gamma, gamma_w, radius) = match s.contact.cohesion {
            CohesionModel::None => (0.0, 0.0, CohesionRadius::Particle),
            CohesionModel::Constant { energy, wall_energy, radius } => (energy, wall_energy, radius),
        };
        let pp = ContactLaw {
            e_star: 1.0 / (2.0 * one_p),
            g_star: 1.0 / (2.0 * two_p),
            beta,
            friction: s.contact.friction,
            rolling: s.contact.rolling_friction,
            cohesion_energy: gamma,
            cohesion_radius: radius,
        };
        let pw = ContactLaw {
            e_star: 1.0 / (one_p + one_w),
            g_star: 1.0 / (two_p + two_w),
            beta,
            friction: s.contact.wall_friction,
            rolling: s.contact.rolling_friction,
            cohesion_energy: gamma_w,
            cohesion_radius: radius,
        };
        (pp, pw)
    }

    /// Hertz-Mindlin force on particle i. `xi_t` is the tangential spring
    /// (history), rotated into the current tangent plane and advanced by `dt`.
    ///
    /// F_n = k_n delta - gamma_n v_n - F_C, k_n = 4/3 E* sqrt(R* delta),
    /// gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* sqrt(R* delta);
    /// F_t = -S_t xi_t - gamma_t v_t, S_t = 8 G* sqrt(R* delta), |F_t| <= f |F_n|.
    pub fn force(&self, g: &ContactGeometry, xi_t: &mut Vec3, dt: f64) -> ContactForce {
        let n = g.normal;
        let delta = g.overlap;
        let sqrt_rd = (g.r_eff * delta).sqrt();
        let s_n = 2.0 * self.e_star * sqrt_rd;
        let s_t = 8.0 * self.g_star * sqrt_rd;
        let c = -2.0 * (5.0f64 / 6.0).sqrt() * self.beta;
        let gamma_n = c * (s_n * g.m_eff).sqrt();
        let gamma_t = c * (s_t * g.m_eff).sqrt();

        let v_n = g.v_rel.dot(&n);
        let v_t = g.v_rel - n * v_n;
        // Repulsive part: elastic plus damping (never attractive, so a
        // separating contact does not pull).
        let f_rep = (2.0 / 3.0 * s_n * delta - gamma_n * v_n).max(0.0);
        let f_c = match self.cohesion_energy {
            gamma if gamma > 0.0 => {
                let rc = match self.cohesion_radius {
                    CohesionRadius::Effective => g.r_eff,
                    CohesionRadius::Particle => g.r_i,
                };
                1.5 * std::f64::consts::PI * gamma * rc
            }
            _ => 0.0,
        };

        // Rotate the spring into the tangent plane, keeping its length.
        let len = xi_t.norm();
        let proj = *xi_t - n * xi_t.dot(&n);
        let pl = proj.norm();
        *xi_t = if pl > 0.0 { proj * (len / pl) } else { Vec3::zeros() };
        *xi_t += v_t * dt;
        let mut f_t = -(*xi_t) * s_t - v_t * gamma_t;
        let cap = self.friction * f_rep;
        let ft = f_t.norm();
        if ft > cap {
            // Sliding: scale the force to the Coulomb limit and the spring to match.
            f_t = if ft > 0.0 { f_t * (cap / ft) } else { Vec3::zeros() };
            *xi_t = if s_t > 0.0 { -(f_t + v_t * gamma_t) / s_t } else { Vec3::zeros() };
        }

        let force = n * (f_rep - f_c) + f_t;
        // Rolling resistance: constant torque mu_r R* |F_n| against the
        // relative rolling velocity (physics.md section 3).
        let mut rolling = Vec3::zeros();
        if self.rolling > 0.0 {
            let w = g.omega_rel - n * g.omega_rel.dot(&n);
            let wn = w.norm();
            if wn > 1e-12 {
                rolling = -w * (self.rolling * g.r_eff * f_rep / wn);
            }
        }
        ContactForce { force, tangential: f_t, rolling }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(e: f64) -> ContactLaw {
        ContactLaw {
            e_star: 1e7,
            g_star: 4e6,
            beta: damping_beta(e),
            friction: 0.5,
            rolling: 0.0,
            cohesion_energy: 0.0,
            cohesion_radius: CohesionRadius::Particle,
        }
    }

    /// Integrate a head-on impact of two equal spheres and return the
    /// restitution and the contact duration.
    fn impact(e: f64, v0: f64) -> (f64, f64) {
        let (r, rho): (f64, f64) = (2e-4, 916.0);
        let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let m_eff = 0.5 * m;
        let l = law(e);
        let dt = 1e-9;
        // Relative coordinate: overlap delta, closing speed u.
        let (mut delta, mut u, mut t) = (0.0f64, v0, 0.0);
        let mut xi = Vec3::zeros();
        loop {
            delta += u * dt;
            t += dt;
            if delta <= 0.0 {
                break;
            }
            let g = ContactGeometry {
                normal: Vec3::x(),
                overlap: delta,
                v_rel: -Vec3::x() * u,
                omega_rel: Vec3::zeros(),
                r_eff: 0.5 * r,
                m_eff,
                r_i: r,
            };
            u -= l.force(&g, &mut xi, dt).force.x / m_eff * dt;
        }
        (-u / v0, t)
    }

    #[test]
    fn elastic_hertz_contact_time_matches_theory() {
        // Hertz: t_c = 2.8683 (m*^2 / (R* E*^2 v0))^(1/5); dt/t_c ~ 1e-4, so
        // the discrete duration agrees to well under 0.5 %.
        let v0 = 0.1;
        let (e, t) = impact(1.0, v0);
        let (r, rho): (f64, f64) = (2e-4, 916.0);
        let m_eff = 0.5 * rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let tc = 2.8683 * (m_eff * m_eff / (0.5 * r * 1e14 * v0)).powf(0.2);
        assert!((t / tc - 1.0).abs() < 5e-3, "t = {t}, tc = {tc}");
        assert!((e - 1.0).abs() < 1e-3, "e = {e}");
    }

    #[test]
    fn damping_gives_roughly_the_requested_restitution() {
        // The usual damping formula is approximate for Hertz, the more so at
        // low e because the net normal force is never allowed to pull; within
        // 10 % for e >= 0.6 here (the DEM-core issue calibrates it to 2 %).
        for e in [0.6, 0.8, 0.95] {
            let (got, _) = impact(e, 0.2);
            assert!((got / e - 1.0).abs() < 0.1, "e = {e}, got {got}");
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
        let f = l.force(&g, &mut Vec3::zeros(), 1e-6).force.x;
        let fc = 1.5 * std::f64::consts::PI * 0.5 * 2e-4;
        assert!((f + fc).abs() < 1e-3 * fc, "{f} vs {fc}");
    }
}
