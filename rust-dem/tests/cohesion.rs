//! Physics tests of the constant-cohesion contact law (physics.md sections
//! 3-4): a cohesive pair (and a sphere on a wall) at rest settles where Hertz
//! balances the cohesion (test 1), and a head-on pair sticks below and
//! rebounds above the critical speed (test 2).
//!
//! Material throughout: the paper's ice, r = 200 um, rho = 916 kg/m^3,
//! E = 0.1 MPa, nu = 0.36, gamma_ice = 0.541 J/m^2 (physics.md sections 3, 6;
//! common/ice.rs). Tests 1-8 keep the numbers they had in one file
//! (cohesion_periodic_threads.rs): this file has 1-2, periodic.rs 3,
//! settling_bed.rs 4, 5, 5b and 7, step_guards.rs 6 and 8; their
//! documentation refers to one another by these numbers.
//!
//! Run with `cargo test --release --test cohesion -- --nocapture` to see the
//! measured values.

mod common;

use common::ice::{ICE, R, dict, f_c};
use common::{all_finite, cohesive_overlap, cube, idx, open_box, world};
use rust_dem::{Vec3, World};

// ------------------------------------------------------------------ test 1

/// Run two touching spheres (or one sphere touching the `ymin` wall) without
/// gravity until the damped oscillation has died out; returns (final overlap,
/// largest overlap during the run, final speed).
fn settle(radius_keyword: &str, wall: bool) -> (f64, f64, f64) {
    let text = dict(0.8, 0.1, &format!("cohesionRadius {radius_keyword};"), "timeStep { rayleighFraction 0.2; }");
    let half = 2e-3;
    let mesh = if wall {
        cube(half, 4, ["empty", "empty", "wall", "empty", "empty", "empty"])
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
        let (e_star, r_eff) = if wall { (ICE.e_star_glass(), R) } else { (ICE.e_star_pair(), 0.5 * R) };
        let r_c = if keyword == "effective" { r_eff } else { R };
        let want = cohesive_overlap(e_star, r_eff, f_c(r_c));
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

/// One classical Runge-Kutta step of x' = v, v' = acc(x, v).
fn rk4(x: f64, v: f64, h: f64, acc: &dyn Fn(f64, f64) -> f64) -> (f64, f64) {
    let (k1x, k1v) = (v, acc(x, v));
    let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
    let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
    let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
    (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v))
}

/// Dimensionless damping coefficient c of the Hertz dashpot gamma_n = c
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
    let m_eff = 0.5 * ICE.mass();
    let fc = f_c(R);
    let d_eq = cohesive_overlap(ICE.e_star_pair(), 0.5 * R, fc);
    let v_scale = (fc * d_eq / m_eff).sqrt();
    let v_ref = u_star * v_scale;
    println!("test 2: c(e = 0.8) = {c:.5} (library table {lib_c:.5}); u* = {u_star:.5} (first estimate 0.822); v_crit reference = {v_ref:.5} m/s");
    assert!((u_star - 1.195).abs() < 0.01, "reference u* = {u_star}");

    // (a) fine step.
    let dt_fine = ICE.rayleigh_time() / 200.0;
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
    let dt = 0.2 * ICE.rayleigh_time();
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

