//! scratch
use rust_dem::{World, Vec3, config::Settings, mesh::FoamMesh};
use std::f64::consts::PI;

const R: f64 = 2e-4;
const RHO: f64 = 916.0;
const E_P: f64 = 1e7;
const NU_P: f64 = 0.3;
const E_W: f64 = 6.3e10;
const NU_W: f64 = 0.23;

fn mass() -> f64 { RHO * 4.0 / 3.0 * PI * R * R * R }
fn e_star_pp() -> f64 { E_P / (2.0 * (1.0 - NU_P * NU_P)) }
fn e_star_pw() -> f64 { 1.0 / ((1.0 - NU_P * NU_P) / E_P + (1.0 - NU_W * NU_W) / E_W) }
const HERTZ_T: f64 = 2.868;
fn hertz_tc(m: f64, r: f64, e: f64, v: f64) -> f64 { HERTZ_T * (m * m / (r * e * e * v)).powf(0.2) }

fn world(contact: &str, dt: f64, extra: &str, g: Vec3, mesh: FoamMesh) -> World {
    let text = format!(
        "particles {{ diameter {d:e}; density {RHO}; youngsModulus {E_P:e}; poissonsRatio {NU_P}; }}
         walls {{ youngsModulus {E_W:e}; poissonsRatio {NU_W}; }}
         contact {{ {contact} }}
         timeStep {{ deltaT {dt:e}; }}
         coupling {{ forces (); voidFractionModel centre; }}
         output {{ vtk off; }}
         threads 1;
         {extra}",
        d = 2.0 * R
    );
    let s = Settings::parse(&text, "test/demProperties").unwrap();
    let mut w = World::new(s, g, std::path::Path::new("/tmp")).unwrap();
    w.set_mesh(mesh).unwrap();
    w
}

fn idx(w: &World, id: u64) -> usize { w.particles.id.iter().position(|&x| x == id).unwrap() }

struct Collision { e: f64, tc: f64, max_overlap: f64, steps: usize }

/// Head-on collision along x; returns measured restitution and duration.
fn pp_collision(contact: &str, dt: f64, v: f64) -> Collision { pp_collision_ph(contact, dt, v, 0.0) }
fn pp_collision_ph(contact: &str, dt: f64, v: f64, ph: f64) -> Collision {
    let l = 2e-3;
    let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(l, l, l), [1, 1, 1], ["empty"; 6]);
    let mut w = world(contact, dt, "", Vec3::zeros(), mesh);
    let c = Vec3::repeat(0.5 * l);
    let gap0 = (2.0 + ph) * v * dt;
    let a = w.add_particle(c - Vec3::x() * (R + 0.5 * gap0), Vec3::x() * (0.5 * v)).unwrap();
    let b = w.add_particle(c + Vec3::x() * (R + 0.5 * gap0), -Vec3::x() * (0.5 * v)).unwrap();
    let gap = |w: &World| (w.particles.pos[idx(w, b)] - w.particles.pos[idx(w, a)]).norm() - 2.0 * R;
    let (mut t0, mut t1) = (None, None);
    let mut g_prev = gap(&w);
    let mut t = 0.0;
    let mut max_ov: f64 = 0.0;
    let mut steps = 0;
    while t1.is_none() {
        w.evolve(dt).unwrap();
        steps += 1;
        assert!(steps < 1_000_000);
        let g = gap(&w);
        max_ov = max_ov.max(-g);
        if t0.is_none() && g < 0.0 {
            t0 = Some(t + dt * g_prev / (g_prev - g));
        } else if t0.is_some() && g >= 0.0 {
            t1 = Some(t + dt * g_prev / (g_prev - g));
        }
        g_prev = g;
        t += dt;
    }
    let va = w.particles.vel[idx(&w, a)].x;
    let vb = w.particles.vel[idx(&w, b)].x;
    Collision { e: (vb - va) / v, tc: t1.unwrap() - t0.unwrap(), max_overlap: max_ov, steps }
}

