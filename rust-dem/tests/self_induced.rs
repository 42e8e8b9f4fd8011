//! The self-induced velocity correction (coupling::self_induced): the
//! fluid loses exactly the corrected drag, the correction is the history
//! convolved with the kernel (checked against a hand sum with a kernel
//! written here), and a restart keeps the history.

mod common;

use common::walled_in_x_and_y;
use rust_dem::{Vec3, World, io::state, world::Exchange};
use std::path::PathBuf;

/// A kernel of the 4 x 4 x 1 slab below with 1 mm x 1 mm x 1.2 mm cells:
/// Gc(L) = own L in the own cell (diagonal), nb L in the 8 neighbours in
/// the plane, up to a window of 400 steps.
fn write_kernel(dir: &std::path::Path, own: f64, nb: f64) -> PathBuf {
    let lags: Vec<u32> = (0..=400).collect();
    let mut g = Vec::new();
    for &l in &lags {
        for jy in -1i32..=1 {
            for jx in -1i32..=1 {
                let v = if jx == 0 && jy == 0 { own } else { nb } * l as f64;
                for a in 0..3 {
                    for b in 0..3 {
                        g.push(if a == b { v } else { 0.0 });
                    }
                }
            }
        }
    }
    let text = format!(
        "{{\"format\":\"rust-dem self-induced kernel 2\",\"cell\":[1e-3,1e-3,1.2e-3],\"reach\":[1,1,0],\"lags\":{lags:?},\"nu\":1.6734e-6,\"dt\":5e-4,\"streams\":[{{\"pe\":0,\"angle\":0,\"g\":{g:?}}}]}}"
    );
    let path = dir.join("kernel.json");
    std::fs::write(&path, text).unwrap();
    path
}

fn world(kernel: Option<&std::path::Path>) -> World {
    world_step(kernel, "")
}

/// [`world`] with `extra` demProperties entries.
fn world_step(kernel: Option<&std::path::Path>, extra: &str) -> World {
    let line = kernel.map(|k| format!("selfInducedKernel \"{}\";", k.display())).unwrap_or_default();
    let text = format!(
        "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
         contact {{ restitution 0.8; friction 0.1; }}
         periodic (z); {extra}
         coupling {{ forces (drag); {line} }}"
    );
    common::world(&text, Vec3::zeros(), walled_in_x_and_y(Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1]))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rust-dem-self-induced-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A fluid moving at 0.05 m/s along x everywhere; particles at rest in it.
fn flow(w: &mut World) -> Vec<f64> {
    let n = w.mesh().unwrap().n_cells();
    let u: Vec<f64> = (0..n).flat_map(|_| [0.05, 0.0, 0.0]).collect();
    w.set_fluid(&u, &vec![0.0; 3 * n], None, 747.0, 1.6734e-6).unwrap();
    u
}

