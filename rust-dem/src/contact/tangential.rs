//! Tangential force: an incremental spring with history, rotated into the
//! current tangent plane, with viscous damping and a Coulomb cap.

use crate::Vec3;

/// Coefficients of the tangential law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tangential {
    /// Sliding friction coefficient mu [-].
    pub friction: f64,
    /// Tangential damping coefficient (closed form of the tangential
    /// restitution, [`super::damping_closed_form`]).
    pub damping: f64,
}

/// Stiffness and damping of a tangential spring at this step.
#[derive(Debug, Clone, Copy)]
pub struct Spring {
    /// Tangential stiffness S_t [N/m].
    pub stiffness: f64,
    /// Tangential damping gamma_t [kg/s].
    pub damping: f64,
}

impl Tangential {
    /// Tangential force [N] on particle i, given the spring `xi` [m] (as seen
    /// from i, advanced here by `dt` [s]), the unit normal `n`, the
    /// tangential relative velocity `v_t` [m/s], the `spring` and the
    /// repulsive normal force `f_rep` [N].
    #[inline(always)]
    pub fn force(&self, xi: &mut Vec3, n: &Vec3, v_t: &Vec3, dt: f64, spring: Spring, f_rep: f64) -> Vec3 {
        let (s_t, gamma_t) = (spring.stiffness, spring.damping);
        // Rotate the spring into the tangent plane, keeping its length.
        let xn = xi.dot(n);
        if xn != 0.0 {
            let len2 = xi.norm_squared();
            let proj = *xi - n * xn;
            let pl2 = len2 - xn * xn;
            *xi = if pl2 > 1e-12 * len2 { proj * (len2 / pl2).sqrt() } else { Vec3::zeros() };
        }
        *xi += v_t * dt;
        let mut f_t = -*xi * s_t - v_t * gamma_t;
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
            *xi = if s_t > 0.0 { -f_t * (1.0 / s_t) } else { Vec3::zeros() };
        }
        f_t
    }
}
