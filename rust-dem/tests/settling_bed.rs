//! A bed of 308 cohesive ice particles settling under gravity in a walled
//! box periodic in z: results do not depend on the thread count (test 4), a
//! restart continues bit for bit (test 5), a state of an earlier version
//! reads and runs on (test 5b), and the soft sticky bed stays stable (test
//! 7). The numbering is that of cohesion.rs, periodic.rs and step_guards.rs.
//!
//! Material: the paper's ice, r = 200 um, rho = 916 kg/m^3, E = 0.1 MPa,
//! nu = 0.36, gamma_ice = 0.541 J/m^2 (physics.md sections 3, 6;
//! common/ice.rs).
//!
//! Run with `cargo test --release --test settling_bed -- --nocapture` to see
//! the measured values.

mod common;

use common::ice::{BOX, ICE, R, dict, f_c, settling_mesh};
use common::{all_finite, cohesive_overlap, sym, world};
use rust_dem::rng::SplitMix64;
use rust_dem::{Vec3, World};

/// 7 x 22 x 2 = 308 particles on a jittered lattice of spacing 0.45 mm (no
/// initial contacts), random velocities up to 0.1 m/s per component.
fn fill_settling(w: &mut World, seed: u64) -> Vec<u64> {
    let mut rng = SplitMix64::new(seed);
    let s = 0.45e-3;
    let mut ids = Vec::new();
    for j in 0..22 {
        for k in 0..2 {
            for i in 0..7 {
                let x = Vec3::new(
                    R + 0.05e-3 + i as f64 * s + 0.02e-3 * sym(&mut rng),
                    0.3e-3 + j as f64 * s + 0.02e-3 * sym(&mut rng),
                    0.3e-3 + k as f64 * 0.6e-3 + 0.02e-3 * sym(&mut rng),
                );
                let v = Vec3::new(sym(&mut rng), sym(&mut rng), sym(&mut rng)) * 0.1;
                ids.push(w.add_particle(x, v).unwrap());
            }
        }
    }
    ids
}

/// Bits of (pos, vel, omega) of each particle by id, sorted by id.
type Snapshot = Vec<(u64, [u64; 9])>;

/// (id, pos, vel, omega) sorted by id, for bitwise comparisons.
fn snapshot(w: &World) -> Snapshot {
    let p = &w.particles;
    let mut v: Snapshot = (0..p.len())
        .map(|i| {
            let mut b = [0u64; 9];
            for k in 0..3 {
                b[k] = p.pos[i][k].to_bits();
                b[3 + k] = p.vel[i][k].to_bits();
                b[6 + k] = p.omega[i][k].to_bits();
            }
            (p.id[i], b)
        })
        .collect();
    v.sort_by_key(|e| e.0);
    v
}

// ------------------------------------------------------------------ test 4

fn settling_dict(threads: usize) -> String {
    dict(0.8, 0.1, "rollingFriction 0.001;", &format!("timeStep {{ rayleighFraction 0.2; }} periodic (z); threads {threads};"))
}

fn settling_world(threads: usize) -> World {
    let mut w = world(&settling_dict(threads), Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    fill_settling(&mut w, 42);
    w
}

/// Test 4: 308 cohesive ice particles (rolling friction on) settling under
/// gravity in a walled box periodic in z give bit-identical positions,
/// velocities and spins with 1, 2 and 3 threads after 20 ms (~940 DEM
/// steps, with neighbour-list rebuilds and spatial re-sorting): forces.rs
/// gathers every particle's pair forces in a fixed order, so the sums must
/// not depend on the split of the work. Exact equality (to_bits).
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let runs: Vec<(usize, Snapshot, u64, usize)> = [1usize, 2, 3]
        .iter()
        .map(|&t| {
            let mut w = settling_world(t);
            for _ in 0..40 {
                w.evolve(0.5e-3).unwrap();
            }
            (t, snapshot(&w), w.contacts.builds, w.stats.contacts)
        })
        .collect();
    println!("test 4: neighbour-list builds {}, contacts at the end {}", runs[0].2, runs[0].3);
    assert!(runs[0].2 > 2 && runs[0].3 > 100, "scene too quiet to test anything");
    for r in &runs[1..] {
        assert_eq!(r.1.len(), runs[0].1.len());
        let diff = r.1.iter().zip(&runs[0].1).filter(|(a, b)| a != b).count();
        assert_eq!(diff, 0, "threads {}: {diff} particles differ from threads 1", r.0);
    }
}

// ------------------------------------------------------------------ test 5

/// Test 5: restart equality. The settling scene runs 7.5 ms (threads 2),
/// writes its state, and runs 7.5 ms more; a new world built the same way
/// (threads 1, to combine with test 4) reads the state and runs the same
/// 7.5 ms. Positions, velocities, spins, forces, torques and the time agree
/// bit for bit (serde_json with float_roundtrip; contact histories and the
/// neighbour-list build positions are part of the state).
#[test]
fn restart_continues_bit_for_bit() {
    restart_equality(shared_dict, "shared_skin");
}

