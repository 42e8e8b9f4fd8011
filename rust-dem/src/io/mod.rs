//! Files a run writes and reads: the restart state, the VTK particles and
//! the time series ([`state`]), and the OpenFOAM lagrangian cloud that
//! ParaView reads ([`cloud`]).

pub mod cloud;
pub mod dump;
pub mod state;

pub use state::{Figures, TimeSeries, read_state, write_state, write_vtk};
