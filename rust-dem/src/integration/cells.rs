//! Cell location: which cell of the fluid mesh holds each particle centre,
//! and removal of the particles that left the mesh.

use super::PAR_MIN;
use crate::broad_phase::NeighbourList;
use crate::geometry::Geometry;
use crate::geometry::mesh::Location;
use crate::particles::Particles;
use rayon::prelude::*;

/// Where a particle was when its cell was last found, and how far it may
/// move from there and stay in that cell (see [`update`]).
#[derive(Debug, Clone, Copy)]
pub struct CellMargin {
    /// The cell found.
    pub cell: usize,
    /// The particle's centre then [m].
    pub origin: crate::Vec3,
    /// Its distance to the nearest face plane of the cell then [m].
    pub margin: f64,
}

const UNKNOWN: CellMargin = CellMargin { cell: usize::MAX, origin: crate::Vec3::new(0.0, 0.0, 0.0), margin: 0.0 };

/// Follow the particles into their new cells by walking from their last
/// one; one outside the mesh keeps its last cell until [`locate`] removes
/// it at the end of the step (removal changes the indices, which would
/// force a list rebuild). A particle closer to where its cell was last
/// found than that point's distance to the cell's nearest face plane is
/// still in that cell (the cells are convex): it is not walked. `margins`
/// (one per index, kept by the caller) may be stale after particles were
/// added, removed or reordered: an entry counts only when its cell is the
/// particle's, and any point inside the ball it describes lies in that cell,
/// so a stale entry can only cost a walk. The cells found are those of the
/// walk, always.
pub fn update(p: &mut Particles, geo: &Geometry, margins: &mut Vec<CellMargin>) {
    margins.resize(p.len(), UNKNOWN);
    p.pos.par_iter().zip(p.cell.par_iter_mut()).zip(margins.par_iter_mut()).with_min_len(PAR_MIN).for_each(|((x, c), m)| {
        if m.cell == *c && (x - m.origin).norm_squared() < m.margin * m.margin {
            return;
        }
        match geo.mesh.walk_with_margin(*c, x) {
            (Location::Cell(nc), margin) => {
                *c = nc;
                *m = CellMargin { cell: nc, origin: *x, margin };
            }
            _ => *m = UNKNOWN,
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
/// Only the first `owned` particles may be removed (the rest are the
/// ghosts of a decomposed run, which their owners remove).
pub fn locate(p: &mut Particles, list: &mut NeighbourList, geo: &Geometry, time: f64, owned: usize) -> Removed {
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
            Location::Outside { face } if i < owned => Some((i, face)),
            Location::Outside { .. } => None,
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