/// Sum over cells of Ksl V (U - Us) + fExplicit V equals the drag the
/// particles felt (their total force: no gravity, no contacts; one DEM
/// step per CFD step, so that the force of the last evaluation is the
/// step's), with the correction on and a history of 20 steps: 1e-12 relative.
#[test]
fn the_fluid_loses_the_corrected_drag() {
    let dir = scratch("balance");
    let k = write_kernel(&dir, 2e5, 3e4);
    let mut w = world_step(Some(&k), "timeStep { deltaT 1e-4; }");
    for (i, x) in [0.5e-3, 1.4e-3, 2.6e-3, 3.3e-3].iter().enumerate() {
        w.add_particle(Vec3::new(*x, 0.7e-3 + 0.8e-3 * i as f64, 6e-4), Vec3::zeros()).unwrap();
    }
    let mut plain = world_step(None, "timeStep { deltaT 1e-4; }");
    plain.add_particle(Vec3::new(0.5e-3, 0.7e-3, 6e-4), Vec3::zeros()).unwrap();
    let mut u = Vec::new();
    for _ in 0..20 {
        u = flow(&mut w);
        w.evolve(1e-4).unwrap();
        flow(&mut plain);
        plain.evolve(1e-4).unwrap();
    }
    let n = w.mesh().unwrap().n_cells();
    let (mut a, mut ksl, mut us, mut fe) = (vec![0.0; n], vec![0.0; n], vec![0.0; 3 * n], vec![0.0; 3 * n]);
    w.exchange(Exchange { voidfraction: &mut a, ksl: &mut ksl, us: &mut us, f_explicit: &mut fe }).unwrap();
    let vol = &w.mesh().unwrap().cell_volumes;
    let mut fluid_loses = Vec3::zeros();
    for c in 0..n {
        for d in 0..3 {
            fluid_loses[d] += ksl[c] * vol[c] * (u[3 * c + d] - us[3 * c + d]) + fe[3 * c + d] * vol[c];
        }
    }
    let gained: Vec3 = w.particles.force.iter().sum();
    assert!(gained.x > 0.0);
    assert!((fluid_loses - gained).norm() < 1e-12 * gained.norm(), "{fluid_loses:?} vs {gained:?}");
    // Each particle holds the fluid back (its force on it is along -x): its
    // own wake R is along -x, and the undisturbed velocity U - R it sees is
    // above the prescribed 0.05 m/s, so it feels more drag than the same
    // particle without the correction.
    assert!(w.particles.wake.iter().all(|wk| wk.r.x < 0.0 && wk.r.x.abs() < 0.05), "{:?}", w.particles.wake.iter().map(|k| k.r).collect::<Vec<_>>());
    assert!(w.particles.force[common::idx(&w, 0)].x > plain.particles.force[0].x);
    std::fs::remove_dir_all(dir).ok();
}

/// One particle held at rest (re-placed each step) in its cell: after n
/// steps its self-induced velocity is own * (n - 1) steps * its mean force
/// over rho, summed by hand from the forces it gave the fluid. (The flow
/// carries the history 0.7 cells in 30 steps; the kernel is the same in
/// the neighbours, so that the sum does not depend on it.)
#[test]
fn the_correction_is_the_history_times_the_kernel() {
    let dir = scratch("sum");
    let own = 2e5;
    let k = write_kernel(&dir, own, own);
    let mut w = world(Some(&k));
    let x0 = Vec3::new(1.5e-3, 1.5e-3, 6e-4);
    w.add_particle(x0, Vec3::zeros()).unwrap();
    let mut given = Vec::new(); // force on the fluid over rho, per step
    for _ in 0..30 {
        flow(&mut w);
        w.evolve(5e-4).unwrap();
        // The mean drag over the step's sub-steps, from the exchange.
        let drag = w.drag_on_particles();
        given.push(-drag / 747.0);
        w.particles.pos[0] = x0;
        w.particles.vel[0] = Vec3::zeros();
    }
    let r = w.particles.wake[0].r;
    // R of the 30th step: the 29 earlier steps' forces, each with Gc(1) = own.
    let want: Vec3 = given[..29].iter().sum::<Vec3>() * own;
    assert!((r - want).norm() < 1e-9 * want.norm(), "{r:?} vs {want:?}");
    std::fs::remove_dir_all(dir).ok();
}

/// A world with the kernel `k` and one particle moving slowly in the
/// flow, after `steps` CFD steps (its wake history is then `steps` long).
fn moving_particle(k: &std::path::Path, steps: usize) -> World {
    let mut w = world(Some(k));
    w.add_particle(Vec3::new(1.5e-3, 1.5e-3, 6e-4), Vec3::new(0.01, 0.0, 0.0)).unwrap();
    for _ in 0..steps {
        flow(&mut w);
        w.evolve(5e-4).unwrap();
    }
    w
}

/// Write the restart state of `w` into `dir`/state.
fn save(dir: &std::path::Path, w: &World) -> std::path::PathBuf {
    let saved = dir.join("state");
    std::fs::create_dir_all(&saved).unwrap();
    state::write_state(w, &saved).unwrap();
    saved
}

