//! Rolling resistance: a constant directional torque.

use crate::Vec3;

/// Rolling resistance with coefficient mu_r [-] (0: off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rolling {
    /// Rolling resistance coefficient mu_r [-].
    pub coefficient: f64,
}

impl Rolling {
    /// Constant torque mu_r R* |F_n| [N m] on particle i against the
    /// relative rolling velocity (the part of `omega_rel` [rad/s] normal to
    /// `n`); `r_eff` [m], `f_rep` the repulsive normal force [N].
    #[inline(always)]
    pub fn torque(&self, omega_rel: &Vec3, n: &Vec3, r_eff: f64, f_rep: f64) -> Vec3 {
        let w = omega_rel - n * omega_rel.dot(n);
        let wn = w.norm();
        if wn > 1e-12 { -w * (self.coefficient * r_eff * f_rep / wn) } else { Vec3::zeros() }
    }
}
