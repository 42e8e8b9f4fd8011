//! Narrow phase: which candidates of the broad phase touch, and the
//! immutable [`ContactGeometry`](crate::contact::ContactGeometry) of each
//! contact (normal, overlap, relative velocities, effective radius and
//! mass), computed once per contact and step: between particles
//! ([`pair`]) and with the wall triangles ([`wall`]), where one physical
//! contact over several triangles counts once and keeps its history.

pub mod pair;
pub mod wall;

use crate::Vec3;

/// Read-only views of the particle state the narrow phase needs.
#[derive(Clone, Copy)]
pub struct Kinematics<'a> {
    /// Centres [m].
    pub pos: &'a [Vec3],
    /// Velocities [m/s].
    pub vel: &'a [Vec3],
    /// Angular velocities [rad/s].
    pub omega: &'a [Vec3],
    /// Radii [m].
    pub radius: &'a [f64],
    /// Masses [kg].
    pub mass: &'a [f64],
}
