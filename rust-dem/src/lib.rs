//! rust-dem: a discrete element method (DEM) library for CFD-DEM coupling.
//!
//! The library is used in two ways:
//! * from the OpenFOAM solver `demPimpleFoam` through the C ABI in [`ffi`]
//!   (header `include/rust_dem.h`), which hands over the mesh once and the fluid
//!   fields every CFD step, and gets back the void fraction and the momentum
//!   exchange fields;
//! * from Rust and the `rust-dem` command line (`rust-dem check CASE`).
//!
//! The stages of one DEM step each live in their own module (style: broad
//! phase, narrow phase, contact forces, fluid forces, integrator); [`world`]
//! only puts them in order.
//!
//! Units are SI throughout: m, s, kg, N, Pa.

pub mod cloud;
pub mod config;
pub mod contact;
pub mod coupling;
pub mod error;
pub mod ffi;
pub mod fluid;
pub mod guards;
pub mod forces;
pub mod injection;
pub mod io;
pub mod mesh;
pub mod monitor;
pub mod neighbour;
pub mod particles;
pub mod polymesh;
pub mod rng;
pub mod walls;
pub mod world;

/// Three-component vector of `f64` used for every position, velocity and force.
pub type Vec3 = nalgebra::Vector3<f64>;

pub use error::DemError;
pub use world::World;
