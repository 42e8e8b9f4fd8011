//! What the particles move in: the fluid mesh ([`mesh`], read from a case
//! by [`polymesh`]), the wall triangles ([`walls`]) and, with the periodic
//! box of the broad phase, the world's [`Geometry`].

pub mod mesh;
pub mod polymesh;
pub mod walls;

pub use mesh::{FoamMesh, Location, Patch};
pub use walls::{Triangle, Walls};

use crate::broad_phase::Periodicity;

/// Mesh-derived state of a world, available once the mesh is set.
pub struct Geometry {
    /// The fluid mesh.
    pub mesh: FoamMesh,
    /// Wall triangles (wall patches and STL files).
    pub walls: Walls,
    /// Periodic box.
    pub per: Periodicity,
    /// Patch index -> particles leave through it (outlet or inlet patch).
    pub outflow: Vec<bool>,
}
