//! Wall time per stage of the step, each timer named after its stage.

/// Wall time spent in each stage of the step [s], summed over the run.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimers {
    /// Broad phase: neighbour-list builds (sorting, cell list, history transfer).
    pub neighbour_list: f64,
    /// Narrow phase, contact, fluid and body forces.
    pub forces: f64,
    /// Integration: velocity and position updates.
    pub integrate: f64,
    /// Cell location, removal at outlets.
    pub locate: f64,
    /// Coupling fields: void fraction and momentum exchange sums.
    pub coupling: f64,
    /// Insertion.
    pub insertion: f64,
}

/// Adds the time since `start` to `slot` and returns now.
#[inline]
pub fn lap(slot: &mut f64, start: std::time::Instant) -> std::time::Instant {
    let now = std::time::Instant::now();
    *slot += (now - start).as_secs_f64();
    now
}
