//! The paper's ice with constant cohesion (physics.md sections 3, 6), the
//! scene of cohesion.rs, periodic.rs, settling_bed.rs and step_guards.rs:
//! r = 200 um, rho = 916 kg/m^3, E = 0.1 MPa, nu = 0.36, gamma_ice = 0.541
//! J/m^2; walls of glass, the library's default.

use super::{Material, cohesion_force, walled_in_x_and_y};
use rust_dem::Vec3;
use rust_dem::geometry::mesh::FoamMesh;

/// Radius [m].
pub const R: f64 = 2e-4;
/// Density [kg/m^3].
pub const RHO: f64 = 916.0;
/// Young's modulus [Pa].
pub const E: f64 = 1e5;
/// Poisson's ratio.
pub const NU: f64 = 0.36;
/// Surface energy gamma_ice [J/m^2].
pub const GAMMA: f64 = 0.541;

/// The ice as a [`Material`].
pub const ICE: Material = Material { radius: R, density: RHO, youngs_modulus: E, poissons_ratio: NU };

/// Cohesion force of the ice, F_C = 1.5 pi gamma R_c [N], for the cohesion
/// radius `r_c` [m].
pub fn f_c(r_c: f64) -> f64 {
    cohesion_force(GAMMA, r_c)
}

/// demProperties text of the ice with constant cohesion. `extra_contact` goes
/// into the contact dictionary, `tail` after it (timeStep, periodic, threads).
pub fn dict(restitution: f64, friction: f64, extra_contact: &str, tail: &str) -> String {
    format!(
        "particles {{ diameter {d:e}; density {RHO}; youngsModulus {E:e}; poissonsRatio {NU}; }}
         contact {{ restitution {restitution}; friction {friction}; cohesionModel constant;
                    cohesionEnergy {GAMMA}; overlapWarning 5; {extra_contact} }}
         output {{ vtk false; }}
         coupling {{ forces (); }}
         {tail}",
        d = 2.0 * R
    )
}

/// The settling box of settling_bed.rs (tests 4, 5 and 7), also the box of
/// step_guards.rs (test 8): 3.2 mm wide (walls), 12 mm high (walls),
/// periodic through the 1.2 mm thickness (z) where the scene says so.
pub const BOX: [f64; 3] = [3.2e-3, 12e-3, 1.2e-3];

/// The mesh of [`BOX`], 4 x 12 x 1 cells.
pub fn settling_mesh() -> FoamMesh {
    walled_in_x_and_y(Vec3::new(BOX[0], BOX[1], BOX[2]), [4, 12, 1])
}
