//! Insertion: particles injected through a patch or a region at a set rate
//! without overlaps ([`injector`]), and the initial particles of a file
//! ([`particle_file`]).

pub mod injector;
pub mod particle_file;

pub use injector::{Injector, InjectorState};
