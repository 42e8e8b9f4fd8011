//! The fluid a particle sees: its cell's state, with the velocity
//! interpolated from a least-squares gradient when switched on.

use super::FluidAtParticle;
use crate::Vec3;
use crate::geometry::mesh::FoamMesh;

/// The fluid seen by a particle at offset `dx` from its cell centre: the
/// cell's state with u interpolated from its gradient when switched on.
#[inline]
pub fn at_particle(cell: &FluidAtParticle, dx: &Vec3, interpolate: bool) -> FluidAtParticle {
    let mut f = *cell;
    if interpolate {
        f.u += cell.grad_u * dx;
    }
    f
}

/// Least-squares gradient of the fluid velocity in every cell from its
/// face neighbours (weights 1/|d|^2): exact for a linear field. A
/// direction without neighbours (through a one-cell slab) gets no gradient.
pub fn velocity_gradients(m: &FoamMesh, fluid: &mut [FluidAtParticle]) {
    let grads: Vec<nalgebra::Matrix3<f64>> = (0..m.n_cells())
        .map(|c| {
            let mut g = nalgebra::Matrix3::<f64>::zeros();
            let mut b = nalgebra::Matrix3::<f64>::zeros();
            for &f in m.cell_faces(c) {
                if f >= m.n_internal_faces() {
                    continue;
                }
                let o = if m.owner[f] == c { m.neighbour[f] } else { m.owner[f] };
                let d = m.cell_centres[o] - m.cell_centres[c];
                let w = 1.0 / d.norm_squared();
                g += d * d.transpose() * w;
                b += d * (fluid[o].u - fluid[c].u).transpose() * w;
            }
            // Regularise the directions without neighbours.
            let reg = 1e-12 * g.trace().max(1e-300);
            match (g + nalgebra::Matrix3::identity() * reg).try_inverse() {
                Some(inv) => (inv * b).transpose(),
                None => nalgebra::Matrix3::zeros(),
            }
        })
        .collect();
    for (f, gu) in fluid.iter_mut().zip(grads) {
        f.grad_u = gu;
    }
}
