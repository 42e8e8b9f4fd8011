//! Deposited particles: at rest on a wall or held in a cluster.

use crate::broad_phase::CellList;
use crate::geometry::Geometry;
use crate::particles::Particles;

/// Particles deposited: slower than `speed` [m/s] and touching a wall or
/// another particle (at rest on a wall or held in a cluster). Costs a
/// cell-list pass over all particles: call it once per CFD step at most.
/// Only the first `owned` are counted (the rest, a decomposed run's ghosts,
/// are touched but counted by their own rank).
pub fn count(p: &Particles, geo: &Geometry, speed: f64, owned: usize) -> usize {
    let n = p.len();
    let s2 = speed * speed;
    let slow: Vec<bool> = (0..n).map(|i| p.vel[i].norm_squared() < s2).collect();
    if !slow.iter().any(|&s| s) {
        return 0;
    }
    let mut touching: Vec<bool> = (0..n)
        .map(|i| {
            slow[i] && geo.walls.candidates(&p.pos[i]).iter().any(|&k| (p.pos[i] - geo.walls.triangles[k].closest_point(&p.pos[i])).norm() < p.radius[i])
        })
        .collect();
    let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
    let mut pairs = Vec::new();
    CellList::default().pairs(&p.pos, 2.0 * r_max, &geo.per, &mut pairs);
    for &(i, j) in &pairs {
        let (i, j) = (i as usize, j as usize);
        if (slow[i] || slow[j]) && geo.per.separation(&p.pos[i], &p.pos[j]).norm() < p.radius[i] + p.radius[j] {
            touching[i] = true;
            touching[j] = true;
        }
    }
    (0..owned.min(n)).filter(|&i| touching[i] && slow[i]).count()
}
