//! Pressure-gradient force on one particle, with buoyancy.

use super::FluidProps;
use crate::Vec3;
use std::f64::consts::PI;

/// -V grad(p_abs) with p_abs = rho (p + g.x) on a sphere of radius `r` [m]:
/// the pressure force plus buoyancy [N]; `grad_p` is the gradient of
/// OpenFOAM's kinematic pressure [m/s^2].
#[inline]
pub fn pressure_force(grad_p: &Vec3, r: f64, fp: &FluidProps) -> Vec3 {
    let vol = 4.0 / 3.0 * PI * r.powi(3);
    -(grad_p + fp.g) * (fp.rho * vol)
}
