//! Stability limit of the explicit normal damping.

/// Stability limit of the explicit normal damping, per particle: the sum of
/// its contacts' gamma_n times dt / m may not exceed this. The damping
/// forces of a cluster give the velocities the matrix M^-1 C, whose largest
/// eigenvalue is at most 2 max_i (sum_c gamma_c) / m_i (Gershgorin: C is a
/// weighted graph Laplacian plus the wall terms); a forward step is stable
/// for eigenvalue dt < 2. A binary collision of equal particles reaches the
/// limit only at gamma dt / m* = 2, where the explicit step is unstable
/// anyway, so ordinary collisions keep the damping they were set; a
/// particle held in a pile by several strongly damped contacts (Joseph's
/// e_n = 0.05) gets each scaled down until the sum meets the limit.
pub const DAMPING_LIMIT: f64 = 1.0;

/// Factor on the damping of a particle of mass `m` whose contacts asked for
/// the damping sum `d` at the last evaluation.
#[inline(always)]
pub fn damping_factor(d: f64, m: f64, dt: f64) -> f64 {
    let x = d * dt / m;
    if x > DAMPING_LIMIT { DAMPING_LIMIT / x } else { 1.0 }
}

