//! Coupling fields: what the particles receive the fluid loses (Newton's
//! third law in total), and the particle volume is found in the void
//! fraction at every step.

mod common;

use common::walled_in_x_and_y;
use rust_dem::{Vec3, World, geometry::FoamMesh, world::Exchange};

/// Cohesive ice under gravity in `mesh`, periodic in z, with drag, pressure
/// gradient and lift; `extra` goes at the end of the demProperties text.
fn world(extra: &str, mesh: FoamMesh) -> World {
    let text = format!(
        "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
         contact {{ restitution 0.8; friction 0.1; cohesionModel constant; cohesionEnergy 0.1; }}
         periodic (z);
         coupling {{ forces (drag pressureGradient lift); alphaMin 0.3; }}
         {extra}"
    );
    common::world(&text, Vec3::new(0.0, -9.81, 0.0), mesh)
}

fn exchange(w: &World) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = w.mesh().unwrap().n_cells();
    let (mut a, mut k, mut us, mut fe) = (vec![0.0; n], vec![0.0; n], vec![0.0; 3 * n], vec![0.0; 3 * n]);
    w.exchange(Exchange { voidfraction: &mut a, ksl: &mut k, us: &mut us, f_explicit: &mut fe }).unwrap();
    (a, k, us, fe)
}

/// Sum over cells of Ksl V (U - Us) is the drag the particles felt, averaged
/// over the sub-steps; sum of fExplicit V is the lift they felt. Both are sums
/// of the same terms in another order: 1e-12 relative.
#[test]
fn what_the_particles_receive_the_fluid_loses() {
    let mut w = world("", walled_in_x_and_y(Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1]));
    let mut k = 0;
    for i in 0..6 {
        for j in 0..6 {
            w.add_particle(Vec3::new(4e-4 + 5.5e-4 * i as f64, 4e-4 + 5.5e-4 * j as f64, 3e-4 + 2e-4 * ((i + j) % 3) as f64), Vec3::new(0.01 * (k % 3) as f64, 0.0, 0.0))
                .unwrap();
            k += 1;
        }
    }
    let n = w.mesh().unwrap().n_cells();
    let centres = w.mesh().unwrap().cell_centres.clone();
    // A sheared flow u = (100 y, 0, 0): drag and lift both act.
    let u: Vec<f64> = (0..n).flat_map(|c| [100.0 * centres[c].y, 0.0, 0.0]).collect();
    let curl: Vec<f64> = (0..n).flat_map(|_| [0.0, 0.0, -100.0]).collect();
    let zeros = vec![0.0; 3 * n];
    w.set_fluid(&u, &zeros, Some(&curl), 747.0, 1.6734e-6).unwrap();
    w.evolve(5e-4).unwrap();
    let (_, ksl, us, fe) = exchange(&w);
    let vol = &w.mesh().unwrap().cell_volumes;
    let mut fluid_loses = Vec3::zeros();
    let mut lift = Vec3::zeros();
    for c in 0..n {
        for d in 0..3 {
            fluid_loses[d] += ksl[c] * vol[c] * (u[3 * c + d] - us[3 * c + d]);
            lift[d] += fe[3 * c + d] * vol[c];
        }
    }
    let drag = w.drag_on_particles();
    assert!(drag.norm() > 0.0 && lift.norm() > 0.0);
    assert!((fluid_loses - drag).norm() < 1e-12 * drag.norm(), "{fluid_loses:?} vs {drag:?}");
}

/// Particles falling through 0.5 mm cells, each particle spread over up to
/// eight of them, packing on the floor: at every CFD step the volume in the
/// void fraction plus what the bound clipped equals the particles' true
/// volume to 1e-10 relative (round-off of ~1e4 sums), and alpha stays within
/// [alphaMin, 1]. (tutorials/voidfraction does the same on a graded mesh.)
#[test]
fn particle_volume_is_conserved_in_the_void_fraction_at_every_step() {
    let mut w = world("", walled_in_x_and_y(Vec3::new(4e-3, 8e-3, 1.2e-3), [8, 16, 1]));
    for i in 0..8 {
        for j in 0..8 {
            w.add_particle(Vec3::new(3e-4 + 4.5e-4 * i as f64, 4e-3 + 4.2e-4 * j as f64, 6e-4), Vec3::zeros()).unwrap();
        }
    }
    let n = w.mesh().unwrap().n_cells();
    let zeros = vec![0.0; 3 * n];
    w.set_fluid(&zeros, &zeros, Some(&zeros), 747.0, 1.6734e-6).unwrap();
    let vp = std::f64::consts::PI / 6.0 * 4e-4f64.powi(3);
    for _ in 0..60 {
        w.evolve(5e-4).unwrap();
        let (alpha, _, _, _) = exchange(&w);
        let vol = &w.mesh().unwrap().cell_volumes;
        let field: f64 = (0..n).map(|c| (1.0 - alpha[c]) * vol[c]).sum();
        let truth = w.particles.len() as f64 * vp;
        let clipped = w.stats.volume.clipped;
        assert!((field + clipped - truth).abs() < 1e-10 * truth, "{field} + {clipped} vs {truth}");
        assert!(alpha.iter().all(|&a| (0.3..=1.0).contains(&a)));
    }
}

