//! Fluid forces on particles (physics.md section 2), one file per force:
//! [`drag`] (Schiller-Naumann, Di Felice), [`pressure_gradient`] (with
//! buoyancy), [`lift`] (Saffman-Mei); [`interpolation`] gives the fluid a
//! particle sees. [`fluid_force`] adds up the ones a case switches on.

pub mod drag;
pub mod interpolation;
pub mod lift;
pub mod pressure_gradient;

pub use drag::{di_felice_factor, schiller_naumann_beta};
pub use interpolation::at_particle;
pub use lift::saffman_mei_lift;

use crate::Vec3;
use crate::config::FluidForces;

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

/// The fluid the particles see during a CFD step: the solver's fields per
/// cell and the fluid's properties.
#[derive(Debug, Clone)]
pub struct FluidSample {
    /// Fluid state per cell.
    pub cells: Vec<FluidAtParticle>,
    /// Fluid properties.
    pub props: FluidProps,
}

impl FluidSample {
    /// A quiescent fluid of `n` cells (water-like until the solver sets it).
    pub fn new(n: usize, g: Vec3) -> FluidSample {
        let still = FluidAtParticle { u: Vec3::zeros(), grad_p: Vec3::zeros(), curl_u: Vec3::zeros(), alpha: 1.0, grad_u: nalgebra::Matrix3::zeros() };
        FluidSample { cells: vec![still; n], props: FluidProps { rho: 1.0, mu: 1e-3, g } }
    }

    /// Take the fluid fields of the coming step: `u`, `grad_p` and `curl_u`
    /// (optional) 3 values per cell, the void fraction `alpha` of the last
    /// DEM step per cell, rho [kg/m^3] and mu [Pa s]. The lengths are
    /// checked by the caller.
    pub fn set(&mut self, u: &[f64], grad_p: &[f64], curl_u: Option<&[f64]>, alpha: &[f64], rho: f64, mu: f64) {
        for (c, f) in self.cells.iter_mut().enumerate() {
            f.u = Vec3::new(u[3 * c], u[3 * c + 1], u[3 * c + 2]);
            f.grad_p = Vec3::new(grad_p[3 * c], grad_p[3 * c + 1], grad_p[3 * c + 2]);
            if let Some(w) = curl_u {
                f.curl_u = Vec3::new(w[3 * c], w[3 * c + 1], w[3 * c + 2]);
            }
            f.alpha = alpha[c];
        }
        self.props = FluidProps { rho, mu, g: self.props.g };
    }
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
        out.pressure = pressure_gradient::pressure_force(&f.grad_p, r, fp);
    }
    if on.lift {
        out.explicit = saffman_mei_lift(&f.u, v, &f.curl_u, r, fp);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn buoyancy_is_the_weight_of_displaced_fluid() {
        let fp = FluidProps { rho: 747.0, mu: 1.25e-3, g: Vec3::new(0.0, -9.81, 0.0) };
        let on = FluidForces { drag: false, pressure_gradient: true, lift: false, di_felice: false, interpolate: false };
        let at = FluidAtParticle { u: Vec3::zeros(), grad_p: Vec3::zeros(), curl_u: Vec3::zeros(), alpha: 1.0, grad_u: nalgebra::Matrix3::zeros() };
        let f = fluid_force(&on, &at, &Vec3::zeros(), 2e-4, &fp);
        let want = 747.0 * 4.0 / 3.0 * PI * 8e-12 * 9.81;
        assert!((f.pressure.y - want).abs() < 1e-12 * want.max(1.0));
    }

}
