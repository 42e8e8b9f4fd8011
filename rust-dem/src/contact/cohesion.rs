//! Cohesion: a constant force F_C = 1.5 pi gamma R_c while in contact (the
//! JKR pull-off force; physics.md section 3).

use super::ContactGeometry;
use crate::config::CohesionRadius;
use std::f64::consts::PI;

/// Cohesion of one kind of contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cohesion {
    /// Work of cohesion or adhesion gamma [J/m^2] (0: none); the
    /// temperature law may change it during a run.
    pub energy: f64,
    /// Choice of R_c in F_C = 1.5 pi gamma R_c.
    pub radius: CohesionRadius,
}

impl Cohesion {
    /// Cohesion force F_C = 1.5 pi gamma R_c [N].
    #[inline(always)]
    pub fn force(&self, g: &ContactGeometry) -> f64 {
        let rc = match self.radius {
            CohesionRadius::Effective => g.r_eff,
            CohesionRadius::Particle => g.r_i,
        };
        1.5 * PI * self.energy * rc
    }
}
