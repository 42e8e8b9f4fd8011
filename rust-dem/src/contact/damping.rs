//! Normal damping calibrated to the requested coefficient of restitution.
//!
//! With damping gamma_n = c sqrt(S m*) (S the contact stiffness, S_n = 2 E*
//! sqrt(R* delta) for Hertz, k for the linear model), the restitution of a
//! collision depends on c alone, not on the impact speed: in units where the
//! impact speed is 1, the overlap obeys
//!
//!   Hertz:  x'' = -x^(3/2) - c sqrt(3/2) x^(1/4) x'
//!   linear: x'' = -x - c x'
//!
//! with the net force never allowed to pull (a separating contact does not
//! stick through damping). The usual closed form c = -2 sqrt(5/6) beta(e) is
//! only approximate for Hertz with that cut-off (at e = 0.3 it gives 0.40), so
//! here c(e) is found by integrating these equations once at set-up and
//! inverting the monotone map e(c) by interpolation.

use std::f64::consts::PI;
use std::sync::OnceLock;

/// Which elastic law the damping goes with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Elastic {
    /// Hertz: F = 4/3 E* sqrt(R*) delta^(3/2).
    Hertz,
    /// Linear spring: F = k delta.
    Linear,
}

/// The closed-form damping coefficient c = -2 sqrt(5/6) beta(e), beta = ln e /
/// sqrt(ln^2 e + pi^2) (used for the tangential damping).
pub fn damping_closed_form(e: f64) -> f64 {
    let l = e.ln();
    -2.0 * (5.0f64 / 6.0).sqrt() * l / (l * l + PI * PI).sqrt()
}

/// Damping table of an elastic law, built once per process.
pub fn table(law: Elastic) -> &'static DampingTable {
    static HERTZ: OnceLock<DampingTable> = OnceLock::new();
    static LINEAR: OnceLock<DampingTable> = OnceLock::new();
    match law {
        Elastic::Hertz => HERTZ.get_or_init(|| DampingTable::new(Elastic::Hertz)),
        Elastic::Linear => LINEAR.get_or_init(|| DampingTable::new(Elastic::Linear)),
    }
}

/// Restitution of one dimensionless collision with damping coefficient `c`
/// (RK4, 1000 steps per unit time: converged to ~1e-6 in e).
pub fn restitution_of(c: f64, law: Elastic) -> f64 {
    let accel = |x: f64, v: f64| -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let f = match law {
            Elastic::Hertz => -x * x.sqrt() - c * 1.5f64.sqrt() * x.sqrt().sqrt() * v,
            Elastic::Linear => -x - c * v,
        };
        // Repulsive only: the damping may not make the contact pull.
        f.min(0.0)
    };
    let h = 1e-3;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    for _ in 0..100_000 {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if x <= 0.0 {
            break;
        }
    }
    (-v).max(0.0)
}

/// Table of the map e -> c for one elastic law.
#[derive(Debug, Clone)]
pub struct DampingTable {
    /// Restitution at the nodes, increasing.
    e: Vec<f64>,
    /// Damping coefficient at the nodes, decreasing.
    c: Vec<f64>,
}

impl DampingTable {
    /// Tabulate e(c) on a grid of c fine where e changes fast.
    pub fn new(law: Elastic) -> DampingTable {
        // c from 0 (e = 1) to strong damping; a power grid puts more nodes at
        // small c, where e is close to 1 and changes fastest with c.
        let n = 160;
        let c_max = 12.0;
        let mut e = Vec::with_capacity(n + 1);
        let mut c = Vec::with_capacity(n + 1);
        for k in (0..=n).rev() {
            let s = k as f64 / n as f64;
            let ck = c_max * s * s;
            c.push(ck);
            e.push(restitution_of(ck, law));
        }
        DampingTable { e, c }
    }

    /// Lowest restitution the table reaches.
    pub fn min_restitution(&self) -> f64 {
        self.e[0]
    }

    /// Damping coefficient c giving restitution `e` (clamped to the table).
    /// Between nodes the map is interpolated linearly.
    pub fn coefficient(&self, e: f64) -> f64 {
        if e >= 1.0 {
            return 0.0;
        }
        if e <= self.e[0] {
            return self.c[0];
        }
        let k = self.e.partition_point(|&x| x < e).clamp(1, self.e.len() - 1);
        let (e0, e1, c0, c1) = (self.e[k - 1], self.e[k], self.c[k - 1], self.c[k]);
        if e1 - e0 <= 0.0 {
            return c0;
        }
        c0 + (c1 - c0) * (e - e0) / (e1 - e0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_law_matches_the_closed_form_without_the_cut_off_effect_at_small_damping() {
        // Linear spring-dashpot: e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta = c/2,
        // exact while the net force stays repulsive; the cut-off changes e by
        // a few 1e-3 at zeta = 0.05.
        let c = 0.1;
        let zeta: f64 = c / 2.0;
        let closed = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        let got = restitution_of(c, Elastic::Linear);
        assert!((got - closed).abs() < 5e-3, "{got} vs {closed}");
        assert!((restitution_of(0.0, Elastic::Hertz) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn table_inverts_the_map_to_better_than_0_2_percent() {
        for law in [Elastic::Hertz, Elastic::Linear] {
            let t = DampingTable::new(law);
            for e in [0.1, 0.2, 0.3, 0.5, 0.63, 0.8, 0.9, 0.95, 0.99] {
                let got = restitution_of(t.coefficient(e), law);
                assert!((got / e - 1.0).abs() < 2e-3, "{law:?}: e {e} -> {got}");
            }
        }
    }
}
