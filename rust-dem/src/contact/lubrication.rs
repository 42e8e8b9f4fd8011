//! Lubrication: the normal restitution of each contact from its impact
//! Stokes number (Joseph et al. 2001), fixed for the life of the contact.

use std::f64::consts::PI;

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

#[cfg(test)]
mod tests {
    use super::*;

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
