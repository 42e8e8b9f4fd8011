//! rust-dem: a discrete element method (DEM) library for CFD-DEM coupling.
//!
//! The library is used in two ways:
//! * from the OpenFOAM solver `demPimpleFoam` through the C ABI in [`ffi`]
//!   (header `include/rust_dem.h`), which hands over the mesh once and the fluid
//!   fields every CFD step, and gets back the void fraction and the momentum
//!   exchange fields;
//! * from Rust and the `rust-dem` command line (`rust-dem check CASE`).
//!
//! The stages of one DEM step each live in their own module: [`insertion`],
//! [`integration`], [`broad_phase`], [`narrow_phase`], [`contact`] (one file
//! per sub-model), [`fluid_forces`], [`forces`] (the force pass that puts
//! narrow phase, contact laws and fluid forces together), [`coupling`]
//! (void fraction and exchange sums), [`diagnostics`]; [`world`] holds the
//! state and only puts the stages in order (docs/architecture.md).
//!
//! Units are SI throughout: m, s, kg, N, Pa.

// Stages of a step, in the order the world calls them.
pub mod insertion;
pub mod integration;
pub mod broad_phase;
pub mod narrow_phase;
pub mod contact;
pub mod fluid_forces;
pub mod forces;
pub mod coupling;
pub mod diagnostics;

// State and what it lives in.
pub mod geometry;
pub mod particles;
pub mod world;
pub mod parallel;

// Settings, files, the plug monitor, the C ABI.
pub mod config;
pub mod coupled_run;
pub mod error;
pub mod ffi;
pub mod fp_env;
pub mod io;
pub mod monitor;
pub mod rng;

/// Three-component vector of `f64` used for every position, velocity and force.
pub type Vec3 = nalgebra::Vector3<f64>;

pub use error::DemError;
pub use world::World;
