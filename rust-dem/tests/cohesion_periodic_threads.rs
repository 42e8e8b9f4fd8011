//! Physics and robustness tests of the constant-cohesion contact law
//! (physics.md sections 3-4), the periodic boundary, thread-count
//! independence, restart equality, the stability-limit error and the
//! non-finite-state guard.
//!
//! Material throughout: the paper's ice, r = 200 um, rho = 916 kg/m^3,
//! E = 0.1 MPa, nu = 0.36, gamma_ice = 0.541 J/m^2 (physics.md sections 3, 6).
//!
//! Run with `cargo test --release --test cohesion_periodic_threads -- --nocapture`
//! to see the measured values.

use rust_dem::config::Settings;
use rust_dem::geometry::mesh::FoamMesh;
use rust_dem::{DemError, Vec3, World};
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------- material

const R: f64 = 2e-4;
const RHO: f64 = 916.0;
const E: f64 = 1e5;
const NU: f64 = 0.36;
const GAMMA: f64 = 0.541;
/// Glass, the library's default wall material (config.rs).
const E_WALL: f64 = 6.3e10;
const NU_WALL: f64 = 0.23;

fn mass() -> f64 {
    RHO * 4.0 / 3.0 * PI * R * R * R
}

/// E* of a particle-particle contact, E / (2 (1 - nu^2)).
fn e_star_pp() -> f64 {
    E / (2.0 * (1.0 - NU * NU))
}

/// E* of a particle-wall contact.
fn e_star_pw() -> f64 {
    1.0 / ((1.0 - NU * NU) / E + (1.0 - NU_WALL * NU_WALL) / E_WALL)
}

/// Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766) (physics.md section 4).
fn rayleigh_time() -> f64 {
    let g = E / (2.0 * (1.0 + NU));
    PI * R * (RHO / g).sqrt() / (0.1631 * NU + 0.8766)
}

/// Cohesion force F_C = 1.5 pi gamma R_c.
fn f_c(r_c: f64) -> f64 {
    1.5 * PI * GAMMA * r_c
}

/// Overlap where Hertz balances the cohesion: 4/3 E* sqrt(R*) delta^(3/2) = F_C.
fn delta_eq(e_star: f64, r_eff: f64, fc: f64) -> f64 {
    (fc / (4.0 / 3.0 * e_star * r_eff.sqrt())).powf(2.0 / 3.0)
}

// ------------------------------------------------------------ scene set-up

/// demProperties text of the ice with constant cohesion. `extra_contact` goes
/// into the contact dictionary, `tail` after it (timeStep, periodic, threads).
fn dict(restitution: f64, friction: f64, extra_contact: &str, tail: &str) -> String {
    format!(
        "particles {{ diameter {d:e}; density {RHO}; youngsModulus {E:e}; poissonsRatio {NU}; }}
         contact {{ restitution {restitution}; friction {friction}; cohesionModel constant;
                    cohesionEnergy {GAMMA}; overlapWarning 5; {extra_contact} }}
         output {{ vtk false; }}
         coupling {{ forces (); }}
         {tail}",
        d = 2.0 * R
    )
}

fn world(text: &str, gravity: Vec3, mesh: FoamMesh) -> World {
    let s = Settings::parse(text, "test/demProperties").unwrap();
    let mut w = World::new(s, gravity, Path::new("/tmp")).unwrap();
    w.set_mesh(mesh).unwrap();
    w
}

/// Index of particle `id` (the order changes at neighbour-list rebuilds).
fn idx(w: &World, id: u64) -> usize {
    w.particles.id.iter().position(|&k| k == id).expect("particle present")
}

/// An open box without walls (all patches `empty`), not periodic.
fn open_box(half: f64) -> FoamMesh {
    FoamMesh::block(Vec3::repeat(-half), Vec3::repeat(half), [4, 4, 4], ["empty"; 6])
}

fn all_finite(w: &World) -> bool {
    let p = &w.particles;
    p.pos.iter().chain(&p.vel).chain(&p.omega).all(|v| v.iter().all(|x| x.is_finite()))
}

/// Small deterministic generator (SplitMix64) for jittered initial positions.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