/// The wake history is in the restart state: a world read back from it
/// continues with the same self-induced velocity and forces (bit for bit).
#[test]
fn a_restart_keeps_the_wake() {
    let dir = scratch("restart");
    let k = write_kernel(&dir, 2e5, 3e4);
    let mut a = moving_particle(&k, 10);
    let saved = save(&dir, &a);
    let mut b = world(Some(&k));
    state::read_state(&mut b, &saved).unwrap();
    assert_eq!(a.particles.wake[0].blocks, b.particles.wake[0].blocks);
    for _ in 0..5 {
        flow(&mut a);
        a.evolve(5e-4).unwrap();
        flow(&mut b);
        b.evolve(5e-4).unwrap();
    }
    assert_eq!(a.particles.pos, b.particles.pos);
    assert_eq!(a.particles.wake[0].r, b.particles.wake[0].r);
    assert!(a.particles.wake[0].r.norm() > 0.0);
    std::fs::remove_dir_all(dir).ok();
}

/// A kernel of other cells than the mesh's is refused, naming both.
#[test]
fn a_kernel_of_other_cells_is_refused() {
    let dir = scratch("refuse");
    let k = write_kernel(&dir, 2e5, 3e4);
    let text = std::fs::read_to_string(&k).unwrap().replace("\"cell\":[1e-3,1e-3,1.2e-3]", "\"cell\":[2e-3,2e-3,1.2e-3]");
    std::fs::write(&k, text).unwrap();
    let s = rust_dem::config::Settings::parse(
        &format!(
            "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }} contact {{ restitution 0.8; friction 0.1; }} periodic (z); coupling {{ forces (drag); selfInducedKernel \"{}\"; }}",
            k.display()
        ),
        "test/demProperties",
    )
    .unwrap();
    let mut w = World::new(s, Vec3::zeros(), std::path::Path::new("/tmp")).unwrap();
    let e = w.set_mesh(walled_in_x_and_y(Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1])).unwrap_err().to_string();
    assert!(e.contains("2.0000e-3 x 2.0000e-3") && e.contains("1.0000e-3 x 1.0000e-3") && e.contains("makeSelfInducedKernel"), "{e}");
    std::fs::remove_dir_all(dir).ok();
}

/// A missing kernel file, or a file of the old format, is refused before
/// the run, naming the file, the keyword and the tool that makes it.
#[test]
fn a_missing_or_old_kernel_is_refused() {
    let dir = scratch("missing");
    let text = |k: &std::path::Path| {
        format!(
            "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }} contact {{ restitution 0.8; friction 0.1; }} coupling {{ forces (drag); selfInducedKernel \"{}\"; }}",
            k.display()
        )
    };
    let missing = dir.join("nothing-here");
    let s = rust_dem::config::Settings::parse(&text(&missing), "test/demProperties").unwrap();
    let e = World::new(s, Vec3::zeros(), std::path::Path::new("/tmp")).err().expect("refused").to_string();
    assert!(e.contains("selfInducedKernel") && e.contains("nothing-here") && e.contains("makeSelfInducedKernel"), "{e}");
    let old = dir.join("old.json");
    std::fs::write(&old, "{\"format\":\"rust-dem self-induced kernel 1\",\"cell\":[1e-3,1e-3,1e-3],\"reach\":[1,1,1],\"lags\":[0],\"nu\":1e-6,\"dt\":5e-4,\"streams\":[]}").unwrap();
    let s = rust_dem::config::Settings::parse(&text(&old), "test/demProperties").unwrap();
    let e = World::new(s, Vec3::zeros(), std::path::Path::new("/tmp")).err().expect("refused").to_string();
    assert!(e.contains("kernel 1") && e.contains("kernel 2") && e.contains("makeSelfInducedKernel"), "{e}");
    std::fs::remove_dir_all(dir).ok();
}

/// A restart state whose wake history names a cell the mesh does not have
/// is refused, naming the particle.
#[test]
fn a_state_with_a_bad_wake_is_refused() {
    let dir = scratch("badwake");
    let k = write_kernel(&dir, 2e5, 3e4);
    let mut a = moving_particle(&k, 3);
    a.particles.wake[0].blocks[0].cell = 999;
    let saved = save(&dir, &a);
    let mut b = world(Some(&k));
    let e = state::read_state(&mut b, &saved).unwrap_err().to_string();
    assert!(e.contains("particle 0") && e.contains("wake"), "{e}");
    std::fs::remove_dir_all(dir).ok();
}
