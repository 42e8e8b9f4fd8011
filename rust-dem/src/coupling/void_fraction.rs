//! Void fraction: the particle volume mapped to the cells (by centre or
//! divided over satellite points), smoothed, and bounded by alphaMin
//! without dropping volume.

use crate::Vec3;
use crate::broad_phase::Periodicity;
use crate::config::VoidFractionModel;
use crate::geometry::mesh::{FoamMesh, Location};
use crate::particles::Particles;
use rayon::prelude::*;

/// Unit-sphere satellite points of equal volume: two shells at the radii
/// that split the sphere into equal-volume halves' midpoints, 14 directions
/// each (6 face and 8 corner directions of a cube), 28 points in all.
pub fn satellite_points() -> Vec<Vec3> {
    let mut dirs = Vec::with_capacity(14);
    for a in 0..3 {
        for s in [-1.0, 1.0] {
            let mut d = Vec3::zeros();
            d[a] = s;
            dirs.push(d);
        }
    }
    let c = 1.0 / 3f64.sqrt();
    for sx in [-c, c] {
        for sy in [-c, c] {
            for sz in [-c, c] {
                dirs.push(Vec3::new(sx, sy, sz));
            }
        }
    }
    let mut pts = Vec::with_capacity(28);
    for shell in 0..2 {
        // Shell k holds the volume between radii (k/2)^(1/3) and ((k+1)/2)^(1/3);
        // the point sits at the radius that halves that volume.
        let r = ((shell as f64 + 0.5) / 2.0).cbrt();
        pts.extend(dirs.iter().map(|d| d * r));
    }
    pts
}


/// What was done with the particle volume when mapping it to cells.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VolumeBalance {
    /// Total particle volume [m^3].
    pub particles: f64,
    /// Volume in the void-fraction field, sum (1 - alpha) V_cell [m^3].
    pub field: f64,
    /// Volume that could not be placed under the bound alphaMin [m^3].
    pub clipped: f64,
}

/// Solid volume per cell from the positions of the first `owned` particles
/// (all but the ghosts of a decomposed run).
pub fn solid_volume(
    mesh: &FoamMesh,
    p: &Particles,
    owned: usize,
    model: VoidFractionModel,
    per: &Periodicity,
    satellites: &[Vec3],
    out: &mut Vec<f64>,
) {
    out.clear();
    out.resize(mesh.n_cells(), 0.0);
    let vol = |i: usize| 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3);
    match model {
        VoidFractionModel::Centre => {
            for i in 0..owned {
                out[p.cell[i]] += vol(i);
            }
        }
        VoidFractionModel::Divided => {
            // The satellites' cells are found in parallel (the walks are
            // the cost); the volumes are summed in particle order, so the
            // sums do not depend on the number of threads.
            let ns = satellites.len();
            if ns == 0 {
                return;
            }
            let mut cells = vec![0u32; owned * ns];
            cells.par_chunks_mut(ns).with_min_len(256).enumerate().for_each(|(i, cs)| {
                for (c, s) in cs.iter_mut().zip(satellites) {
                    let mut x = p.pos[i] + s * p.radius[i];
                    per.wrap(&mut x);
                    // A satellite beyond a wall stays with the centre's cell, so
                    // the particle's whole volume is always in the field.
                    *c = match mesh.walk(p.cell[i], &x) {
                        Location::Cell(c) => c as u32,
                        Location::Outside { .. } => p.cell[i] as u32,
                    };
                }
            });
            for (i, cs) in cells.chunks(ns).enumerate() {
                let w = vol(i) / ns as f64;
                for &c in cs {
                    out[c as usize] += w;
                }
            }
        }
    }
}

/// Smooth the solid volume by `sweeps` explicit diffusion sweeps of the
/// solids fraction phi = V_s / V_cell across internal faces: the exchange
/// through a face is lambda min(V_c, V_n) (phi_n - phi_c) with lambda = 1/7,
/// stable on hexahedra; volume moves from cell to cell, so the total is kept.
pub fn smooth_solid(mesh: &FoamMesh, solid: &mut [f64], sweeps: usize) {
    const LAMBDA: f64 = 1.0 / 7.0;
    let vol = &mesh.cell_volumes;
    let mut flux = vec![0.0; mesh.n_internal_faces()];
    for _ in 0..sweeps {
        for (f, fl) in flux.iter_mut().enumerate() {
            let (o, n) = (mesh.owner[f], mesh.neighbour[f]);
            *fl = LAMBDA * vol[o].min(vol[n]) * (solid[n] / vol[n] - solid[o] / vol[o]);
        }
        for (f, &fl) in flux.iter().enumerate() {
            solid[mesh.owner[f]] += fl;
            solid[mesh.neighbour[f]] -= fl;
        }
    }
}

