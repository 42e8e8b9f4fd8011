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
/// In the bench/coupled state (a jet of about 15 % of the particles at
/// 2-3 m/s) the 95 % quantile was itself a jet speed, so jet particles kept
/// about the shared skin and rebuilt the list every 2.7 steps; with 0.9 it
/// was every 4 steps and the DEM 30 % cheaper (0.5-0.8 were no better:
/// more particles take the wider search of a fast one).
pub const SHARED_QUANTILE: f64 = 0.9;

/// The longest skin, in shared skins: a faster particle rebuilds the list
/// sooner, as every particle did before (its candidate search grows with the
/// square of its skin in a slab).
pub const MAX_RATIO: f64 = 8.0;

/// Steps a particle at the reference speed takes to cross half the shared
/// skin: particles slower than that keep the shared skin whatever the
/// quantile (in a settled bed, where rebuilds are rare anyway, nobody takes
/// a wider skin and its extra pairs).
pub const MIN_STEPS: f64 = 10.0;

/// The skin of each particle [m] for velocities `vel` [m/s], shared skin
/// `skin` [m] and DEM step `h` [s]: with the reference speed v_r the larger
/// of the speed v_q of the SHARED_QUANTILE and skin / (2 MIN_STEPS h), a
/// particle faster than v_r gets `skin` |v| / v_r (at most MAX_RATIO
/// `skin`), so that it crosses half its skin no sooner than a particle at
/// v_r crosses half the shared one; every other particle gets `skin`.
pub fn particle_skins(vel: &[Vec3], skin: f64, h: f64) -> Vec<f64> {
    let speed: Vec<f64> = vel.iter().map(|v| v.norm()).collect();
    match shared_quantile(&speed) {
        Some(v_q) => skins_at(&speed, skin, h, v_q),
        None => Vec::new(),
    }
}

/// The speed of the SHARED_QUANTILE among `speed` (None when empty).
pub fn shared_quantile(speed: &[f64]) -> Option<f64> {
    if speed.is_empty() {
        return None;
    }
    let mut sorted = speed.to_vec();
    let k = ((speed.len() - 1) as f64 * SHARED_QUANTILE) as usize;
    let (_, v_q, _) = sorted.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    Some(*v_q)
}

/// [`particle_skins`] for the speeds `speed` [m/s] with the quantile speed
/// `v_q` [m/s] given (a decomposed run takes it over all ranks' particles).
pub fn skins_at(speed: &[f64], skin: f64, h: f64, v_q: f64) -> Vec<f64> {
    let v_r = v_q.max(skin / (2.0 * MIN_STEPS * h));
    let cap = MAX_RATIO * skin;
    speed.iter().map(|&v| if v > v_r { (skin * (v / v_r)).min(cap) } else { skin }).collect()
}
