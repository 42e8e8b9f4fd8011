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
    scene_drifting(adaptive, Vec3::zeros(), 6)
}

/// The scene with `drift` [m/s] added to every particle's velocity, and
/// `n_fast` fast particles.
fn scene_drifting(adaptive: bool, drift: Vec3, n_fast: usize) -> World {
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
                let speed = if n < n_fast { 2.0 } else { 0.05 * rng.uniform() };
                w.add_particle(x, dir.normalize() * speed + drift).unwrap();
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


/// The scene carried along as a whole: every particle also moves at 1.5 m/s
/// through the periodic thickness and 0.2 m/s towards a wall. Measured
/// from the build positions, everybody crosses half the 0.2 mm skin in
/// about 3 steps, but relative to each other they move as in the scene at
/// rest, so the pair list is kept (NeighbourList::needs_rebuild measures
/// the displacements from their common part) and only the wall candidates
/// of each particle are found again as it moves (refresh_walls); the skins
/// of the fast ones follow their speed relative to the bulk (the median
/// velocity). The list and the wall candidates are complete at every step
/// (periodic wraps and wall contacts included), and the builds stay within
/// a quarter (plus 5) of those of the scene at rest (41 against 40 when
/// written), far below the ~127 of a criterion that does not subtract the
/// common part (half of that is asserted).
#[test]
fn a_bed_carried_as_a_whole_keeps_its_list() {
    let mut at_rest = scene(true);
    let h = at_rest.dem_dt;
    for _ in 0..400 {
        at_rest.evolve(h).unwrap();
    }
    let mut w = scene_drifting(true, Vec3::new(0.2, 0.0, 1.5), 6);
    let (mut contacts, mut wall_contacts) = (0, 0);
    for step in 0..400 {
        w.evolve(h).unwrap();
        contacts += w.stats.contacts;
        wall_contacts += w.contacts.walls.iter().flatten().filter(|s| s.overlap > 0.0).count();
        if let Err(e) = list_is_complete(&w) {
            panic!("carried bed, step {step}: {e}");
        }
    }
    let absolute = 400.0 / (0.5 * SKIN / (1.5 * h));
    println!("carried bed: builds {} in 400 steps (at rest {}; without the common part about {absolute:.0}), contact-steps {contacts}, wall contact-steps {wall_contacts}", w.contacts.builds, at_rest.contacts.builds);
    assert!(contacts > 0 && wall_contacts > 0, "no contact ({contacts}) or no wall contact ({wall_contacts}): the scene tests nothing");
    assert!(w.contacts.builds <= at_rest.contacts.builds + at_rest.contacts.builds / 4 + 5, "{} builds carried, {} at rest", w.contacts.builds, at_rest.contacts.builds);
    assert!((w.contacts.builds as f64) < absolute / 2.0, "{} builds", w.contacts.builds);
}

/// Without fast particles the pair list of a bed carried towards a wall
/// lasts long enough for the particles to move well beyond half the skin
/// from where their wall candidates were found: those are found again per
/// particle, and every wall contact is a candidate at every step.
#[test]
fn a_slow_bed_carried_to_a_wall_keeps_its_wall_candidates() {
    let mut w = scene_drifting(true, Vec3::new(0.5, 0.3, 1.5), 0);
    let h = w.dem_dt;
    let mut wall_contacts = 0;
    for step in 0..300 {
        w.evolve(h).unwrap();
        wall_contacts += w.contacts.walls.iter().flatten().filter(|s| s.overlap > 0.0).count();
        if let Err(e) = list_is_complete(&w) {
            panic!("slow carried bed, step {step}: {e}");
        }
    }
    let absolute = 300.0 / (0.5 * SKIN / (1.6 * h));
    println!("slow carried bed: builds {} in 300 steps (without the common part about {absolute:.0}), wall contact-steps {wall_contacts}", w.contacts.builds);
    assert!(wall_contacts > 0, "no wall contact: the scene tests nothing");
    assert!((w.contacts.builds as f64) < absolute / 2.0, "{} builds", w.contacts.builds);
}

/// A dilute cloud moving as one towards a wall: no particle moves relative
/// to another, so the pair list is never rebuilt for motion, and each
/// particle's wall candidates must be found again as it approaches the wall
/// (refresh_walls), or its first touch would be missed.
#[test]
fn a_cloud_moving_as_one_finds_the_wall() {
    let text = format!(
        "particles {{ diameter {d:e}; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
         contact {{ restitution 0.5; friction 0.0; }}
         neighbourList {{ skin {SKIN:e}; }}
         periodic (z);
         output {{ vtk off; }}
         coupling {{ forces (); }}
         threads 1;",
        d = 2.0 * R
    );
    let mesh = walled_in_x_and_y(Vec3::new(6e-3, 6e-3, 1.2e-3), [6, 6, 1]);
    let mut w = world(&text, Vec3::zeros(), mesh);
    for i in 0..5 {
        for j in 0..5 {
            w.add_particle(Vec3::new(1.5e-3 + 1e-3 * i as f64, 0.5e-3 + 1e-3 * j as f64, 0.6e-3), Vec3::new(-1.0, 0.0, 0.0)).unwrap();
        }
    }
    let h = w.dem_dt;
    let (mut wall_contacts, mut first) = (0, None);
    for step in 0..120 {
        w.evolve(h).unwrap();
        let now = w.contacts.walls.iter().flatten().filter(|s| s.overlap > 0.0).count();
        if now > 0 && first.is_none() {
            first = Some((step, w.contacts.builds));
        }
        wall_contacts += now;
        if let Err(e) = list_is_complete(&w) {
            panic!("cloud, step {step}: {e}");
        }
    }
    println!("cloud: first wall contact at step {first:?} (step, builds so far), builds {} in 120 steps, wall contact-steps {wall_contacts}", w.contacts.builds);
    let (step, builds) = first.expect("the cloud never reached the wall: the scene tests nothing");
    // 1.3 mm to go at 1 m/s, a step of about 21 us: about 62 steps, with
    // no rebuild for motion before the touch (the first build only).
    assert!(step > 30 && builds <= 1, "first touch at step {step} after {builds} builds");
}
