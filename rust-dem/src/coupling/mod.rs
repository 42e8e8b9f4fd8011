//! Coupling fields returned to the fluid (physics.md section 5): the void
//! fraction alpha ([`void_fraction`]), and the implicit momentum coefficient
//! Ksl, the averaged particle velocity Us and the explicit force per cell
//! ([`exchange`]).

pub mod exchange;
pub mod self_induced;
pub mod void_fraction;

pub use exchange::{Exchange, ExchangeSums};
pub use void_fraction::VolumeBalance;

use crate::Vec3;
use crate::config::CouplingProps;
use crate::geometry::Geometry;
use crate::particles::Particles;

/// The coupling state of a world: the exchange sums of the current CFD
/// step and the void fraction of the last one.
#[derive(Debug, Clone, Default)]
pub struct CouplingFields {
    /// Exchange sums over the sub-steps of the current CFD step.
    pub sums: ExchangeSums,
    /// Solid volume per cell [m^3] (scratch of the mapping).
    pub solid: Vec<f64>,
    /// Void fraction per cell [-].
    pub alpha: Vec<f64>,
    /// Satellite points on the unit sphere (divided void fraction).
    pub satellites: Vec<Vec3>,
}

impl CouplingFields {
    /// Fields for `n` cells with no particles.
    pub fn new(n: usize) -> CouplingFields {
        let mut sums = ExchangeSums::default();
        sums.reset(n);
        CouplingFields { sums, solid: Vec::new(), alpha: vec![1.0; n], satellites: void_fraction::satellite_points() }
    }

    /// Map the volume of the first `owned` particles to the void fraction,
    /// summed over the ranks of `comm` when the DEM is decomposed; returns
    /// what was done with the volume.
    pub fn map_volume(&mut self, geo: &Geometry, p: &Particles, owned: usize, props: &CouplingProps, comm: Option<&crate::parallel::Comm>) -> VolumeBalance {
        void_fraction::solid_volume(&geo.mesh, p, owned, props.void_fraction, &geo.per, &self.satellites, &mut self.solid);
        if let Some(c) = comm {
            // A decomposed DEM: each rank mapped its own particles, which
            // may reach cells of other processors; the field is their sum.
            c.sum(&mut self.solid);
        }
        void_fraction::smooth_solid(&geo.mesh, &mut self.solid, props.smoothing);
        void_fraction::void_fraction(&geo.mesh, &mut self.solid, props.alpha_min, &mut self.alpha)
    }
}