/// Void fraction alpha = 1 - V_s / V_cell, bounded below by `alpha_min`.
///
/// Volume that does not fit under the bound is not dropped (as CFDEM does)
/// but passed to the face neighbours with room, in proportion to their room,
/// for up to `MAX_SWEEPS` sweeps; what is still left after that (a packed
/// region with no room around it) is reported as clipped. `solid` is changed
/// to the redistributed volumes.
pub fn void_fraction(mesh: &FoamMesh, solid: &mut [f64], alpha_min: f64, alpha: &mut [f64]) -> VolumeBalance {
    const MAX_SWEEPS: usize = 20;
    let n = mesh.n_cells();
    let cap = |c: usize| (1.0 - alpha_min) * mesh.cell_volumes[c];
    let particles: f64 = solid.iter().sum();
    for _ in 0..MAX_SWEEPS {
        let mut moved = false;
        for c in 0..n {
            let excess = solid[c] - cap(c);
            if excess <= 0.0 {
                continue;
            }
            // Room in the face neighbours.
            let mut room = 0.0;
            for &f in mesh.cell_faces(c) {
                if f < mesh.n_internal_faces() {
                    let o = if mesh.owner[f] == c { mesh.neighbour[f] } else { mesh.owner[f] };
                    room += (cap(o) - solid[o]).max(0.0);
                }
            }
            if room <= 0.0 {
                continue;
            }
            let give = excess.min(room);
            for &f in mesh.cell_faces(c) {
                if f < mesh.n_internal_faces() {
                    let o = if mesh.owner[f] == c { mesh.neighbour[f] } else { mesh.owner[f] };
                    let r = (cap(o) - solid[o]).max(0.0);
                    solid[o] += give * (r / room);
                }
            }
            solid[c] -= give;
            moved = true;
        }
        if !moved {
            break;
        }
    }
    let mut bal = VolumeBalance { particles, ..Default::default() };
    for c in 0..n {
        let vc = mesh.cell_volumes[c];
        let a = 1.0 - solid[c] / vc;
        if a < alpha_min {
            alpha[c] = alpha_min;
            bal.clipped += (alpha_min - a) * vc;
        } else {
            alpha[c] = a;
        }
        bal.field += (1.0 - alpha[c]) * vc;
    }
    bal
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volume_above_the_bound_moves_to_neighbours_and_is_conserved() {
        // 3 x 1 x 1 cells of 1 m^3; 0.9 m^3 of solid in the middle one, bound
        // alpha >= 0.5: 0.4 m^3 must go to the two neighbours, 0.2 each.
        let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(3.0, 1.0, 1.0), [3, 1, 1], ["wall"; 6]);
        let mut solid = vec![0.0, 0.9, 0.0];
        let mut alpha = vec![0.0; 3];
        let bal = void_fraction(&mesh, &mut solid, 0.5, &mut alpha);
        assert_eq!(bal.clipped, 0.0);
        assert!((bal.field - 0.9).abs() < 1e-15);
        assert!((alpha[1] - 0.5).abs() < 1e-15 && (alpha[0] - 0.8).abs() < 1e-15 && (alpha[2] - 0.8).abs() < 1e-15, "{alpha:?}");
        // No room anywhere: the rest is reported, not dropped.
        let mut solid = vec![0.6, 0.9, 0.6];
        let bal = void_fraction(&mesh, &mut solid, 0.5, &mut alpha);
        assert!((bal.clipped - 0.6).abs() < 1e-12 && (bal.field + bal.clipped - 2.1).abs() < 1e-12, "{bal:?}");
    }

    #[test]
    fn satellites_have_zero_mean_and_the_sphere_inertia_roughly() {
        let s = satellite_points();
        assert_eq!(s.len(), 28);
        let mean: Vec3 = s.iter().sum::<Vec3>() / 28.0;
        assert!(mean.norm() < 1e-15);
        // Mean r^2 of a uniform unit ball is 3/5; two shells approximate it to 5 %.
        let r2 = s.iter().map(|p| p.norm_squared()).sum::<f64>() / 28.0;
        assert!((r2 / 0.6 - 1.0).abs() < 0.05, "{r2}");
    }

    #[test]
    fn divided_volume_is_conserved_across_cells_and_walls() {
        let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(4e-3, 2e-3, 1.2e-3), [4, 2, 1], ["patch", "patch", "wall", "wall", "empty", "empty"]);
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(4e-3, 2e-3, 1.2e-3), axes: [false, false, true] };
        let mut p = Particles::default();
        // On a cell corner, against a wall, and across the periodic plane.
        for (k, x) in [Vec3::new(1e-3, 1e-3, 6e-4), Vec3::new(2.5e-3, 2.1e-4, 6e-4), Vec3::new(3.5e-3, 1e-3, 1e-5)].iter().enumerate() {
            let c = match mesh.locate(x, 0) { Location::Cell(c) => c, _ => unreachable!() };
            p.push(k as u64, *x, Vec3::zeros(), 2e-4, 1.0, c);
        }
        let mut solid = Vec::new();
        solid_volume(&mesh, &p, p.len(), VoidFractionModel::Divided, &per, &satellite_points(), &mut solid);
        let mut alpha = vec![0.0; mesh.n_cells()];
        let bal = void_fraction(&mesh, &mut solid, 0.01, &mut alpha);
        let v = p.total_volume();
        assert!((bal.field - v).abs() < 1e-12 * v, "{bal:?} vs {v}");
        assert_eq!(bal.clipped, 0.0);
        // The corner particle is shared by four cells.
        assert!(solid.iter().filter(|&&s| s > 0.0).count() >= 4);
        assert!(alpha.iter().all(|&a| a > 0.0 && a <= 1.0));
    }
}
