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

/// Particles faster than this quantile of the speeds get skins of their
/// own; the others share the skin, which then sets how often the list is
/// rebuilt (a flow that carries most particles fast is left as it was: a
/// longer skin for most of them would cost more in pairs than it saves).
pub const SHARED_QUANTILE: f64 = 0.95;

/// The longest skin, in shared skins: a faster particle rebuilds the list
/// sooner, as every particle did before (its candidate search grows with the
/// square of its skin in a slab).
pub const MAX_RATIO: f64 = 8.0;

/// The skin of each particle [m] for velocities `vel` [m/s] and shared skin
/// `skin` [m]: a particle faster than the speed v_q of the SHARED_QUANTILE
/// gets `skin` |v| / v_q (at most MAX_RATIO `skin`), so that it crosses half
/// its skin no sooner than a particle at v_q crosses half the shared one;
/// every other particle gets `skin`.
pub fn particle_skins(vel: &[Vec3], skin: f64) -> Vec<f64> {
    let speed: Vec<f64> = vel.iter().map(|v| v.norm()).collect();
    if speed.is_empty() {
        return Vec::new();
    }
    let mut sorted = speed.clone();
    let k = ((speed.len() - 1) as f64 * SHARED_QUANTILE) as usize;
    let (_, v_q, _) = sorted.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    let v_q = *v_q;
    let cap = MAX_RATIO * skin;
    speed.iter().map(|&v| if v > v_q && v_q > 0.0 { (skin * (v / v_q)).min(cap) } else if v > 0.0 && v_q == 0.0 { cap } else { skin }).collect()
}
