//! Broad phase: which particles may touch. A cell list ([`cell_list`])
//! over the domain, periodic where the domain is ([`periodic`]), gives the
//! candidate pairs; the Verlet list ([`verlet`]) keeps every pair within
//! the contact distance plus a skin, with the contact histories, until some
//! particle has moved half the skin; each build sorts the particles
//! spatially first ([`spatial_sort`]).

pub mod cell_list;
pub mod periodic;
pub mod spatial_sort;
pub mod verlet;

pub use cell_list::CellList;
pub use periodic::Periodicity;
pub use spatial_sort::spatial_order;
pub use verlet::{ContactKey, HashMap, NeighbourList, WALL, WallSlot};
