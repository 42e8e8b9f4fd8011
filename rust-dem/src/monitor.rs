//! Plug monitor: the time series a plugging study is judged by, and the
//! blockage time (physics.md section 6).
//!
//! The solver hands over, once per CFD step, the mean flow velocity, the
//! flow rate and the pressure drop it measured on the fluid; the DEM adds
//! the particles in the domain and those deposited. The monitor
//! * writes `postProcessing/plugMonitor/<start>/plugMonitor.dat`, one line
//!   per CFD step, in the style of OpenFOAM's function objects;
//! * keeps the reference velocity: the mean velocity averaged over the
//!   `window` before injection starts;
//! * declares the pipe blocked when the mean velocity, averaged over the
//!   last `window`, falls below `blockedFraction` times the reference. The
//!   blockage time runs from the start of injection;
//! * writes `postProcessing/plugMonitor/summary.json` when the run blocks
//!   and at every write time, so that a sweep can collect the results.

use crate::error::{DemError, Result};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Settings of the `monitor` dictionary of constant/demProperties.
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorProps {
    /// Patch whose fluid flux divided by its area is the mean velocity (the
    /// solver measures it).
    pub patch: String,
    /// Blocked when the mean velocity falls below this fraction of the
    /// reference [-].
    pub blocked_fraction: f64,
    /// Averaging window of the reference and of the current mean velocity [s].
    pub window: f64,
    /// End the run (writing the last state) once blocked.
    pub stop_when_blocked: bool,
    /// A particle slower than this and touching a wall or another particle
    /// counts as deposited [m/s].
    pub deposit_speed: f64,
    /// Wall-clock seconds between the one-line progress reports.
    pub progress_interval: f64,
}

impl Default for MonitorProps {
    fn default() -> Self {
        MonitorProps {
            patch: "inlet".into(),
            blocked_fraction: 0.1,
            window: 0.02,
            stop_when_blocked: true,
            deposit_speed: 0.01,
            progress_interval: 10.0,
        }
    }
}

/// One sample handed over by the solver.
#[derive(Debug, Clone, Copy, Default)]
pub struct FlowSample {
    /// Simulated time [s].
    pub time: f64,
    /// Mean flow velocity: fluid flow rate / patch area [m/s].
    pub mean_velocity: f64,
    /// Fluid volumetric flow rate [m^3/s].
    pub flow_rate: f64,
    /// Area-averaged pressure drop between the solver's two patches [Pa].
    pub pressure_drop: f64,
}

/// What the monitor knows after a sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MonitorState {
    /// Start of injection [s] (infinite: no injection).
    pub injection_start: f64,
    /// Mean velocity before injection [m/s] (0 until known).
    pub reference_velocity: f64,
    /// Blockage time, from the start of injection [s] (negative: not blocked).
    pub blockage_time: f64,
    /// Mean velocity averaged over the last window [m/s].
    #[serde(skip)]
    pub smoothed_velocity: f64,
}

/// The running monitor.
#[derive(Debug)]
pub struct PlugMonitor {
    props: MonitorProps,
    state: MonitorState,
    /// Samples of the last window (time, mean velocity).
    recent: VecDeque<(f64, f64)>,
    /// Samples of the window before injection, for the reference.
    before: Vec<(f64, f64)>,
    file: Option<(fs::File, PathBuf)>,
    summary: Option<PathBuf>,
}

impl PlugMonitor {
    /// A monitor that writes nothing (for tests and DEM-only use).
    pub fn new(props: MonitorProps, injection_start: f64) -> PlugMonitor {
        PlugMonitor {
            props,
            state: MonitorState { injection_start, reference_velocity: 0.0, blockage_time: -1.0, smoothed_velocity: 0.0 },
            recent: VecDeque::new(),
            before: Vec::new(),
            file: None,
            summary: None,
        }
    }