/// The settling box of tests 4, 5 and 7: 3.2 mm wide (walls), 12 mm high
/// (walls), periodic through the 1.2 mm thickness (z).
const BOX: [f64; 3] = [3.2e-3, 12e-3, 1.2e-3];

fn settling_mesh() -> FoamMesh {
    FoamMesh::block(Vec3::zeros(), Vec3::new(BOX[0], BOX[1], BOX[2]), [4, 12, 1], ["wall", "wall", "wall", "wall", "empty", "empty"])
}

/// 7 x 22 x 2 = 308 particles on a jittered lattice of spacing 0.45 mm (no
/// initial contacts), random velocities up to 0.1 m/s per component.
fn fill_settling(w: &mut World, seed: u64) -> Vec<u64> {
    let mut rng = Rng(seed);
    let s = 0.45e-3;
    let mut ids = Vec::new();
    for j in 0..22 {
        for k in 0..2 {
            for i in 0..7 {
                let x = Vec3::new(
                    R + 0.05e-3 + i as f64 * s + 0.02e-3 * rng.sym(),
                    0.3e-3 + j as f64 * s + 0.02e-3 * rng.sym(),
                    0.3e-3 + k as f64 * 0.6e-3 + 0.02e-3 * rng.sym(),
                );
                let v = Vec3::new(rng.sym(), rng.sym(), rng.sym()) * 0.1;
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

// ------------------------------------------------------------------ test 1

/// Run two touching spheres (or one sphere touching the `ymin` wall) without
/// gravity until the damped oscillation has died out; returns (final overlap,
/// largest overlap during the run, final speed).
fn settle(radius_keyword: &str, wall: bool) -> (f64, f64, f64) {
    let text = dict(0.8, 0.1, &format!("cohesionRadius {radius_keyword};"), "timeStep { rayleighFraction 0.2; }");
    let half = 2e-3;
    let mesh = if wall {
        FoamMesh::block(Vec3::repeat(-half), Vec3::repeat(half), [4, 4, 4], ["empty", "empty", "wall", "empty", "empty", "empty"])
    } else {
        open_box(half)
    };
    let mut w = world(&text, Vec3::zeros(), mesh);
    // Start just touching (overlap 1 nm), at rest.
    let ids: Vec<u64> = if wall {
        vec![w.add_particle(Vec3::new(0.0, -half + R - 1e-9, 0.0), Vec3::zeros()).unwrap()]
    } else {
        vec![
            w.add_particle(Vec3::new(-R + 0.5e-9, 0.0, 0.0), Vec3::zeros()).unwrap(),
            w.add_particle(Vec3::new(R - 0.5e-9, 0.0, 0.0), Vec3::zeros()).unwrap(),
        ]
    };
    let overlap = |w: &World| -> f64 {
        if wall {
            R - (w.particles.pos[idx(w, ids[0])].y + half)
        } else {
            2.0 * R - (w.particles.pos[idx(w, ids[0])] - w.particles.pos[idx(w, ids[1])]).norm()
        }
    };
    let mut max_overlap: f64 = 0.0;
    // 60 ms: about 100 decay times of the e = 0.8 oscillation in the well (see test doc).
    for _ in 0..120 {
        w.evolve(0.5e-3).unwrap();
        assert!(all_finite(&w));
        max_overlap = max_overlap.max(overlap(&w)).max(w.stats.max_overlap_ratio * R);
    }
    let speed = ids.iter().map(|&id| w.particles.vel[idx(&w, id)].norm()).fold(0.0, f64::max);
    (overlap(&w), max_overlap, speed)
}

/// Test 1: a cohesive pair (and a sphere on a wall) at rest, no gravity,
/// settles where Hertz repulsion balances the constant cohesion:
///
///   4/3 E* sqrt(R*) delta^(3/2) = F_C = 1.5 pi gamma R_c,
///
/// pair: E* = E / (2 (1 - nu^2)), R* = r/2; wall: E* from ice and glass, R* = r;
/// R_c = r (`cohesionRadius particle`, the paper's) or R* (`effective`).
/// For the paper's ice the overlap is 38 % (pair, R_c = r), 24 % (pair,
/// R_c = R*) and 19 % (wall) of the radius.
///
/// Tolerance 1e-6 relative (tighter than the 1e-3 one might expect). At rest the damping
/// force vanishes and velocity Verlet has the exact static equilibrium of
/// the force law whatever the step, so the only error is the residual
/// oscillation. Linearised in the well the stiffness is S_n = 2 E* sqrt(R*
/// delta) and the damping ratio c/2 ~ 0.065 for e = 0.8, i.e. a decay time
/// ~0.6 ms (pair, R_c = r); 60 ms is ~100 decay times, so the residual is far
/// below 1e-6 (measured 1e-15). The run starting from touching overshoots
/// to at most 2.5^(2/3) = 1.84 times delta_eq (energy balance without
/// damping; measured 1.68 with e = 0.8, i.e. 64 % of the radius for the
/// pair with R_c = r): it must stay finite and below the radius.
#[test]
fn cohesive_pair_at_rest_settles_at_the_hertz_cohesion_balance() {
    for (keyword, wall) in [("particle", false), ("effective", false), ("particle", true), ("effective", true)] {
        let (e_star, r_eff) = if wall { (e_star_pw(), R) } else { (e_star_pp(), 0.5 * R) };
        let r_c = if keyword == "effective" { r_eff } else { R };
        let want = delta_eq(e_star, r_eff, f_c(r_c));
        let (got, max, speed) = settle(keyword, wall);
        println!(
            "test 1 [{} cohesionRadius {keyword}]: overlap {got:.9e} m = {:.4} r, closed form {want:.9e} m, rel. error {:.2e}; \
             largest overlap {:.3} r (overshoot {:.3} x), final speed {speed:.1e} m/s",
            if wall { "wall" } else { "pair" },
            got / R,
            (got / want - 1.0).abs(),
            max / R,
            max / want
        );
        assert!((got / want - 1.0).abs() < 1e-6, "{keyword} wall={wall}: overlap {got:e} vs closed form {want:e}");
        assert!(max < R, "overshoot beyond the radius: {max:e}");
        assert!(speed < 1e-9, "not at rest: {speed:e} m/s");
    }
}

// ------------------------------------------------------------------ test 2

/// Dimensionless damping coefficient c of the Hertz dashpot gamma_n = c
/// One classical Runge-Kutta step of x' = v, v' = acc(x, v).
fn rk4(x: f64, v: f64, h: f64, acc: &dyn Fn(f64, f64) -> f64) -> (f64, f64) {
    let (k1x, k1v) = (v, acc(x, v));
    let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
    let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
    let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
    (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v))
}

/// sqrt(S_n m*) giving restitution `e` without cohesion, found here
/// independently of the library: x'' = -x^(3/2) - c sqrt(3/2) x^(1/4) x'
/// (repulsive part clamped at zero), x(0) = 0, x'(0) = 1, e = -x'(exit).
fn damping_for(e: f64) -> f64 {
    let rest = |c: f64| -> f64 {
        let acc = |x: f64, v: f64| if x <= 0.0 { 0.0 } else { -(x.powf(1.5) + c * 1.5f64.sqrt() * x.powf(0.25) * v).max(0.0) };
        let (mut x, mut v, h) = (0.0f64, 1.0f64, 2e-4);
        for _ in 0..200_000 {
            (x, v) = rk4(x, v, h, &acc);
            if x <= 0.0 {
                break;
            }
        }
        -v
    };
    let (mut lo, mut hi) = (0.0, 5.0);
    for _ in 0..50 {
        let m = 0.5 * (lo + hi);
        if rest(m) > e { lo = m } else { hi = m }
    }
    0.5 * (lo + hi)
}

/// Cohesive collision in units delta_eq (length) and tau = sqrt(m* delta_eq /
/// F_C) (time): x'' = 1 - max(x^(3/2) + c sqrt(3/2) x^(1/4) x', 0), x(0) = 0,
/// x'(0) = u. Returns the exit speed, or None if the pair sticks (energy
/// E = x'^2/2 + 2/5 x^(5/2) - x becomes negative: the motion only dissipates,
/// so it can never leave the well again).
fn cohesive_reference(u: f64, c: f64) -> Option<f64> {
    let acc = |x: f64, v: f64| if x <= 0.0 { 1.0 } else { 1.0 - (x.powf(1.5) + c * 1.5f64.sqrt() * x.powf(0.25) * v).max(0.0) };
    let (mut x, mut v, h) = (0.0f64, u, 2e-4);
    for _ in 0..2_000_000 {
        (x, v) = rk4(x, v, h, &acc);
        if x <= 0.0 {
            return Some(-v);
        }
        if 0.5 * v * v + 0.4 * x.powf(2.5) - x < -1e-9 {
            return None;
        }
    }
    panic!("reference collision undecided");
}

/// Critical dimensionless impact speed u* of the reference (bisection).
fn reference_u_crit(c: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 5.0);
    assert!(cohesive_reference(hi, c).is_some());
    for _ in 0..40 {
        let m = 0.5 * (lo + hi);
        if cohesive_reference(m, c).is_some() { hi = m } else { lo = m }
    }
    0.5 * (lo + hi)
}

/// Head-on pair collision in the DEM at relative speed `v`, starting `gap`
/// apart; `tail` sets the step. Returns the relative speed after separation,
/// or None if still in contact after `t_max`.
fn dem_pair(v: f64, gap: f64, tail: &str, t_max: f64) -> Option<f64> {
    let text = dict(0.8, 0.1, "", tail);
    let mut w = world(&text, Vec3::zeros(), open_box(20e-3));
    let a = w.add_particle(Vec3::new(-R - 0.5 * gap, 0.0, 0.0), Vec3::new(0.5 * v, 0.0, 0.0)).unwrap();
    let b = w.add_particle(Vec3::new(R + 0.5 * gap, 0.0, 0.0), Vec3::new(-0.5 * v, 0.0, 0.0)).unwrap();
    let dt = w.dem_dt;
    let mut touched = false;
    while w.time < t_max {
        w.evolve(dt).unwrap();
        let (i, j) = (idx(&w, a), idx(&w, b));
        let d = (w.particles.pos[j] - w.particles.pos[i]).norm();
        if d < 2.0 * R {
            touched = true;
        } else if touched {
            return Some((w.particles.vel[j] - w.particles.vel[i]).x);
        }
    }
    assert!(touched, "never touched");
    None
}

/// DEM critical speed by bisection between `lo` (sticks) and `hi` (rebounds).
fn dem_v_crit(mut lo: f64, mut hi: f64, gap_steps: f64, tail: &str, dt: f64) -> f64 {
    assert!(dem_pair(lo, gap_steps * lo * dt, tail, 5e-3).is_none());
    assert!(dem_pair(hi, gap_steps * hi * dt, tail, 5e-3).is_some());
    for _ in 0..14 {
        let m = 0.5 * (lo + hi);
        if dem_pair(m, gap_steps * m * dt, tail, 5e-3).is_some() { hi = m } else { lo = m }
    }
    0.5 * (lo + hi)
}

/// Test 2: sticking against rebound of a head-on cohesive ice pair (R_c = r,
/// e = 0.8).
///
/// Derivation. In the overlap delta the pair obeys
///   m* delta'' = F_C - max(K delta^(3/2) + c sqrt(S_n m*) delta', 0),
///   K = 4/3 E* sqrt(R*), S_n = 3/2 K delta^(1/2).
/// The constant cohesion does the work +F_C delta_max while loading and
/// -F_C delta_max while unloading: on its own it is conservative (potential
/// -F_C delta inside the contact), so without damping the pair would always
/// separate at its impact speed. Sticking is due to the damping: the pair
/// sticks if the damping loss of the first loading-unloading cycle is at
/// least the impact energy 1/2 m* v^2, i.e. if the energy
/// 1/2 m* delta'^2 + 2/5 K delta^(5/2) - F_C delta is negative when the
/// pair would return to delta = 0 (the well has depth 3/5 F_C delta_eq;
/// energy only decreases, so a bound pair never leaves).
/// Scaling delta by delta_eq and time by tau = sqrt(m* delta_eq / F_C) gives
/// x'' = 1 - max(x^(3/2) + c sqrt(3/2) x^(1/4) x', 0), x'(0) = u = v tau /
/// delta_eq: the critical u* depends on c (i.e. on e) alone, and
///
///   v_crit = u*(e) sqrt(F_C delta_eq / m*).
///
/// A first estimate treats the motion about the bottom of the well as a
/// collision of restitution e: rebound energy e^2 (1/2 m* v^2 + W) - W,
/// W = 3/5 F_C delta_eq, so u*^2 = 6/5 (1 - e^2) / e^2, u* = 0.82 for e = 0.8.
/// The reference u* is found by bisection on the ODE (RK4, step 2e-4 tau),
/// with c found independently from e; it gives u* = 1.195, v_crit = 1.90 m/s
/// (the first estimate is 31 % low: the damping, ~ delta^(1/4), loses more
/// deep in the well than the estimate assumes).
///
/// Checks:
/// (a) at a fine DEM step (T_R / 200, ~500 steps per contact) v_crit is within
///     0.5 % of the reference (measured +0.06 %), and the rebound speed at
///     2 v_crit within 0.5 % (measured 0.03 %);
/// (b) at the production step (20 % T_R) v_crit depends on where in the step
///     the contact starts. The pair starts (2 + phase) v dt apart, so the
///     first overlap is (1 - phase) v dt. The constant force is switched on
///     at the first step with overlap, so the cohesion work is off by up to
///     F_C v dt, as large as the impact energy 1/2 m* v^2 here: a first-order
///     error in dt. Measured over the phases 0.05, 0.15, ..., 0.95:
///     +15.2 % ... -16.4 % (-18.3 % at phase 0.99, +16.6 % at 0.01; the
///     spread is about ±6 % at 10 % T_R and ±3 % at 5 % T_R, i.e. ~ dt).
///     Each phase must be within 20 % and their mean within 5 % (measured
///     +0.65 %); a fixed phase is monotone in v (stuck below, rebound
///     above), checked by the bisection brackets;
/// (c) at 0.5 v_crit the pair stays stuck for 50 ms at delta_eq (to 1e-6, as
///     in test 1), at 2 v_crit it rebounds.
#[test]
fn sticking_below_and_rebound_above_the_critical_speed() {
    let c = damping_for(0.8);
    let lib_c = rust_dem::contact::table(rust_dem::contact::damping::Elastic::Hertz).coefficient(0.8);
    let u_star = reference_u_crit(c);
    let m_eff = 0.5 * mass();
    let fc = f_c(R);
    let d_eq = delta_eq(e_star_pp(), 0.5 * R, fc);
    let v_scale = (fc * d_eq / m_eff).sqrt();
    let v_ref = u_star * v_scale;
    println!("test 2: c(e = 0.8) = {c:.5} (library table {lib_c:.5}); u* = {u_star:.5} (first estimate 0.822); v_crit reference = {v_ref:.5} m/s");
    assert!((u_star - 1.195).abs() < 0.01, "reference u* = {u_star}");

    // (a) fine step.
    let dt_fine = rayleigh_time() / 200.0;
    let fine = format!("timeStep {{ deltaT {dt_fine:e}; }}");
    let v_fine = dem_v_crit(0.9 * v_ref, 1.1 * v_ref, 0.5, &fine, dt_fine);
    let out_fine = dem_pair(2.0 * v_ref, 1e-7, &fine, 10e-3).expect("rebounds");
    let out_ref = cohesive_reference(2.0 * u_star, c).unwrap() * v_scale;
    println!(
        "test 2: DEM at T_R/200: v_crit {v_fine:.5} m/s ({:+.3} %), rebound at 2 v_crit {out_fine:.5} m/s vs reference {out_ref:.5} ({:+.3} %)",
        100.0 * (v_fine / v_ref - 1.0),
        100.0 * (out_fine / out_ref - 1.0)
    );
    assert!((v_fine / v_ref - 1.0).abs() < 5e-3);
    assert!((out_fine / out_ref - 1.0).abs() < 5e-3);

    // (b) production step, ten phases of the first contact step.
    let prod = "timeStep { rayleighFraction 0.2; }";
    let dt = 0.2 * rayleigh_time();
    let dev: Vec<f64> = (0..10)
        .map(|k| dem_v_crit(0.7 * v_ref, 1.3 * v_ref, 2.0 + 0.1 * (k as f64 + 0.5), prod, dt) / v_ref - 1.0)
        .collect();
    let mean = dev.iter().sum::<f64>() / dev.len() as f64;
    println!(
        "test 2: DEM at 0.2 T_R: v_crit - v_ref by entry phase 0.05..0.95: {} %; mean {:+.2} %",
        dev.iter().map(|d| format!("{:+.1}", 100.0 * d)).collect::<Vec<_>>().join(" "),
        100.0 * mean
    );
    assert!(dev.iter().all(|d| d.abs() < 0.2), "{dev:?}");
    assert!(mean.abs() < 0.05, "mean deviation {mean}");

    // (c) well below and well above.
    let text = dict(0.8, 0.1, "", prod);
    let mut w = world(&text, Vec3::zeros(), open_box(20e-3));
    let a = w.add_particle(Vec3::new(-R - 0.5e-6, 0.0, 0.0), Vec3::new(0.25 * v_ref, 0.0, 0.0)).unwrap();
    let b = w.add_particle(Vec3::new(R + 0.5e-6, 0.0, 0.0), Vec3::new(-0.25 * v_ref, 0.0, 0.0)).unwrap();
    for _ in 0..100 {
        w.evolve(0.5e-3).unwrap();
        let d = (w.particles.pos[idx(&w, b)] - w.particles.pos[idx(&w, a)]).norm();
        assert!(d < 2.0 * R, "separated at 0.5 v_crit, t = {}", w.time);
    }
    let d = 2.0 * R - (w.particles.pos[idx(&w, b)] - w.particles.pos[idx(&w, a)]).norm();
    assert!((d / d_eq - 1.0).abs() < 1e-6, "stuck pair at {d:e}, delta_eq {d_eq:e}");
    let fast = dem_pair(2.0 * v_ref, 1e-6, prod, 50e-3);
    println!("test 2: at 2 v_crit, 0.2 T_R: rebound speed {fast:?} m/s (reference {out_ref:.5})");
    assert!(fast.is_some_and(|v| v > 0.0), "stuck at 2 v_crit");
}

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
    let mesh = || FoamMesh::block(Vec3::zeros(), Vec3::new(4e-3, 4e-3, lz), [4, 4, 1], ["wall", "wall", "wall", "wall", "empty", "empty"]);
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
    let dir = std::env::temp_dir().join(format!("rust_dem_cohesion_restart_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut w = settling_world(2);
    for _ in 0..15 {
        w.evolve(0.5e-3).unwrap();
    }
    rust_dem::io::write_state(&w, &dir).unwrap();
    let contacts_at_write = w.stats.contacts;
    for _ in 0..15 {
        w.evolve(0.5e-3).unwrap();
    }

    let mut w2 = world(&settling_dict(1), Vec3::new(0.0, -9.81, 0.0), settling_mesh());
    rust_dem::io::read_state(&mut w2, &dir).unwrap();
    for _ in 0..15 {
        w2.evolve(0.5e-3).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("test 5: contacts at the write {contacts_at_write}, at the end {}", w.stats.contacts);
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
    let dir = std::env::temp_dir().join(format!("rust_dem_old_state_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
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
    let _ = std::fs::remove_dir_all(&dir);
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

// ------------------------------------------------------------------ test 6

/// Test 6: a DEM step above the stability limit is refused by World::new
/// with a message that states the limit, the Rayleigh time T_R = 106.0 us of
/// the ice (physics.md section 4). Target: some number in the message equals
/// T_R to 1e-6 relative (the limit printed with at least 6 digits), the
/// error is an input error, and a step just below the limit is accepted.
#[test]
fn step_above_the_rayleigh_time_is_an_error_stating_the_limit() {
    let tr = rayleigh_time();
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
    let well = 0.6 * f_c(R) * delta_eq(e_star_pp(), 0.5 * R, f_c(R));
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

