//! Insertion: particles placed into a region or through a patch never
//! overlap each other or a wall; what does not fit is deferred, not lost;
//! a target solids fraction sets the rate from the flow through the patch.

mod common;

use rust_dem::{Vec3, World, geometry::FoamMesh};

/// Ice without gravity in a 4 x 4 x 1.2 mm box, patches in x, walls in y,
/// periodic in z, with the `injection` dictionary's entries.
fn world(injection: &str) -> World {
    let text = format!(
        "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
         contact {{ restitution 0.8; friction 0.1; }}
         periodic (z);
         coupling {{ forces (); }}
         injection {{ {injection} }}"
    );
    let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1], ["patch", "patch", "wall", "wall", "empty", "empty"]);
    common::world(&text, Vec3::zeros(), mesh)
}

fn min_gap(w: &World) -> f64 {
    // Smallest surface gap between particles (periodic in z, L = 1.2 mm) and
    // to the walls y = 0 and y = 4 mm; negative would be an overlap.
    let p = &w.particles;
    let mut gap = f64::MAX;
    for i in 0..p.len() {
        gap = gap.min(p.pos[i].y - p.radius[i]).min(4e-3 - p.pos[i].y - p.radius[i]);
        for j in i + 1..p.len() {
            let mut d = p.pos[i] - p.pos[j];
            d.z -= 1.2e-3 * (d.z / 1.2e-3).round();
            gap = gap.min(d.norm() - p.radius[i] - p.radius[j]);
        }
    }
    gap
}

/// A rate far above what the box can take: every placed particle is clear
/// of the others and of the walls (gap >= 0 exactly, no tolerance: placement
/// tests the same inequality), and the shortfall is deferred, never dropped.
#[test]
fn region_injection_never_overlaps_and_defers_what_does_not_fit() {
    let mut w = world("region ((0.5e-3 0.5e-3 0) (3.5e-3 3.5e-3 1.2e-3)); rate 1e7; velocity (0 0 0);");
    w.evolve(1e-4).unwrap(); // 1000 particles due: far more than fit
    let placed = w.particles.len();
    assert!(placed > 20, "{placed} placed");
    assert!(placed < 1000);
    assert!(min_gap(&w) >= 0.0, "overlap: gap {}", min_gap(&w));
    let inj = w.injector.as_ref().unwrap();
    assert_eq!(inj.state.injected as usize, placed);
    assert!(inj.state.deferred > 0);
    // What was due and not placed is still owed (to round-off of the rate sum).
    assert!((inj.backlog() - (1000.0 - placed as f64)).abs() < 1e-6, "backlog {}", inj.backlog());
}

/// solidsFraction phi: rate = phi / (1 - phi) Q / V_p with Q = U A through
/// the inlet (U = 0.1 m/s, A = 4 mm x 1.2 mm, so Q = 4.8e-7 m3/s): placed
/// plus owed particles equal rate x dt to round-off (1e-6 relative), as the
/// fluid velocity is uniform and the flow rate exact.
#[test]
fn solids_fraction_sets_the_rate_from_the_flow_through_the_patch() {
    let mut w = world("patch xmin; solidsFraction 0.05; velocity meanFlow;");
    let n = w.mesh().unwrap().n_cells();
    let u: Vec<f64> = (0..n).flat_map(|_| [0.1, 0.0, 0.0]).collect();
    let zeros = vec![0.0; 3 * n];
    w.set_fluid(&u, &zeros, None, 747.0, 1.6734e-6).unwrap();
    let vp = std::f64::consts::PI / 6.0 * 4e-4f64.powi(3);
    let rate = 0.05 / 0.95 * 0.1 * 4e-3 * 1.2e-3 / vp;
    let dt = 2e-3;
    w.evolve(dt).unwrap();
    let inj = w.injector.as_ref().unwrap();
    let due = rate * dt;
    assert!(((inj.state.injected as f64 + inj.backlog()) - due).abs() < 1e-6 * due, "{} + {} vs {due}", inj.state.injected, inj.backlog());
    assert!(inj.state.injected > 0);
}

/// Positions of the particles after one step of region injection, by id.
fn injected_positions(w: &mut World) -> Vec<(u64, [f64; 3])> {
    w.evolve(1e-4).unwrap();
    let p = &w.particles;
    let mut out: Vec<(u64, [f64; 3])> = (0..p.len()).map(|i| (p.id[i], [p.pos[i].x, p.pos[i].y, p.pos[i].z])).collect();
    out.sort_by_key(|e| e.0);
    out
}