fn shared_dict(threads: usize) -> String {
    settling_dict(threads) + " neighbourList { adaptiveSkin off; }"
}

/// Test 5c: the same restart with per-particle skins (`adaptiveSkin on`,
/// the default; test 5 has them off):
/// the skins of the list are part of the state, and here the run that wrote
/// the state rebuilds its list at the first force evaluation after the
/// write, which the restarted run must do too (it did not before the
/// restored build was checked again).
#[test]
fn restart_with_adaptive_skins_continues_bit_for_bit() {
    restart_equality(adaptive_dict, "adaptive_skin");
}

fn adaptive_dict(threads: usize) -> String {
    settling_dict(threads) + " neighbourList { adaptiveSkin on; }"
}

/// Runs the restart of test 5 with the settings `dict` (given the thread
/// count) and checks the restarted world against the one that went on.
fn restart_equality(dict: fn(usize) -> String, tag: &str) {
    // The state in <time>/dem, as a case has it: the cloud written beside it
    // (<time>/lagrangian, <time>/uniform) stays in this test's own folder.
    let base = std::env::temp_dir().join(format!("rust_dem_{tag}_restart_{}", std::process::id()));
    let dir = base.join("dem");
    let _ = std::fs::remove_dir_all(&base);
    let mut w = world(&dict(2), Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    fill_settling(&mut w, 42);
    for _ in 0..15 {
        w.evolve(0.5e-3).unwrap();
    }
    rust_dem::io::write_state(&w, &dir).unwrap();
    let contacts_at_write = w.stats.contacts;
    for _ in 0..15 {
        w.evolve(0.5e-3).unwrap();
    }

    let mut w2 = world(&dict(1), Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    rust_dem::io::read_state(&mut w2, &dir).unwrap();
    for _ in 0..15 {
        w2.evolve(0.5e-3).unwrap();
    }
    let _ = std::fs::remove_dir_all(&base);
    println!("test 5 ({tag}): contacts at the write {contacts_at_write}, at the end {}", w.stats.contacts);
    assert!(contacts_at_write > 50, "no contact histories to carry over");
    assert_eq!(w.time.to_bits(), w2.time.to_bits());
    assert_eq!(snapshot(&w), snapshot(&w2));
    let ft = |w: &World| {
        let mut v: Vec<(u64, [u64; 6])> = (0..w.particles.len())
            .map(|i| {
                let (f, t) = (w.particles.force[i], w.particles.torque[i]);
                (w.particles.id[i], [f.x, f.y, f.z, t.x, t.y, t.z].map(f64::to_bits))
            })
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    assert_eq!(ft(&w), ft(&w2));
    assert_eq!(w.next_id, w2.next_id);
}


/// Test 5b: a state written before the per-particle damping sums were kept
/// (`particles.damping` missing from state.json, as in states of earlier
/// versions) reads, and the run goes on with particles added: the sums
/// start at zero. Before the read normalised them, the first particle added
/// made the arrays differ in length and the next neighbour-list build
/// panicked (index out of bounds).
#[test]
fn state_without_damping_sums_reads_and_runs_on() {
    let base = std::env::temp_dir().join(format!("rust_dem_old_state_{}", std::process::id()));
    let dir = base.join("dem");
    let _ = std::fs::remove_dir_all(&base);
    let mut w = settling_world(1);
    for _ in 0..4 {
        w.evolve(0.5e-3).unwrap();
    }
    rust_dem::io::write_state(&w, &dir).unwrap();
    let path = dir.join("state.json");
    let mut state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let removed = state["particles"].as_object_mut().unwrap().remove("damping");
    assert!(removed.is_some(), "the state has no damping sums to remove: test out of date");
    std::fs::write(&path, serde_json::to_string(&state).unwrap()).unwrap();

    let mut w2 = world(&settling_dict(1), Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    rust_dem::io::read_state(&mut w2, &dir).unwrap();
    let _ = std::fs::remove_dir_all(&base);
    let n = w2.particles.len();
    assert_eq!(w2.particles.damping.len(), n);
    let top = w2.particles.pos.iter().map(|x| x.y).fold(f64::MIN, f64::max);
    w2.add_particle(Vec3::new(w2.particles.pos[0].x, top + 4.0 * R, w2.particles.pos[0].z), Vec3::zeros()).unwrap();
    for _ in 0..4 {
        w2.evolve(0.5e-3).unwrap();
    }
    assert_eq!(w2.particles.len(), n + 1);
    assert_eq!(w2.particles.damping.len(), n + 1);
}

// ------------------------------------------------------------------ test 7

/// Test 7: soft sticky stability. 308 particles of the paper's ice (E 0.1
/// MPa, nu 0.36, gamma 0.541, e 0.8, f 0.1, rolling 0.001), started on a
/// jittered lattice up to 10 mm high with random velocities up to 0.1 m/s,
/// settle in the 3.2 mm x 12 mm box, periodic z 1.2 mm, at the default 20 %
/// Rayleigh step, for 0.1 s (~4700 steps). The cohesion F_C = 5.1e-4 N is
/// ~1700 times the weight (3.0e-7 N), and the wall friction it allows
/// (0.1 F_C) holds a particle on a vertical wall: the particles stick to the
/// walls and to one another at first contact and form a cohesive network
/// spanning the box rather than a bed on the floor (measured: the mean
/// height drops only from 5.0 to 4.5 mm). Checks:
/// * evolve never fails, everything finite, no particle lost or removed;
/// * every centre inside the box (and no deeper than 1 radius into a wall);
/// * the largest overlap (stats, over every sub-step, pairs and walls) below
///   100 % of the radius. A pair in the cohesive well sits at 38 % and
///   overshoots to ~64 % (test 1), a wall contact at 19 %; several
///   contacts pulling the same way may add up, hence the bound is 100 %.
/// * kinetic energy bounded by the energy available: dissipation makes
///   KE + PE_gravity + sum U_contact non-increasing, and each contact
///   potential (2/5 K delta^(5/2) - F_C delta) is at least -3/5 F_C
///   delta_eq, so KE(t) <= KE(0) + sum m g (y0 - y(t)) + N_c(t) 3/5 F_C
///   delta_eq. Tangential springs and the explicit integrator are not
///   exactly conservative, so a factor 1.5 is allowed; measured ratios are
///   printed. And the bed comes (nearly) to rest: KE at the end below 1 %
///   of the largest KE.
#[test]
fn soft_sticky_bed_stays_stable() {
    let mut w = settling_world(0);
    let n0 = w.particles.len();
    let y0: std::collections::HashMap<u64, f64> = (0..n0).map(|i| (w.particles.id[i], w.particles.pos[i].y)).collect();
    let well = 0.6 * f_c(R) * cohesive_overlap(ICE.e_star_pair(), 0.5 * R, f_c(R));
    let ke0 = w.particles.kinetic_energy();
    let (mut ke_max, mut ratio_max, mut overlap_max) = (ke0, 0.0f64, 0.0f64);
    for _ in 0..200 {
        w.evolve(0.5e-3).unwrap();
        assert!(all_finite(&w), "non-finite state at t = {}", w.time);
        let p = &w.particles;
        let drop: f64 = (0..p.len()).map(|i| p.mass[i] * 9.81 * (y0[&p.id[i]] - p.pos[i].y)).sum();
        let ke = p.kinetic_energy();
        let budget = ke0 + drop + w.stats.contacts as f64 * well;
        ke_max = ke_max.max(ke);
        ratio_max = ratio_max.max(ke / budget);
        overlap_max = overlap_max.max(w.stats.max_overlap_ratio);
        for i in 0..p.len() {
            let x = p.pos[i];
            assert!(
                (0..3).all(|k| x[k] >= 0.0 && x[k] <= BOX[k]) && x.x > 0.0 && x.x < BOX[0] && x.y > 0.0,
                "particle {} outside the box at {x:?}",
                p.id[i]
            );
        }
    }
    let p = &w.particles;
    let ke_end = p.kinetic_energy();
    let y_top = p.pos.iter().map(|x| x.y).fold(0.0, f64::max);
    let y_mean = p.pos.iter().map(|x| x.y).sum::<f64>() / p.len() as f64;
    let y0_mean = y0.values().sum::<f64>() / n0 as f64;
    println!("test 7: mean height {:.2} mm (start {:.2} mm), lowest {:.3} mm", 1e3 * y_mean, 1e3 * y0_mean, 1e3 * p.pos.iter().map(|x| x.y).fold(1.0, f64::min));
    // Pair overlaps of the final bed, from the positions (minimum image in z).
    let mut pair_max: f64 = 0.0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let mut d = p.pos[i] - p.pos[j];
            d.z -= BOX[2] * (d.z / BOX[2]).round();
            pair_max = pair_max.max(2.0 * R - d.norm());
        }
    }
    let wall_max = p.pos.iter().map(|x| (R - x.x).max(R - (BOX[0] - x.x)).max(R - x.y)).fold(f64::MIN, f64::max);
    println!(
        "test 7: {} particles, contacts {}, bed top {:.2} mm; largest overlap over the run {:.3} r; final bed: pair {:.3} r, wall {:.3} r; \
         KE max {:.3e} J, end {:.3e} J, largest KE / budget {:.3}",
        p.len(),
        w.stats.contacts,
        1e3 * (y_top + R),
        overlap_max,
        pair_max / R,
        wall_max / R,
        ke_max,
        ke_end,
        ratio_max
    );
    assert_eq!(p.len(), n0);
    assert_eq!(w.stats.lost + w.stats.removed, 0);
    assert!(overlap_max < 1.0, "overlap {overlap_max} of the radius");
    assert!(ratio_max < 1.5, "kinetic energy above the available energy: ratio {ratio_max}");
    assert!(ke_end < 0.01 * ke_max, "bed not settling: KE {ke_end:e} of max {ke_max:e}");
}

