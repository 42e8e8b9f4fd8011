//! Integration: velocity Verlet ([`verlet`]: the kicks and the drift, with
//! the checks a drift needs) and cell location ([`cells`]: which cell of the
//! fluid mesh each particle is in, removal at outlets).

pub mod cells;
pub mod verlet;

/// Smallest number of particles per parallel task in the cheap per-particle
/// loops (so that task overhead stays negligible).
pub(crate) const PAR_MIN: usize = 4096;
