//! Guards of the step: a DEM step above the stability limit is an error
//! stating the limit (test 6), and non-finite values are refused or reported
//! (test 8). The numbering is that of cohesion.rs, periodic.rs and
//! settling_bed.rs.
//!
//! Material: the paper's ice with constant cohesion (common/ice.rs).
//!
//! Run with `cargo test --release --test step_guards -- --nocapture` to see
//! the measured values.

mod common;

use common::ice::{ICE, dict, settling_mesh};
use common::{idx, world};
use rust_dem::config::Settings;
use rust_dem::geometry::FoamMesh;
use rust_dem::{DemError, Vec3, World};
use std::path::Path;

// ------------------------------------------------------------------ test 6

/// Test 6: a DEM step above the stability limit is refused by World::new
/// with a message that states the limit, the Rayleigh time T_R = 106.0 us of
/// the ice (physics.md section 4). Target: some number in the message equals
/// T_R to 1e-6 relative (the limit printed with at least 6 digits), the
/// error is an input error, and a step just below the limit is accepted.
#[test]
fn step_above_the_rayleigh_time_is_an_error_stating_the_limit() {
    let tr = ICE.rayleigh_time();
    let base = dict(0.8, 0.1, "", "");
    let new = |dt: f64| {
        let s = Settings::parse(&format!("{base} timeStep {{ deltaT {dt:e}; }}"), "test/demProperties").unwrap();
        World::new(s, Vec3::zeros(), Path::new("/tmp"))
    };
    let err = match new(1.5 * tr) {
        Err(e) => e,
        Ok(_) => panic!("deltaT = 1.5 T_R was accepted"),
    };
    let msg = err.to_string();
    println!("test 6: T_R = {tr:e} s; message: {msg}");
    assert!(matches!(err, DemError::Input(_)), "{err:?}");
    let numbers: Vec<f64> = msg
        .split(|ch: char| !(ch.is_ascii_digit() || ch == '.' || ch == 'e' || ch == '-' || ch == '+'))
        .filter_map(|t| t.trim_matches(|ch: char| ch == '.' || ch == 'e').parse::<f64>().ok())
        .collect();
    assert!(numbers.iter().any(|&x| (x / tr - 1.0).abs() < 1e-6), "no limit {tr:e} in: {msg}");
    assert!(msg.contains("deltaT") && msg.contains("stability"), "{msg}");
    let ok = new(0.99 * tr).expect("deltaT = 0.99 T_R refused");
    assert_eq!(ok.dem_dt, 0.99 * tr);
}

// ------------------------------------------------------------------ test 8

/// Test 8: non-finite values. add_particle refuses a NaN or infinite
/// velocity or position (an input error, nothing added). A state made
/// non-finite afterwards (the particle arrays are public: a NaN written
/// into one particle's velocity, position or spin) makes evolve return a
/// physics error naming that particle's id, without panicking. The corrupt
/// particle is kept away from the others so that the NaN cannot spread to a
/// contact partner before the check (then the partner could be named first).
#[test]
fn non_finite_values_are_refused_or_reported() {
    let text = dict(0.8, 0.1, "", "periodic (z);");
    let mut w = world(&text, Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    let good = Vec3::new(1e-3, 1e-3, 0.6e-3);
    for (x, v) in [
        (good, Vec3::new(f64::NAN, 0.0, 0.0)),
        (good, Vec3::new(0.0, f64::INFINITY, 0.0)),
        (Vec3::new(f64::NAN, 1e-3, 0.6e-3), Vec3::zeros()),
        (Vec3::new(1e-3, 1e-3, f64::NEG_INFINITY), Vec3::zeros()),
    ] {
        match w.add_particle(x, v) {
            Err(DemError::Input(m)) => println!("test 8: refused: {m}"),
            other => panic!("add_particle({x:?}, {v:?}) gave {other:?}"),
        }
    }
    assert_eq!(w.particles.len(), 0);

    for field in ["velocity", "position", "spin"] {
        let mut w = world(&text, Vec3::new(0.0, -9.81, 0.0), settling_mesh());
        let _a = w.add_particle(Vec3::new(0.5e-3, 5e-3, 0.3e-3), Vec3::zeros()).unwrap();
        let b = w.add_particle(Vec3::new(2.5e-3, 8e-3, 0.9e-3), Vec3::zeros()).unwrap();
        let _c = w.add_particle(Vec3::new(1.5e-3, 2e-3, 0.6e-3), Vec3::zeros()).unwrap();
        w.evolve(0.5e-3).unwrap();
        let i = idx(&w, b);
        match field {
            "velocity" => w.particles.vel[i].x = f64::NAN,
            "position" => w.particles.pos[i].y = f64::NAN,
            _ => w.particles.omega[i].z = f64::INFINITY,
        }
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| w.evolve(0.5e-3)));
        match r {
            Ok(Err(DemError::Physics(m))) => {
                println!("test 8: {field}: {m}");
                assert!(m.contains(&format!("particle {b} ")), "{field}: message does not name particle {b}: {m}");
            }
            Ok(other) => panic!("{field}: evolve gave {other:?}"),
            Err(_) => panic!("{field}: evolve panicked"),
        }
    }
}


