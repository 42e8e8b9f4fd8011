//! Running totals of a run and the figures of its last step.

use crate::coupling::VolumeBalance;

/// Running totals and the figures of the last step.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Particles injected so far.
    pub injected: u64,
    /// Particles removed through outlet patches so far.
    pub removed: u64,
    /// Particles that left through a wall (tunnelled) and were removed; should stay 0.
    pub lost: u64,
    /// Contacts (pairs and walls) at the end of the last step.
    #[serde(skip)]
    pub contacts: usize,
    /// Largest overlap / radius in the last CFD step.
    #[serde(skip)]
    pub max_overlap_ratio: f64,
    /// Sub-steps of the last CFD step.
    #[serde(skip)]
    pub substeps: usize,
    /// Volume balance of the last void-fraction update.
    #[serde(skip)]
    pub volume: VolumeBalance,
    /// Contact-steps whose normal damping the stability limit scaled down
    /// (`forces::DAMPING_LIMIT`), so far.
    #[serde(default)]
    pub damping_limited: u64,
}

impl Stats {
    /// Zero the counters of the scene (injected, removed, lost, damping
    /// limited): on the ranks of a decomposed DEM but the first, so that
    /// their sums over the ranks are the scene's.
    pub fn clear_scene_counters(&mut self) {
        self.injected = 0;
        self.removed = 0;
        self.lost = 0;
        self.damping_limited = 0;
    }
}