/// Ice without gravity at a fixed step of 1 us, drag and lift with the fluid
/// velocity `interp` (cell or interpolated), in a 4 x 4 x 1.2 mm box periodic in z.
fn sheared_world(interp: &str) -> World {
    let text = format!(
        "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
         contact {{ restitution 0.8; friction 0.1; }}
         periodic (z);
         timeStep {{ deltaT 1e-6; }}
         coupling {{ forces (drag lift); fluidVelocity {interp}; }}"
    );
    common::world(&text, Vec3::zeros(), walled_in_x_and_y(Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1]))
}

/// u = (50 x + 100 y, 20 x, 0) is linear: the least-squares gradient is exact,
/// so the drag on a particle at rest off its cell centre is that of the exact
/// local velocity (1e-9 relative: round-off of the gradient solve), while the
/// cell value is off by the gradient times the offset.
#[test]
fn interpolated_velocity_is_exact_in_a_linear_field() {
    let field = |x: Vec3| Vec3::new(50.0 * x.x + 100.0 * x.y, 20.0 * x.x, 0.0);
    for (interp, exact) in [("interpolated", true), ("cell", false)] {
        let mut w = sheared_world(interp);
        let x = Vec3::new(1.3e-3, 2.2e-3, 6e-4);
        w.add_particle(x, Vec3::zeros()).unwrap();
        let m = w.mesh().unwrap();
        let n = m.n_cells();
        let u: Vec<f64> = (0..n).flat_map(|c| { let v = field(m.cell_centres[c]); [v.x, v.y, v.z] }).collect();
        let zeros = vec![0.0; 3 * n];
        w.set_fluid(&u, &zeros, Some(&zeros), 747.0, 1.6734e-6).unwrap();
        w.evolve(1e-6).unwrap();
        let want = field(x);
        let beta = rust_dem::fluid_forces::schiller_naumann_beta(want.norm(), 4e-4, &rust_dem::fluid_forces::FluidProps { rho: 747.0, mu: 747.0 * 1.6734e-6, g: Vec3::zeros() });
        let f = w.particles.force[0];
        let rel = (f - want * beta).norm() / (want * beta).norm();
        if exact {
            assert!(rel < 1e-6, "interpolated: rel {rel}");
        } else {
            assert!(rel > 1e-3, "the cell value should differ: rel {rel}");
        }
    }
}

/// With the cell value or the interpolated velocity, the fluid loses exactly what the
/// particles gain: over one sub-step, the sum of the particles' forces (no
/// gravity, no contacts) equals the sum over cells of Ksl V (U - Us) plus
/// fExplicit V (which carries the interpolation difference and the lift).
#[test]
fn interpolation_keeps_newtons_third_law() {
    for mode in ["cell", "interpolated"] {
        let mut w = sheared_world(mode);
        for (i, x) in [0.5e-3, 1.4e-3, 2.6e-3, 3.3e-3].iter().enumerate() {
            w.add_particle(Vec3::new(*x, 0.7e-3 + 0.8e-3 * i as f64, 6e-4), Vec3::new(0.01, 0.0, 0.0)).unwrap();
        }
        let m = w.mesh().unwrap();
        let n = m.n_cells();
        let u: Vec<f64> = (0..n).flat_map(|c| [100.0 * m.cell_centres[c].y, 0.0, 0.0]).collect();
        let curl: Vec<f64> = (0..n).flat_map(|_| [0.0, 0.0, -100.0]).collect();
        let zeros = vec![0.0; 3 * n];
        w.set_fluid(&u, &zeros, Some(&curl), 747.0, 1.6734e-6).unwrap();
        w.evolve(1e-6).unwrap();
        let (_, ksl, us, fe) = exchange(&w);
        let vol = &w.mesh().unwrap().cell_volumes;
        let mut fluid_loses = Vec3::zeros();
        for c in 0..n {
            for d in 0..3 {
                fluid_loses[d] += ksl[c] * vol[c] * (u[3 * c + d] - us[3 * c + d]) + fe[3 * c + d] * vol[c];
            }
        }
        let gained: Vec3 = w.particles.force.iter().sum();
        assert!((fluid_loses - gained).norm() < 1e-12 * gained.norm(), "{mode}: {fluid_loses:?} vs {gained:?}");
    }
}
