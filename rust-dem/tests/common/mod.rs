//! Helpers shared by the integration tests: the material's closed forms
//! (mass, effective moduli, Rayleigh time, Hertz overlaps), building a
//! `World` from a demProperties text, finding particles by id, the boxes the
//! scenes run in, and the symmetric uniform numbers of jittered set-ups.
//!
//! Each test file does `mod common;` and uses only part of this, hence the
//! `dead_code` allowance. The formulas keep the operation order the tests
//! were measured with, so that every number stays the same to the bit.

#![allow(dead_code)]

pub mod ice;

use rust_dem::config::Settings;
use rust_dem::geometry::mesh::FoamMesh;
use rust_dem::rng::SplitMix64;
use rust_dem::{Vec3, World};
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------- material

/// Young's modulus of glass, the library's default wall material [Pa] (config.rs).
pub const E_GLASS: f64 = 6.3e10;
/// Poisson's ratio of glass, the library's default wall material.
pub const NU_GLASS: f64 = 0.23;

/// A spherical particle's size and elastic material.
#[derive(Debug, Clone, Copy)]
pub struct Material {
    /// Radius r [m].
    pub radius: f64,
    /// Density rho [kg/m^3].
    pub density: f64,
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio nu.
    pub poissons_ratio: f64,
}

impl Material {
    /// Mass rho 4/3 pi r^3 [kg].
    pub fn mass(&self) -> f64 {
        let r = self.radius;
        self.density * 4.0 / 3.0 * PI * r * r * r
    }

    /// E* of a contact of two such particles, E / (2 (1 - nu^2)) [Pa].
    pub fn e_star_pair(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus, self.poissons_ratio);
        e / (2.0 * (1.0 - nu * nu))
    }

    /// E* of the particle on the glass wall,
    /// 1 / ((1 - nu^2) / E + (1 - nu_w^2) / E_w) [Pa].
    pub fn e_star_glass(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus, self.poissons_ratio);
        1.0 / ((1.0 - nu * nu) / e + (1.0 - NU_GLASS * NU_GLASS) / E_GLASS)
    }

    /// Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766), G = E /
    /// (2 (1 + nu)) [s] (physics.md section 4).
    pub fn rayleigh_time(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus, self.poissons_ratio);
        let g = e / (2.0 * (1.0 + nu));
        PI * self.radius * (self.density / g).sqrt() / (0.1631 * nu + 0.8766)
    }
}

/// Largest overlap of an undamped Hertz impact at speed v:
/// (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) [m] (Johnson, Contact Mechanics, 11.23).
pub fn hertz_max_overlap(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4)
}

/// Overlap of a Hertz contact pressed by `force` [N]: (3 F / (4 E* sqrt(R*)))^(2/3) [m].
pub fn hertz_static_overlap(force: f64, r_eff: f64, e_star: f64) -> f64 {
    (3.0 * force / (4.0 * e_star * r_eff.sqrt())).powf(2.0 / 3.0)
}

/// Constant cohesion force F_C = 1.5 pi gamma R_c [N] (physics.md section 3),
/// for the surface energy `gamma` [J/m^2] and the cohesion radius `r_c` [m].
pub fn cohesion_force(gamma: f64, r_c: f64) -> f64 {
    1.5 * PI * gamma * r_c
}

/// Overlap where Hertz balances the cohesion: 4/3 E* sqrt(R*) delta^(3/2) = F_C [m].
pub fn cohesive_overlap(e_star: f64, r_eff: f64, f_c: f64) -> f64 {
    (f_c / (4.0 / 3.0 * e_star * r_eff.sqrt())).powf(2.0 / 3.0)
}

// ------------------------------------------------------------------ worlds

/// A world read from the demProperties `text` with `gravity` [m/s^2] and
/// `mesh`, its case directory `case` (where wall STL files are looked up).
pub fn world_in(text: &str, gravity: Vec3, mesh: FoamMesh, case: &Path) -> World {
    let s = Settings::parse(text, "test/demProperties").unwrap();
    let mut w = World::new(s, gravity, case).unwrap();
    w.set_mesh(mesh).unwrap();
    w
}

/// [`world_in`] with the case directory /tmp.
pub fn world(text: &str, gravity: Vec3, mesh: FoamMesh) -> World {
    world_in(text, gravity, mesh, Path::new("/tmp"))
}

/// Index of particle `id`, if it is still there (the order changes at
/// neighbour-list rebuilds).
pub fn find(w: &World, id: u64) -> Option<usize> {
    w.particles.id.iter().position(|&k| k == id)
}

/// Index of particle `id`, which must still be there.
pub fn idx(w: &World, id: u64) -> usize {
    find(w, id).expect("particle present")
}

/// Every position, velocity and spin is finite.
pub fn all_finite(w: &World) -> bool {
    let p = &w.particles;
    p.pos.iter().chain(&p.vel).chain(&p.omega).all(|v| v.iter().all(|x| x.is_finite()))
}

// ------------------------------------------------------------------- boxes

/// A cube of side 2 `half` [m] centred at 0, n x n x n cells, walls where
/// `kinds` says (xmin, xmax, ymin, ymax, zmin, zmax).
pub fn cube(half: f64, n: usize, kinds: [&str; 6]) -> FoamMesh {
    FoamMesh::block(Vec3::repeat(-half), Vec3::repeat(half), [n, n, n], kinds)
}

/// A cube of side 2 `half` [m] centred at 0 without walls (all patches
/// `empty`), 4 x 4 x 4 cells, not periodic.
pub fn open_box(half: f64) -> FoamMesh {
    cube(half, 4, ["empty"; 6])
}

/// The box from 0 to `hi` [m] with `n` cells, walls in x and y, `empty` in z
/// (the scenes make z periodic).
pub fn walled_in_x_and_y(hi: Vec3, n: [usize; 3]) -> FoamMesh {
    FoamMesh::block(Vec3::zeros(), hi, n, ["wall", "wall", "wall", "wall", "empty", "empty"])
}

// ------------------------------------------------------------ random numbers

/// Uniform in [-1, 1): 2 u - 1 with u of the library's SplitMix64 (jittered
/// initial positions and velocities).
pub fn sym(rng: &mut SplitMix64) -> f64 {
    2.0 * rng.uniform() - 1.0
}
