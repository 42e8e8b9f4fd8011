//! Contact geometry of a particle pair.

use super::Kinematics;
use crate::Vec3;
use crate::broad_phase::Periodicity;
use crate::contact::ContactGeometry;

/// The contact of particles `i` and `j`, seen from `i` (the normal points
/// from `j` to `i`), or None when they do not touch. The separation is the
/// shortest under the periodic images.
#[inline(always)]
pub fn geometry(k: &Kinematics<'_>, per: &Periodicity, i: usize, j: usize) -> Option<ContactGeometry> {
    geometry_at(k, i, j, &per.separation(&k.pos[i], &k.pos[j]))
}

/// As [`geometry`], given the shortest separation `d` = x_i - x_j.
#[inline(always)]
pub fn geometry_at(k: &Kinematics<'_>, i: usize, j: usize, d: &Vec3) -> Option<ContactGeometry> {
    let (ri, rj) = (k.radius[i], k.radius[j]);
    let dist2 = d.norm_squared();
    let reach = ri + rj;
    if dist2 >= reach * reach {
        return None;
    }
    Some(at(k, i, j, d, dist2))
}

/// The geometry of pair (i, j) at separation `d` (|d|^2 = `dist2`).
#[inline(always)]
fn at(k: &Kinematics<'_>, i: usize, j: usize, d: &Vec3, dist2: f64) -> ContactGeometry {
    let (ri, rj) = (k.radius[i], k.radius[j]);
    let reach = ri + rj;
    let dist = dist2.sqrt();
    let overlap = reach - dist;
    // Coincident centres: any normal will do, and no 0/0.
    let n = if dist > 1e-12 * ri { d * (1.0 / dist) } else { Vec3::x() };
    let (vel, omega, mass) = (k.vel, k.omega, k.mass);
    let v_rel = (vel[i] + omega[i].cross(&(-n * ri))) - (vel[j] + omega[j].cross(&(n * rj)));
    ContactGeometry {
        normal: n,
        overlap,
        v_rel,
        omega_rel: omega[i] - omega[j],
        r_eff: ri * rj / reach,
        m_eff: mass[i] * mass[j] / (mass[i] + mass[j]),
        r_i: ri,
    }
}

/// As [`geometry`], and also a pair apart that meets within `h` [s] at its
/// current approach rate, or any pair apart when `apart` (a sub-cycled
/// contact that ended inside the last step and still has its rate to
/// settle), with the gap as a negative overlap: for the sub-cycled normal
/// contact.
#[inline(always)]
pub fn geometry_ahead(k: &Kinematics<'_>, per: &Periodicity, i: usize, j: usize, h: f64, apart: bool) -> Option<ContactGeometry> {
    geometry_ahead_at(k, i, j, &per.separation(&k.pos[i], &k.pos[j]), h, apart)
}

/// As [`geometry_ahead`], given the shortest separation `d` = x_i - x_j.
#[inline(always)]
pub fn geometry_ahead_at(k: &Kinematics<'_>, i: usize, j: usize, d: &Vec3, h: f64, apart: bool) -> Option<ContactGeometry> {
    let reach = k.radius[i] + k.radius[j];
    let dist2 = d.norm_squared();
    let vel = k.vel;
    if dist2 >= reach * reach && !apart {
        // Apart: closing along the centre line fast enough to touch in h?
        let closing = -(vel[i] - vel[j]).dot(d);
        if closing <= 0.0 {
            return None;
        }
        let dist = dist2.sqrt();
        if dist - reach >= closing / dist * h {
            return None;
        }
    }
    Some(at(k, i, j, d, dist2))
}
