//! Fluid forces on particles (physics.md section 2): Schiller-Naumann drag,
//! pressure-gradient force (with buoyancy) and Saffman-Mei lift.

use crate::Vec3;
use crate::config::FluidForces;
use std::f64::consts::PI;

/// Fluid state of one cell, as handed over by the solver each CFD step.
#[derive(Debug, Clone, Copy)]
pub struct FluidAtParticle {
    /// Fluid velocity u [m/s].
    pub u: Vec3,
    /// Gradient of OpenFOAM's kinematic pressure (no hydrostatic part) [m/s^2].
    pub grad_p: Vec3,
    /// Vorticity curl(u) [1/s] (zero when lift is off).
    pub curl_u: Vec3,
    /// Void fraction of the cell [-] (for the Di Felice correction).
    pub alpha: f64,
    /// Least-squares gradient of u, (grad u)_ij = d u_i / d x_j [1/s]
    /// (zero unless the velocity is interpolated).
    pub grad_u: nalgebra::Matrix3<f64>,
}

/// Uniform fluid properties.
#[derive(Debug, Clone, Copy)]
pub struct FluidProps {
    /// Density rho [kg/m^3].
    pub rho: f64,
    /// Dynamic viscosity mu [Pa s].
    pub mu: f64,
    /// Gravity g [m/s^2].
    pub g: Vec3,
}

/// Forces of the fluid on one particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct FluidForce {
    /// Drag coefficient beta [kg/s], F_drag = beta (u - v): the implicit part.
    pub beta: f64,
    /// Explicit force (lift) [N], sent back to the fluid with opposite sign.
    pub explicit: Vec3,
    /// Pressure-gradient force including buoyancy [N] (already in the fluid's
    /// -alpha grad p, so not sent back).
    pub pressure: Vec3,
}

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

/// Saffman-Mei lift (Sommerfeld's form) on a sphere of radius `r` moving at
/// `v` in a fluid of velocity `u` and vorticity `w`:
/// F = C_L rho pi r^3 (u - v) x w, C_L = 4.1126 / sqrt(Re_s) f(Re_p, Re_s).
pub fn saffman_mei_lift(u: &Vec3, v: &Vec3, w: &Vec3, r: f64, fp: &FluidProps) -> Vec3 {
    let slip = u - v;
    let (s, wn) = (slip.norm(), w.norm());
    // No slip or no shear: no lift (and no 0/0 in the coefficients).
    if s < 1e-12 || wn < 1e-12 {
        return Vec3::zeros();
    }
    let d = 2.0 * r;
    let re_p = fp.rho * s * d / fp.mu;
    let re_s = fp.rho * d * d * wn / fp.mu;
    let beta = 0.5 * re_s / re_p;
    let f = if re_p <= 40.0 {
        (1.0 - 0.3314 * beta.sqrt()) * (-re_p / 10.0).exp() + 0.3314 * beta.sqrt()
    } else {
        0.0524 * (beta * re_p).sqrt()
    };
    let c_l = 4.1126 / re_s.sqrt() * f;
    slip.cross(w) * (c_l * fp.rho * PI * r.powi(3))
}

/// Di Felice (1994) correction of the single-particle drag for the
/// neighbours: alpha^(-chi), chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2),
/// Re_p from the superficial slip.
pub fn di_felice_factor(alpha: f64, re_p: f64) -> f64 {
    let l = 1.5 - re_p.max(1e-12).log10();
    let chi = 3.7 - 0.65 * (-0.5 * l * l).exp();
    alpha.clamp(1e-3, 1.0).powf(-chi)
}

/// The fluid seen by a particle at offset `dx` from its cell centre: the
/// cell's state with u interpolated from its gradient when switched on.
#[inline]
pub fn at_particle(cell: &FluidAtParticle, dx: &Vec3, interpolate: bool) -> FluidAtParticle {
    let mut f = *cell;
    if interpolate {
        f.u += cell.grad_u * dx;
    }
    f
}

/// All switched-on fluid forces on a particle of radius `r` and velocity `v`.
#[inline]
pub fn fluid_force(on: &FluidForces, f: &FluidAtParticle, v: &Vec3, r: f64, fp: &FluidProps) -> FluidForce {
    let mut out = FluidForce::default();
    if on.drag {
        let slip = (f.u - v).norm();
        out.beta = if on.di_felice {
            // Di Felice (1994): the drag of an isolated sphere at the
            // superficial slip alpha |u - v|, times alpha^(-chi):
            // F = beta_SN(alpha |u - v|) alpha (u - v) alpha^(-chi).
            let a = f.alpha.clamp(1e-3, 1.0);
            let sup = a * slip;
            schiller_naumann_beta(sup, 2.0 * r, fp) * a * di_felice_factor(a, fp.rho * sup * 2.0 * r / fp.mu)
        } else {
            schiller_naumann_beta(slip, 2.0 * r, fp)
        };
    }
    if on.pressure_gradient {
        // -V grad(p_abs) with p_abs = rho (p + g.x): pressure force plus buoyancy.
        let vol = 4.0 / 3.0 * PI * r.powi(3);
        out.pressure = -(f.grad_p + fp.g) * (fp.rho * vol);
    }
    if on.lift {
        out.explicit = saffman_mei_lift(&f.u, v, &f.curl_u, r, fp);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn buoyancy_is_the_weight_of_displaced_fluid() {
        let fp = FluidProps { rho: 747.0, mu: 1.25e-3, g: Vec3::new(0.0, -9.81, 0.0) };
        let on = FluidForces { drag: false, pressure_gradient: true, lift: false, di_felice: false, interpolate: false };
        let at = FluidAtParticle { u: Vec3::zeros(), grad_p: Vec3::zeros(), curl_u: Vec3::zeros(), alpha: 1.0, grad_u: nalgebra::Matrix3::zeros() };
        let f = fluid_force(&on, &at, &Vec3::zeros(), 2e-4, &fp);
        let want = 747.0 * 4.0 / 3.0 * PI * 8e-12 * 9.81;
        assert!((f.pressure.y - want).abs() < 1e-12 * want.max(1.0));
    }

    #[test]
    fn di_felice_is_one_in_a_dilute_cell_and_grows_with_packing() {
        assert_eq!(di_felice_factor(1.0, 10.0), 1.0);
        // Re_p = 10^1.5: chi = 3.7 - 0.65 = 3.05 exactly.
        let f = di_felice_factor(0.5, 10f64.powf(1.5));
        assert!((f - 0.5f64.powf(-3.05)).abs() < 1e-12, "{f}");
    }

    #[test]
    fn lift_vanishes_without_shear() {
        let fp = FluidProps { rho: 747.0, mu: 1.25e-3, g: Vec3::zeros() };
        assert_eq!(saffman_mei_lift(&Vec3::x(), &Vec3::zeros(), &Vec3::zeros(), 2e-4, &fp), Vec3::zeros());
        let l = saffman_mei_lift(&Vec3::x(), &Vec3::zeros(), &(Vec3::z() * 100.0), 2e-4, &fp);
        // (u - v) x w = x cross z = -y.
        assert!(l.y < 0.0 && l.x == 0.0);
    }
}
