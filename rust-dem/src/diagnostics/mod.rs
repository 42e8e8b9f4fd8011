//! Diagnostics: what a run tells its user and keeps count of, never what
//! it computes. Run-time guards of the step ([`guards`]), overlaps
//! ([`overlap`]), deposits ([`deposits`]), statistics ([`stats`]), the
//! once-printed warnings ([`warnings`]), stage timers ([`timers`]), and the
//! one way the library speaks ([`messages`]).

pub mod deposits;
pub mod guards;
pub mod messages;
pub mod overlap;
pub mod stats;
pub mod timers;
pub mod warnings;

pub use guards::{Fastest, Guards};
pub use stats::Stats;
pub use timers::StageTimers;
pub use warnings::Warnings;
