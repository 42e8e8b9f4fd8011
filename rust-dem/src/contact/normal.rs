//! Normal elastic law: Hertz (with Mindlin's tangential stiffness) or a
//! linear spring.

/// Elastic normal law with its stiffness parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normal {
    /// Hertz: F = 4/3 E* sqrt(R*) delta^(3/2); Mindlin tangential stiffness
    /// S_t = 8 G* sqrt(R* delta).
    Hertz {
        /// E* [Pa].
        e_star: f64,
        /// G* [Pa].
        g_star: f64,
    },
    /// Linear spring-dashpot: F = k_n delta, tangential k_t.
    Linear {
        /// Normal stiffness [N/m].
        k_n: f64,
        /// Tangential stiffness [N/m].
        k_t: f64,
    },
}

/// The elastic state of one contact.
#[derive(Debug, Clone, Copy)]
pub struct Stiffness {
    /// Elastic normal force [N].
    pub force: f64,
    /// Normal contact stiffness S_n = dF/d(delta) [N/m] (for the damping).
    pub normal: f64,
    /// Tangential stiffness S_t [N/m].
    pub tangential: f64,
}

impl Normal {
    /// sqrt(S_t / S_n): 4 G*/E* for Hertz-Mindlin, k_t/k_n for linear; a
    /// constant of the law.
    pub fn sqrt_stiffness_ratio(&self) -> f64 {
        match *self {
            Normal::Hertz { e_star, g_star } => (4.0 * g_star / e_star).sqrt(),
            Normal::Linear { k_n, k_t } => (k_t / k_n).sqrt(),
        }
    }

    /// Force and stiffnesses at overlap `delta` [m] for the effective
    /// radius `r_eff` [m]. Hertz: a = sqrt(R* delta), S_n = 2 E* a,
    /// F = 2/3 S_n delta = 4/3 E* sqrt(R*) delta^(3/2), S_t = 8 G* a.
    #[inline(always)]
    pub fn stiffness(&self, r_eff: f64, delta: f64) -> Stiffness {
        match *self {
            Normal::Hertz { e_star, g_star } => {
                let a = (r_eff * delta).sqrt();
                let s_n = 2.0 * e_star * a;
                Stiffness { force: 2.0 / 3.0 * s_n * delta, normal: s_n, tangential: 8.0 * g_star * a }
            }
            Normal::Linear { k_n, k_t } => Stiffness { force: k_n * delta, normal: k_n, tangential: k_t },
        }
    }
}
