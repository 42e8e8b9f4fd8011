//! Broad phase: which particles may touch. A cell list ([`cell_list`])
//! over the domain, periodic where the domain is ([`periodic`]), gives the
//! candidate pairs; the Verlet list ([`verlet`]) keeps every pair within
//! the contact distance plus a skin, with the contact histories, until some
//! particle has moved half its skin, which is longer for fast particles
//! ([`skin`]); each build sorts the particles spatially first
//! ([`spatial_sort`]).

pub mod cell_list;
pub mod periodic;
pub mod skin;
pub mod spatial_sort;
pub mod verlet;

pub use cell_list::CellList;
pub use periodic::Periodicity;
pub use skin::particle_skins;
pub use spatial_sort::spatial_order;
pub use verlet::{ContactKey, HashMap, NeighbourList, WALL, WallSlot};
