//! The neighbour list with per-particle skins (`neighbourList { adaptiveSkin
//! on; }`, rust-dem/src/broad_phase/skin.rs):
//! a few fast particles among slow ones no longer force a rebuild every few
//! steps, and no contact is ever missed.
//!
//! Scene: 400 of the paper's ice particles (r 200 um) at up to 0.05 m/s and
//! 6 at 2 m/s, no gravity, no friction, in a 6 x 6 x 1.2 mm box with walls in
//! x and y, periodic in z (the slab of the plugging scene). One DEM step per
//! `evolve`, so that the list can be checked at every step.

mod common;

use common::*;
use rust_dem::Vec3;
use rust_dem::World;
use rust_dem::rng::SplitMix64;

const R: f64 = 2e-4;
const SKIN: f64 = 2e-4;

fn scene(adaptive: bool) -> World {
    let text = format!(
        "particles {{ diameter {d:e}; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
         contact {{ restitution 0.5; friction 0.0; }}
         neighbourList {{ skin {SKIN:e}; adaptiveSkin {adaptive}; }}
         periodic (z);
         output {{ vtk off; }}
         coupling {{ forces (); }}
         threads 1;",
        d = 2.0 * R
    );
    let mesh = walled_in_x_and_y(Vec3::new(6e-3, 6e-3, 1.2e-3), [6, 6, 1]);
    let mut w = world(&text, Vec3::zeros(), mesh);
    let mut rng = SplitMix64::new(17);
    // A lattice of spacing 0.5 mm (no initial contacts), 12 x 12 x 2 sites
    // inside the walls; the first 6 are fast.
    let mut n = 0;
    'fill: for i in 0..11 {
        for j in 0..11 {
            for k in 0..2 {
                if n == 406 {
                    break 'fill;
                }
                let x = Vec3::new(0.5e-3 + 0.5e-3 * i as f64, 0.5e-3 + 0.5e-3 * j as f64, 0.3e-3 + 0.6e-3 * k as f64);
                let dir = Vec3::new(sym(&mut rng), sym(&mut rng), sym(&mut rng));
                let speed = if n < 6 { 2.0 } else { 0.05 * rng.uniform() };
                w.add_particle(x, dir.normalize() * speed).unwrap();
                n += 1;
            }
        }
    }
    w
}

/// Every touching pair is in the list and every wall the particle touches
/// is one of its wall candidates (brute force over all pairs and triangles).
fn list_is_complete(w: &World) -> Result<(), String> {
    let p = &w.particles;
    let list = &w.contacts;
    let per = w.periodicity().expect("mesh set");
    let walls = w.walls().expect("mesh set");
    let mut have = std::collections::HashSet::new();
    for k in 0..list.pi.len() {
        have.insert((list.pi[k], list.pj[k]));
    }
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = per.separation(&p.pos[i], &p.pos[j]).norm();
            if d < p.radius[i] + p.radius[j] && !have.contains(&(i as u32, j as u32)) {
                return Err(format!("touching pair ({}, {}) at {d:e} m is not in the list", p.id[i], p.id[j]));
            }
        }
        for (t, tri) in walls.triangles.iter().enumerate() {
            let d = (p.pos[i] - tri.closest_point(&p.pos[i])).norm();
            if d < p.radius[i] && !list.walls[i].iter().any(|s| s.tri as usize == t) {
                return Err(format!("particle {} touches wall triangle {t} at {d:e} m, not a candidate", p.id[i]));
            }
        }
    }
    Ok(())
}

/// Over 400 steps the list is complete at every step, the fast particles
/// collide (contacts happen), and the list is rebuilt far less often than
/// the shared skin would ask: a 2 m/s particle crosses half the 0.2 mm skin
/// in 0.1 mm / (2 m/s h), about 2.4 steps at the default step h = 20 % of
/// the Rayleigh time (21 us), i.e. about 170 rebuilds in 400 steps. With a
/// skin of its own (the shared one times its speed over the 90 % quantile
/// of the speeds, capped at 8 shared skins: 1.6 mm) it rebuilds about every
/// 19 steps; the slow particles every 90 or more. The bound asserted is a
/// third of the shared-skin count, which collisions that speed particles up
/// or turn them can use up. The same scene with the shared skin (the
/// default) rebuilds more often than that, and its list is complete too.
#[test]
fn fast_particles_keep_the_list_complete_with_few_rebuilds() {
    let mut builds = [0u64; 2];
    for (k, adaptive) in [true, false].into_iter().enumerate() {
        let mut w = scene(adaptive);
        let h = w.dem_dt;
        let mut contacts = 0;
        for step in 0..400 {
            w.evolve(h).unwrap();
            contacts += w.stats.contacts;
            if let Err(e) = list_is_complete(&w) {
                panic!("adaptiveSkin {adaptive}, step {step}: {e}");
            }
        }
        builds[k] = w.contacts.builds;
        let shared_skin = 400.0 / (0.5 * SKIN / (2.0 * h));
        println!("adaptiveSkin {adaptive}: dt {h:e} s, builds {} in 400 steps (shared skin: about {shared_skin:.0}), contact-steps {contacts}", builds[k]);
        assert!(contacts > 0, "no contact happened: the scene tests nothing");
        if adaptive {
            assert!((builds[k] as f64) < shared_skin / 3.0, "{} builds, shared skin about {shared_skin:.0}", builds[k]);
        } else {
            assert!((builds[k] as f64) > shared_skin / 3.0, "{} builds with the shared skin", builds[k]);
        }
    }
}

