//! Spatial sort: particles near in space are put near in memory.

use crate::Vec3;
use rayon::prelude::*;

/// A permutation that sorts particles by the bins of a grid of spacing `h`,
/// with the longest axis of the particle cloud varying slowest, so that
/// particles near in space are near in memory (random memory order was
/// measured 6x slower for the pair forces).
pub fn spatial_order(pos: &[Vec3], h: f64) -> Vec<u32> {
    if pos.is_empty() {
        return Vec::new();
    }
    let mut lo = Vec3::repeat(f64::MAX);
    let mut hi = Vec3::repeat(f64::MIN);
    for p in pos {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let ext = hi - lo;
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&a, &b| ext[b].partial_cmp(&ext[a]).unwrap_or(std::cmp::Ordering::Equal));
    let n: Vec<u64> = (0..3).map(|a| ((ext[a] / h) as u64).clamp(0, 1 << 20) + 1).collect();
    let key = |p: &Vec3| -> u64 {
        let b = |a: usize| (((p[a] - lo[a]) / h) as u64).min(n[a] - 1);
        (b(axes[0]) * n[axes[1]] + b(axes[1])) * n[axes[2]] + b(axes[2])
    };
    let mut keyed: Vec<(u64, u32)> = pos.par_iter().enumerate().map(|(i, p)| (key(p), i as u32)).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}