/// A restart state written before any particle was injected (a start-up)
/// takes the case's `injection/seed`: a changed seed gives other positions
/// and the same seed the same ones. Written after the injection started, the
/// state's own sequence continues whatever the case says (exact restarts).
#[test]
fn a_restart_before_the_injection_takes_the_case_seed() {
    let inj = |seed: u64| format!("region ((0.5e-3 0.5e-3 0) (3.5e-3 3.5e-3 1.2e-3)); rate 1e5; velocity (0 0 0); seed {seed};");
    let dir = std::env::temp_dir().join(format!("rdem-seed-restart-{}", std::process::id()));
    let (before, after) = (dir.join("before/dem"), dir.join("after/dem"));
    let mut w = world(&inj(1));
    rust_dem::io::write_state(&w, &before).unwrap();
    let seed1 = injected_positions(&mut w);
    assert!(seed1.len() > 3, "{} placed", seed1.len());
    rust_dem::io::write_state(&w, &after).unwrap();
    let seed1_next = injected_positions(&mut w);

    for (seed, same) in [(1, true), (2, false)] {
        let mut r = world(&inj(seed));
        rust_dem::io::read_state(&mut r, &before).unwrap();
        let got = injected_positions(&mut r);
        assert_eq!(got == seed1, same, "restart from the start-up with seed {seed}");
        let mut r = world(&inj(seed));
        rust_dem::io::read_state(&mut r, &after).unwrap();
        assert_eq!(injected_positions(&mut r), seed1_next, "restart after the injection started, case seed {seed}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Injection through a patch no fluid enters by (a wall, an empty side) is
/// refused when the mesh is set, naming the patch and its type; an inlet
/// patch is accepted.
#[test]
fn injection_through_a_wall_or_empty_patch_is_refused() {
    for (patch, kind) in [("ymin", "wall"), ("zmin", "empty")] {
        let text = format!(
            "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
             contact {{ restitution 0.8; friction 0.1; }} coupling {{ forces (); }}
             injection {{ patch {patch}; rate 1e3; velocity (0 0 0); }}"
        );
        let s = rust_dem::config::Settings::parse(&text, "test/demProperties").unwrap();
        let mut w = World::new(s, Vec3::zeros(), std::path::Path::new("/tmp")).unwrap();
        let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1], ["patch", "patch", "wall", "wall", "empty", "empty"]);
        let e = w.set_mesh(mesh).expect_err("injection through a wall accepted").to_string();
        assert!(e.contains(&format!("patch '{patch}' is of type {kind}")) && e.contains("inlet"), "{e}");
    }
    let mut w = world("patch xmin; rate 1e3; velocity (0 0 0);");
    w.evolve(1e-4).unwrap();
}

/// An injection region with no point in the mesh (outside the domain) is
/// refused when the mesh is set, with the mesh's bounds; one inside is not.
#[test]
fn an_injection_region_outside_the_mesh_is_refused() {
    let text = |region: &str| {
        format!(
            "particles {{ diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }}
             contact {{ restitution 0.8; friction 0.1; }} coupling {{ forces (); }}
             injection {{ region {region}; rate 1e3; velocity (0 0 0); }}"
        )
    };
    let mesh = || FoamMesh::block(Vec3::zeros(), Vec3::new(4e-3, 4e-3, 1.2e-3), [4, 4, 1], ["patch", "patch", "wall", "wall", "empty", "empty"]);
    let s = rust_dem::config::Settings::parse(&text("((0.01 0.01 0) (0.02 0.02 0.001))"), "test/demProperties").unwrap();
    let mut w = World::new(s, Vec3::zeros(), std::path::Path::new("/tmp")).unwrap();
    let e = w.set_mesh(mesh()).expect_err("a region outside the mesh accepted").to_string();
    assert!(e.contains("region") && e.contains("no point inside the mesh"), "{e}");
    let s = rust_dem::config::Settings::parse(&text("((0.001 0.001 0) (0.003 0.003 0.0012))"), "test/demProperties").unwrap();
    let mut w = World::new(s, Vec3::zeros(), std::path::Path::new("/tmp")).unwrap();
    w.set_mesh(mesh()).unwrap();
}