    /// A monitor writing below `case_dir/postProcessing/plugMonitor`, for a
    /// run starting at the OpenFOAM time name `start_name`.
    pub fn open(props: MonitorProps, injection_start: f64, case_dir: &Path, start_name: &str) -> Result<PlugMonitor> {
        let top = case_dir.join("postProcessing").join("plugMonitor");
        let dir = top.join(start_name);
        fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
        let path = dir.join("plugMonitor.dat");
        let mut file = fs::File::create(&path).map_err(|e| io_err(&path, e))?;
        writeln!(
            file,
            "# plug monitor (rust-dem): mean velocity = fluid flow rate / area of patch '{}'\n\
             # Time\tmeanVelocity[m/s]\tflowRate[m3/s]\tpressureDrop[Pa]\tparticles\tdeposited\tsmoothedVelocity[m/s]\trelativeVelocity",
            props.patch
        )
        .map_err(|e| io_err(&path, e))?;
        let mut m = PlugMonitor::new(props, injection_start);
        m.file = Some((file, path));
        m.summary = Some(top.join("summary.json"));
        Ok(m)
    }

    /// Settings.
    pub fn props(&self) -> &MonitorProps {
        &self.props
    }

    /// Current state.
    pub fn state(&self) -> MonitorState {
        self.state
    }

    /// Continue from a saved state (restart).
    pub fn restore(&mut self, saved: MonitorState) {
        self.state.reference_velocity = saved.reference_velocity;
        self.state.blockage_time = saved.blockage_time;
    }

    /// True once the pipe is blocked.
    pub fn blocked(&self) -> bool {
        self.state.blockage_time >= 0.0
    }

    /// Take one sample; `particles` and `deposited` come from the DEM.
    /// Returns true at the sample where blockage is first detected.
    pub fn sample(&mut self, s: FlowSample, particles: usize, deposited: usize) -> Result<bool> {
        let w = self.props.window;
        let t_inj = self.state.injection_start;

        if s.time <= t_inj {
            // Before injection: collect the reference window.
            self.before.push((s.time, s.mean_velocity));
            self.before.retain(|&(t, _)| t > s.time - w);
            self.state.reference_velocity = mean(&self.before);
        }
        self.recent.push_back((s.time, s.mean_velocity));
        while self.recent.front().is_some_and(|&(t, _)| t <= s.time - w) {
            self.recent.pop_front();
        }
        self.state.smoothed_velocity = mean(self.recent.make_contiguous());

        let mut newly = false;
        let uref = self.state.reference_velocity;
        if !self.blocked()
            && s.time > t_inj
            && uref > 0.0
            // a full window after injection started, so that the average is of the run itself
            && s.time - t_inj >= w
            && self.state.smoothed_velocity < self.props.blocked_fraction * uref
        {
            self.state.blockage_time = s.time - t_inj;
            newly = true;
        }

        if let Some((file, path)) = &mut self.file {
            let rel = if uref > 0.0 { s.mean_velocity / uref } else { f64::NAN };
            writeln!(
                file,
                "{:.9e}\t{:.6e}\t{:.6e}\t{:.6e}\t{}\t{}\t{:.6e}\t{:.4}",
                s.time, s.mean_velocity, s.flow_rate, s.pressure_drop, particles, deposited, self.state.smoothed_velocity, rel
            )
            .map_err(|e| io_err(path, e))?;
        }
        if newly {
            self.write_summary(s.time)?;
        }
        Ok(newly)
    }

    /// Write `summary.json` (blockage time, reference velocity, settings).
    pub fn write_summary(&self, time: f64) -> Result<()> {
        let Some(path) = &self.summary else { return Ok(()) };
        let st = &self.state;
        let v = serde_json::json!({
            "time": time,
            "injectionStart": if st.injection_start.is_finite() { Some(st.injection_start) } else { None },
            "referenceVelocity": st.reference_velocity,
            "smoothedVelocity": st.smoothed_velocity,
            "blocked": self.blocked(),
            "blockageTime": if self.blocked() { Some(st.blockage_time) } else { None },
            "blockedFraction": self.props.blocked_fraction,
            "window": self.props.window,
            "patch": self.props.patch,
        });
        let text = serde_json::to_string_pretty(&v).map_err(|e| DemError::Io(format!("{}: {e}", path.display())))?;
        fs::write(path, text + "\n").map_err(|e| io_err(path, e))
    }
}