// ------------------------------------------------------------------ test 8b

/// Test 8b: bounds instead of hangs. A CFD step that would take more than
/// MAX_SUBSTEPS DEM sub-steps (deltaT 1e3 s against the ice's 21 us step: 4.7e7
/// of them, days of work) is refused at once, naming the step, the count and
/// what sets the DEM step; the world is unchanged and a normal step still
/// runs. `threads 1e12` is refused with the machine's core count instead of
/// trying to start them.
#[test]
fn a_huge_cfd_step_or_thread_count_is_refused_not_run() {
    let mut w = world(&dict(0.8, 0.1, "", ""), Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    let id = w.add_particle(Vec3::new(1e-3, 1e-3, 0.6e-3), Vec3::zeros()).unwrap();
    let clock = std::time::Instant::now();
    let err = w.evolve(1e3).expect_err("a 1e3 s CFD step was accepted");
    let msg = err.to_string();
    println!("test 8b: {msg}");
    assert!(clock.elapsed().as_secs_f64() < 5.0, "refusing took {:?}", clock.elapsed());
    assert!(msg.contains("1e3 s") && msg.contains("sub-steps") && msg.contains("deltaT") && msg.contains("youngsModulus"), "{msg}");
    assert_eq!(w.time, 0.0);
    w.evolve(1e-4).unwrap();
    assert!(w.particles.pos[idx(&w, id)].y < 1e-3, "the particle did not fall in a normal step");

    let e = Settings::parse(&format!("{} threads 1e12;", dict(0.8, 0.1, "", "")), "test/demProperties").expect_err("threads 1e12 accepted");
    let m = e.to_string();
    println!("test 8b: {m}");
    assert!(m.contains("threads") && m.contains("cores"), "{m}");
}

/// Test 8c: a contradiction in the scene is refused when the mesh is set:
/// a periodic axis bounded by wall or open patches (the particles at the
/// two ends would touch across the domain). The same axis bounded by empty
/// patches is accepted.
#[test]
fn a_periodic_axis_bounded_by_walls_or_inlets_is_refused() {
    let text = format!("{} periodic (z);", dict(0.8, 0.1, "", ""));
    let block = |z: &str| FoamMesh::block(Vec3::zeros(), Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1], ["patch", "patch", "wall", "wall", z, z]);
    for kind in ["wall", "patch"] {
        let mut w = World::new(Settings::parse(&text, "test/demProperties").unwrap(), Vec3::zeros(), Path::new("/tmp")).unwrap();
        let e = w.set_mesh(block(kind)).expect_err("periodic z bounded by walls accepted").to_string();
        println!("test 8c: {e}");
        assert!(e.contains("periodic") && e.contains("axis z") && e.contains(&format!("type {kind}")), "{e}");
    }
    let mut w = World::new(Settings::parse(&text, "test/demProperties").unwrap(), Vec3::zeros(), Path::new("/tmp")).unwrap();
    w.set_mesh(block("empty")).unwrap();
}