/// Normal impact on the zmin wall at (fx L, fy L).
fn pw_collision(contact: &str, dt: f64, v: f64, fx: f64, fy: f64, n: usize) -> Collision {
    let l = 2e-3;
    let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(l, l, l), [n, n, 1], ["empty", "empty", "empty", "empty", "wall", "empty"]);
    let mut w = world(contact, dt, "", Vec3::zeros(), mesh);
    let gap0 = 2.0 * v * dt;
    let a = w.add_particle(Vec3::new(fx * l, fy * l, R + gap0), -Vec3::z() * v).unwrap();
    let gap = |w: &World| w.particles.pos[idx(w, a)].z - R;
    let (mut t0, mut t1) = (None, None);
    let mut g_prev = gap(&w);
    let mut t = 0.0;
    let mut max_ov: f64 = 0.0;
    let mut steps = 0;
    while t1.is_none() {
        w.evolve(dt).unwrap();
        steps += 1;
        assert!(steps < 1_000_000);
        let g = gap(&w);
        max_ov = max_ov.max(-g);
        if t0.is_none() && g < 0.0 {
            t0 = Some(t + dt * g_prev / (g_prev - g));
        } else if t0.is_some() && g >= 0.0 {
            t1 = Some(t + dt * g_prev / (g_prev - g));
        }
        g_prev = g;
        t += dt;
    }
    let va = w.particles.vel[idx(&w, a)].z;
    Collision { e: va / v, tc: t1.unwrap() - t0.unwrap(), max_overlap: max_ov, steps }
}

fn oblique(f: f64, e: f64, vn: f64, vt: f64, frac: f64) -> (f64, f64, f64, f64) { oblique_x(f, e, vn, vt, frac, "") }
fn oblique_x(f: f64, e: f64, vn: f64, vt: f64, frac: f64, x: &str) -> (f64, f64, f64, f64) {
    let l = 2e-3;
    let m = mass();
    let tc = hertz_tc(m, R, e_star_pw(), vn);
    let dt = tc / frac;
    let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(l, l, l), [1, 1, 1], ["empty", "empty", "empty", "empty", "wall", "empty"]);
    let mut w = world(&format!("restitution {e}; friction {f}; {x}"), dt, "", Vec3::zeros(), mesh);
    let a = w.add_particle(Vec3::new(0.3 * l, 0.7 * l, R + 2.5 * vn * dt), Vec3::new(vt, 0.0, -vn)).unwrap();
    let mut started = false;
    for _ in 0..100000 {
        w.evolve(dt).unwrap();
        let i = idx(&w, a);
        if w.particles.pos[i].z < R { started = true; }
        if started && w.particles.pos[i].z >= R { break; }
    }
    let i = idx(&w, a);
    let p = &w.particles;
    (p.vel[i].z / vn, p.vel[i].x, p.omega[i].y, p.omega[i].norm() - p.omega[i].y.abs())
}

fn g_vec(theta_deg: f64) -> Vec3 { let t = theta_deg.to_radians(); Vec3::new(9.81 * t.sin(), 0.0, -9.81 * t.cos()) }

#[test]
fn explore() {
    let m = mass();
    for nx in [8usize] {
        let g = Vec3::new(0.0, 0.0, -9.81);
        let l = 2e-3;
        let mesh = FoamMesh::block(Vec3::zeros(), Vec3::new(l, l, l), [nx, 1, 1], ["empty", "empty", "empty", "empty", "wall", "empty"]);
        let dt = 2e-6;
        let mut w = world("restitution 0.5; friction 0.5;", dt, "periodic (x);", g, mesh);
        let d_eq = (3.0 * m * 9.81 / (4.0 * e_star_pw() * R.sqrt())).powf(2.0 / 3.0);
        let v0 = 0.2;
        let a = w.add_particle(Vec3::new(0.8 * l, 0.7 * l, R - d_eq), Vec3::new(v0, 0.0, 0.0)).unwrap();
        let i = idx(&w, a);
        w.particles.omega[i] = Vec3::new(0.0, v0 / R, 0.0);
        let mut b_prev = 0;
        for k in 0..2500 {
            w.evolve(dt).unwrap();
            let i = idx(&w, a);
            let p = &w.particles;
            if w.stats.contacts != 1 || (k > 0 && w.contacts.builds != b_prev) {
                let slots: Vec<String> = w.contacts.walls[i].iter().map(|s| format!("t{} ov{:.2e} d{:.2}", s.tri, s.overlap, s.hist.damping)).collect();
                b_prev = w.contacts.builds;
                println!("k {k} x {:.5e} z-R {:.4e} fz/mg {:.4} fx {:.3e} c {} b {} | {}", p.pos[i].x, p.pos[i].z - R, p.force[i].z / (m * 9.81) + 1.0, p.force[i].x, w.stats.contacts, w.contacts.builds, slots.join(" "));
            }
        }
    }
}