fn mean(v: &[(f64, f64)]) -> f64 {
    if v.is_empty() { 0.0 } else { v.iter().map(|&(_, u)| u).sum::<f64>() / v.len() as f64 }
}

fn io_err(path: &Path, e: std::io::Error) -> DemError {
    DemError::Io(format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(history: impl Fn(f64) -> f64, t_inj: f64, t_end: f64, dt: f64) -> PlugMonitor {
        let mut m = PlugMonitor::new(MonitorProps::default(), t_inj);
        let n = (t_end / dt).round() as usize;
        for k in 1..=n {
            let t = k as f64 * dt;
            m.sample(FlowSample { time: t, mean_velocity: history(t), ..Default::default() }, 0, 0).unwrap();
        }
        m
    }

    #[test]
    fn linear_decay_blocks_where_the_window_average_crosses_ten_percent() {
        // u = 0.4 before t = 1, then falls linearly to 0 at t = 3. The
        // 0.02 s window average is u at its centre, so it crosses 0.04 when
        // u(t - 0.01) = 0.04: t - 0.01 = 1 + 2 * 0.9, blockage at 1.81 s.
        let u = |t: f64| if t <= 1.0 { 0.4 } else { (0.4 * (3.0 - t) / 2.0).max(0.0) };
        let m = run(u, 1.0, 4.0, 1e-4);
        assert!((m.state().reference_velocity - 0.4).abs() < 1e-12);
        assert!(m.blocked());
        assert!((m.state().blockage_time - 1.81).abs() < 2e-4, "{}", m.state().blockage_time);
    }

    #[test]
    fn turbulent_noise_around_a_steady_flow_never_blocks() {
        // +-50 % fluctuations at 200 Hz: the window average stays near 0.4.
        let u = |t: f64| 0.4 * (1.0 + 0.5 * (2.0 * std::f64::consts::PI * 200.0 * t).sin());
        let m = run(u, 0.5, 3.0, 1e-4);
        assert!(!m.blocked());
        assert!((m.state().reference_velocity - 0.4).abs() < 0.01 * 0.4);
    }

    #[test]
    fn a_single_low_sample_does_not_block_but_a_sustained_drop_does() {
        // One sample at zero (a pressure transient), then a step to 5 % at t = 2.
        let u = |t: f64| {
            if (t - 1.5).abs() < 0.5e-4 {
                0.0
            } else if t < 2.0 {
                0.4
            } else {
                0.02
            }
        };
        let m = run(u, 1.0, 3.0, 1e-4);
        assert!(m.blocked());
        // The window average is 0.02 + 0.38 f, with f the fraction of the window
        // before t = 2: it is below 0.04 once f < 0.02/0.38, i.e. 0.0189 s after the step.
        let expected = 2.0 + 0.02 * (1.0 - 0.02 / 0.38) - 1.0;
        assert!((m.state().blockage_time - expected).abs() < 2e-4, "{} vs {expected}", m.state().blockage_time);
    }

    #[test]
    fn without_a_reference_before_injection_nothing_is_declared() {
        // Injection from t = 0: no fluid-only window, no reference, no verdict.
        let m = run(|_| 0.0, 0.0, 1.0, 1e-3);
        assert_eq!(m.state().reference_velocity, 0.0);
        assert!(!m.blocked());
    }

    #[test]
    fn restored_state_keeps_the_reference_and_the_verdict() {
        let mut m = PlugMonitor::new(MonitorProps::default(), 1.0);
        m.restore(MonitorState { injection_start: 1.0, reference_velocity: 0.39, blockage_time: -1.0, smoothed_velocity: 0.0 });
        for k in 0..400 {
            let t = 2.0 + k as f64 * 1e-4;
            m.sample(FlowSample { time: t, mean_velocity: 0.01, ..Default::default() }, 0, 0).unwrap();
        }
        assert_eq!(m.state().reference_velocity, 0.39);
        assert!(m.blocked());
    }
}
