//! Shear lift on one particle: Saffman-Mei (Sommerfeld's form).

use super::FluidProps;
use crate::Vec3;
use std::f64::consts::PI;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lift_vanishes_without_shear() {
        let fp = FluidProps { rho: 747.0, mu: 1.25e-3, g: Vec3::zeros() };
        assert_eq!(saffman_mei_lift(&Vec3::x(), &Vec3::zeros(), &Vec3::zeros(), 2e-4, &fp), Vec3::zeros());
        let l = saffman_mei_lift(&Vec3::x(), &Vec3::zeros(), &(Vec3::z() * 100.0), 2e-4, &fp);
        // (u - v) x w = x cross z = -y.
        assert!(l.y < 0.0 && l.x == 0.0);
    }
}
