//! Momentum exchange: the drag and explicit forces the particles felt,
//! summed per cell over the sub-steps of a CFD step and returned to the
//! fluid as Ksl, Us and the explicit force per volume.

use crate::Vec3;
use crate::error::{DemError, Result};
use crate::fluid_forces::FluidAtParticle;
use crate::geometry::mesh::FoamMesh;
use crate::particles::Particles;

#[derive(Debug, Clone, Default)]
pub struct ExchangeSums {
    /// Sum over sub-steps and particles of beta [kg/s].
    pub beta: Vec<f64>,
    /// Sum of beta v [kg m/s^2].
    pub beta_v: Vec<Vec3>,
    /// Sum of explicit forces on particles [N].
    pub explicit: Vec<Vec3>,
    /// Number of sub-steps summed.
    pub n_sub: usize,
}

impl ExchangeSums {
    /// Zeroed sums for `n` cells.
    pub fn reset(&mut self, n: usize) {
        self.beta.clear();
        self.beta.resize(n, 0.0);
        self.beta_v.clear();
        self.beta_v.resize(n, Vec3::zeros());
        self.explicit.clear();
        self.explicit.resize(n, Vec3::zeros());
        self.n_sub = 0;
    }
}

/// Add what the particles gave the fluid at the last force evaluation
/// (`exchange`: per particle beta [kg/s] and the explicit part [N]; their
/// velocities and cells are the current ones) to the cell sums.
///
/// With the self-induced velocity correction on (`wake`), the particle felt
/// beta (U - R - v): its velocity enters Us as v + R (its own wake R,
/// coupling::self_induced), so that the fluid loses that same drag. Only the
/// first `owned` particles give (the rest are a decomposed run's ghosts).
pub fn accumulate(sums: &mut ExchangeSums, p: &Particles, exchange: &[(f64, Vec3)], wake: bool, owned: usize) {
    debug_assert_eq!(exchange.len(), p.len());
    for (i, ((&c, v), &(beta, explicit))) in p.cell.iter().zip(&p.vel).zip(exchange).enumerate().take(owned) {
        sums.beta[c] += beta;
        let v = if wake { v + p.wake[i].r } else { *v };
        sums.beta_v[c] += v * beta;
        // The drag the particle felt, beta (u_p - v), differs from the
        // implicit part beta (U_cell - v) by beta (u_p - U_cell): that is
        // in the explicit part, so the fluid loses exactly what the
        // particle gains.
        sums.explicit[c] += explicit;
    }
    sums.n_sub += 1;
}

/// Fields returned to the fluid for one CFD step.
pub struct Exchange<'a> {
    /// Void fraction per cell [-].
    pub voidfraction: &'a mut [f64],
    /// Implicit momentum coefficient Ksl [kg/(m^3 s)].
    pub ksl: &'a mut [f64],
    /// Particle velocity average Us [m/s] (3 per cell).
    pub us: &'a mut [f64],
    /// Explicit force on the particles per volume [N/m^3] (3 per cell);
    /// the fluid receives minus this.
    pub f_explicit: &'a mut [f64],
}

/// Write the coupling fields of the last step (the sums averaged over its
/// sub-steps, and the void fraction `alpha`) into `out`.
pub fn write_fields(mesh: &FoamMesh, sums: &ExchangeSums, alpha: &[f64], out: Exchange<'_>) -> Result<()> {
    let n = mesh.n_cells();
    if out.voidfraction.len() != n || out.ksl.len() != n || out.us.len() != 3 * n || out.f_explicit.len() != 3 * n {
        return Err(DemError::Input(format!("exchange arrays must hold {n} scalars / {n} vectors")));
    }
    let ns = sums.n_sub.max(1) as f64;
    for c in 0..n {
        let vol = mesh.cell_volumes[c];
        out.voidfraction[c] = alpha[c];
        let beta = sums.beta[c];
        out.ksl[c] = beta / (ns * vol);
        // Us = sum(beta v) / sum(beta): the velocity that makes
        // Ksl (U - Us) the drag the particles felt. Zero where no particles.
        let us = if beta > 0.0 { sums.beta_v[c] / beta } else { Vec3::zeros() };
        let fe = sums.explicit[c] / (ns * vol);
        for k in 0..3 {
            out.us[3 * c + k] = us[k];
            out.f_explicit[3 * c + k] = fe[k];
        }
    }
    Ok(())
}

/// Sum over the particles of the drag they received in the last step,
/// averaged over its sub-steps [N]: what the fluid must lose.
pub fn drag_on_particles(fluid: &[FluidAtParticle], sums: &ExchangeSums) -> Vec3 {
    let ns = sums.n_sub.max(1) as f64;
    (0..fluid.len()).map(|c| (fluid[c].u * sums.beta[c] - sums.beta_v[c]) / ns).sum()
}
