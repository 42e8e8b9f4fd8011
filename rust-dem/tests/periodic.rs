//! The periodic boundary: a colliding pair straddling the periodic plane
//! moves exactly as the same pair in the middle of the box (test 3; the
//! numbering is that of cohesion.rs, settling_bed.rs and step_guards.rs).
//!
//! Material: the paper's ice with constant cohesion (common/ice.rs).
//!
//! Run with `cargo test --release --test periodic -- --nocapture` to see the
//! measured values.

mod common;

use common::ice::{R, dict};
use common::{idx, walled_in_x_and_y, world};
use rust_dem::{Vec3, World};

// ------------------------------------------------------------------ test 3

/// Test 3: a colliding pair straddling the periodic z plane behaves exactly
/// like the same pair in the middle of the box.
///
/// Box 4 x 4 x 1.2 mm, walls in x and y (never reached), periodic in z.
/// Pair A: z = 0.05 mm moving -z and z = 0.83 mm moving +z: across the plane
/// z = 0 their centres are 0.42 mm apart and approach at 3 m/s (above
/// v_crit, so they rebound, and meet again through the periodic image),
/// with an offset of 0.1 mm in x and 0.02 mm in y (oblique: friction and
/// rolling act) and a spin on one of them. Pair B is pair A shifted by
/// +0.6 mm in z. The periodic system is invariant under the shift, so the
/// velocities, spins and minimum-image separations of B equal those of A up
/// to round-off of the positions (ulp of 1e-3 m ~ 2e-19 m, i.e. 1e-15 of
/// the radius): tolerance 1e-12 relative to the speed scale 1.5 m/s
/// (velocities, spins times r) and to the radius (separation), over 2 ms
/// (~95 steps: the collision, overlap up to 83 % of r, and the oblique
/// separation). Measured: velocities 1.3e-14, spins 7e-16; the separation
/// difference grows linearly from the velocity round-off to 3.5e-13 r.
#[test]
fn pair_across_the_periodic_plane_matches_the_pair_in_the_middle() {
    let lz = 1.2e-3;
    let text = dict(0.8, 0.1, "rollingFriction 0.001;", "timeStep { rayleighFraction 0.2; } periodic (z); threads 1;");
    let mesh = || walled_in_x_and_y(Vec3::new(4e-3, 4e-3, lz), [4, 4, 1]);
    let run = |shift: f64| -> (World, [u64; 2]) {
        let mut w = world(&text, Vec3::zeros(), mesh());
        let a = w.add_particle(Vec3::new(2.0e-3, 2.0e-3, 0.05e-3 + shift), Vec3::new(0.0, 0.0, -1.5)).unwrap();
        let b = w.add_particle(Vec3::new(2.1e-3, 2.02e-3, 0.83e-3 + shift), Vec3::new(0.0, 0.0, 1.5)).unwrap();
        let i = idx(&w, a);
        w.particles.omega[i] = Vec3::new(0.0, 2000.0, 500.0);
        (w, [a, b])
    };
    let (mut wa, ida) = run(0.0);
    let (mut wb, idb) = run(0.6e-3);
    let per = |d: Vec3| Vec3::new(d.x, d.y, d.z - lz * (d.z / lz).round());
    let (mut min_dist, mut crossed) = (f64::MAX, false);
    let mut worst = [0.0f64; 3];
    for _ in 0..40 {
        wa.evolve(0.05e-3).unwrap();
        wb.evolve(0.05e-3).unwrap();
        let (pa, pb) = (&wa.particles, &wb.particles);
        let (a0, a1) = (idx(&wa, ida[0]), idx(&wa, ida[1]));
        let (b0, b1) = (idx(&wb, idb[0]), idx(&wb, idb[1]));
        let da = per(pa.pos[a1] - pa.pos[a0]);
        let db = per(pb.pos[b1] - pb.pos[b0]);
        min_dist = min_dist.min(da.norm());
        crossed |= pa.pos[a0].z > 0.5 * lz;
        worst[0] = worst[0].max((da - db).norm() / R);
        for (x, y) in [(a0, b0), (a1, b1)] {
            worst[1] = worst[1].max((pa.vel[x] - pb.vel[y]).norm() / 1.5);
            worst[2] = worst[2].max((pa.omega[x] - pb.omega[y]).norm() * R / 1.5);
        }
    }
    println!(
        "test 3: closest approach {:.3} r; largest differences: separation {:.1e} r, velocity {:.1e}, spin {:.1e} (relative)",
        min_dist / R,
        worst[0],
        worst[1],
        worst[2]
    );
    assert!(min_dist < 2.0 * R, "the pair never collided");
    assert!(crossed, "particle did not cross the periodic plane");
    assert!(worst.iter().all(|&d| d < 1e-12), "{worst:?}");
}

