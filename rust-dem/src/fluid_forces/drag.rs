//! Drag on one particle: Schiller-Naumann for an isolated sphere, with
//! the Di Felice (1994) correction for its neighbours (physics.md section 2).

use super::FluidProps;
use std::f64::consts::PI;

/// Schiller-Naumann drag as a coefficient beta with F = beta (u - v):
/// beta = 3 pi mu d (1 + 0.15 Re^0.687) for Re < 1000, else
/// 0.5 * 0.44 rho pi r^2 |u - v|. Finite at zero slip (Stokes limit).
pub fn schiller_naumann_beta(slip: f64, d: f64, fp: &FluidProps) -> f64 {
    let re = fp.rho * slip * d / fp.mu;
    if re < 1000.0 {
        3.0 * PI * fp.mu * d * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.5 * 0.44 * fp.rho * PI * 0.25 * d * d * slip
    }
}

/// Di Felice (1994) correction of the single-particle drag for the
/// neighbours: alpha^(-chi), chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2),
/// Re_p from the superficial slip.
pub fn di_felice_factor(alpha: f64, re_p: f64) -> f64 {
    let l = 1.5 - re_p.max(1e-12).log10();
    let chi = 3.7 - 0.65 * (-0.5 * l * l).exp();
    alpha.clamp(1e-3, 1.0).powf(-chi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn drag_reduces_to_stokes_at_low_reynolds_number() {
        let fp = FluidProps { rho: 1000.0, mu: 1e-3, g: Vec3::zeros() };
        let d = 1e-5;
        let beta = schiller_naumann_beta(1e-6, d, &fp);
        let stokes = 3.0 * PI * 1e-3 * d;
        // Re = 1e-5 here: the correction 0.15 Re^0.687 is below 1e-4.
        assert!((beta / stokes - 1.0).abs() < 1e-4);
    }

    #[test]
    fn drag_matches_schiller_naumann_cd_at_re_10() {
        let fp = FluidProps { rho: 1000.0, mu: 1e-3, g: Vec3::zeros() };
        let d = 1e-3;
        let slip = 0.01; // Re = 10
        let f = schiller_naumann_beta(slip, d, &fp) * slip;
        let cd = 24.0 / 10.0 * (1.0 + 0.15 * 10f64.powf(0.687));
        let want = 0.5 * cd * fp.rho * PI * 0.25 * d * d * slip * slip;
        assert!((f / want - 1.0).abs() < 1e-12);
    }
    #[test]
    fn di_felice_is_one_in_a_dilute_cell_and_grows_with_packing() {
        assert_eq!(di_felice_factor(1.0, 10.0), 1.0);
        // Re_p = 10^1.5: chi = 3.7 - 0.65 = 3.05 exactly.
        let f = di_felice_factor(0.5, 10f64.powf(1.5));
        assert!((f - 0.5f64.powf(-3.05)).abs() < 1e-12, "{f}");
    }
}
