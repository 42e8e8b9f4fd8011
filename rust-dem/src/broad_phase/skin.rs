//! Per-particle skins: a particle fast enough to cross the shared skin in a
//! few steps gets a longer one of its own, so that it no longer forces
//! everyone's neighbour-list rebuild every few steps (the jet through an
//! orifice: one particle at 2.4 m/s among thousands at 0.2 m/s rebuilt the
//! list every 2.3 steps).
//!
//! The list holds a pair (i, j) while |x_i - x_j| < r_i + r_j + (s_i + s_j) / 2
//! at the build, and is rebuilt once some particle k has moved s_k / 2: until
//! then two particles have closed in by less than s_i / 2 + s_j / 2, so no
//! pair outside the list can touch. With one shared skin s this is the usual
//! rule (pairs within r_i + r_j + s, rebuild at s / 2).

use crate::Vec3;

/// A particle's skin is set to last this many DEM steps at its speed at the
/// build (twice that many steps of travel cover its half-skin trigger).
pub const TARGET_STEPS: f64 = 16.0;

/// The longest skin, in shared skins: a faster particle rebuilds the list
/// sooner, as every particle did before (its candidate search grows with the
/// square of its skin in a slab).
pub const MAX_RATIO: f64 = 8.0;

/// The skin of each particle [m] for velocities `vel` [m/s], shared skin
/// `skin` [m] and DEM step `h` [s]: `skin`, or 2 TARGET_STEPS |v| h when that
/// is longer (at most MAX_RATIO `skin`).
pub fn particle_skins(vel: &[Vec3], skin: f64, h: f64) -> Vec<f64> {
    let k = 2.0 * TARGET_STEPS * h;
    let cap = MAX_RATIO * skin;
    vel.iter()
        .map(|v| {
            let s = k * v.norm();
            if s > skin { s.min(cap) } else { skin }
        })
        .collect()
}
