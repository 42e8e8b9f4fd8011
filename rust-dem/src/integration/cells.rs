//! Cell location: which cell of the fluid mesh holds each particle centre,
//! and removal of the particles that left the mesh.

use super::PAR_MIN;
use crate::broad_phase::NeighbourList;
use crate::geometry::Geometry;
use crate::geometry::mesh::Location;
use crate::particles::Particles;
use rayon::prelude::*;

/// Follow the particles into their new cells by walking from their last
/// one; one outside the mesh keeps its last cell until [`locate`] removes
/// it at the end of the step (removal changes the indices, which would
/// force a list rebuild).
pub fn update(p: &mut Particles, geo: &Geometry) {
    p.pos.par_iter().zip(p.cell.par_iter_mut()).with_min_len(PAR_MIN).for_each(|(x, c)| {
        if let Location::Cell(nc) = geo.mesh.walk(*c, x) {
            *c = nc;
        }
    });
}

/// Particles removed by [`locate`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Removed {
    /// Through an outflow patch (outlet, or back out through an inlet).
    pub outflow: u64,
    /// Through anything else (reported: the step may be too large).
    pub lost: u64,
}

/// Find the particles' cells and remove those that left through an
/// outflow patch (or, with a warning, through anything else) at `time` [s].
pub fn locate(p: &mut Particles, list: &mut NeighbourList, geo: &Geometry, time: f64) -> Removed {
    let exits: Vec<(usize, usize)> = p
        .pos
        .par_iter()
        .zip(p.cell.par_iter_mut())
        .enumerate()
        .filter_map(|(i, (x, c))| match geo.mesh.locate(x, *c) {
            Location::Cell(nc) => {
                *c = nc;
                None
            }
            Location::Outside { face } => Some((i, face)),
        })
        .collect();
    let mut out = Removed::default();
    if exits.is_empty() {
        return out;
    }
    let mut remove = vec![false; p.len()];
    for &(i, face) in &exits {
        let patch = geo.mesh.patch_of_face(face);
        if patch.is_some_and(|k| geo.outflow[k]) {
            out.outflow += 1;
        } else {
            let name = patch.map(|k| geo.mesh.patches[k].name.as_str()).unwrap_or("?");
            crate::diagnostics::messages::warning(&format!(
                "particle {} left the mesh through patch '{}' at t = {} s \
                 (x = {:?}); removed. The DEM step may be too large for its speed.",
                p.id[i],
                name,
                time,
                p.pos[i].as_slice()
            ));
            out.lost += 1;
        }
        remove[i] = true;
    }
    list.invalidate(p);
    p.retain(&remove);
    out
}
