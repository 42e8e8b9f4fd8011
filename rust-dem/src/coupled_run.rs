//! A coupled run: a [`World`] and what a run of the solver keeps beside it:
//! the DEM time series and the plug monitor, both named after the time the
//! run started from (as OpenFOAM's function objects are), and the deposit
//! count the monitor reports. The C ABI ([`crate::ffi`]) only translates
//! calls into these.

use crate::error::{DemError, Result};
use crate::io::{self, TimeSeries};
use crate::monitor::{FlowSample, MonitorState, PlugMonitor};
use crate::world::World;
use std::path::Path;

/// Deposits change slowly: they are counted every this much simulated time [s].
pub const DEPOSIT_INTERVAL: f64 = 0.005;

/// What the plug monitor says after a sample.
#[derive(Debug, Clone, Copy)]
pub struct MonitorReport {
    /// The pipe is blocked.
    pub blocked: bool,
    /// It became blocked at this sample.
    pub newly_blocked: bool,
    /// The run should end now (blocked and `stopWhenBlocked`).
    pub stop: bool,
    /// The monitor's state (reference and smoothed velocity, blockage time).
    pub state: MonitorState,
    /// Particles deposited at the last count.
    pub deposited: usize,
    /// Wall-clock seconds between progress reports (from the settings).
    pub progress_interval: f64,
}

/// A world in a coupled run.
pub struct CoupledRun {
    /// The DEM world.
    pub world: World,
    series: Option<TimeSeries>,
    /// Plug monitor (opened at the first sample when `monitor` is set).
    monitor: Option<PlugMonitor>,
    /// Deposited particles at `deposit_time`.
    deposited: usize,
    deposit_time: f64,
    /// Time the run started from.
    start_time: f64,
}

impl CoupledRun {
    /// A run of `world`, starting at time 0 until [`Self::set_time`].
    pub fn new(world: World) -> CoupledRun {
        CoupledRun { world, series: None, monitor: None, deposited: 0, deposit_time: f64::NEG_INFINITY, start_time: 0.0 }
    }

    /// Shortest representation of the start time, "0" or "0.3" as OpenFOAM
    /// names time folders.
    fn start_name(&self) -> String {
        format!("{}", self.start_time + 0.0)
    }

    /// Set the DEM time (start of the run or after a restart) [s].
    pub fn set_time(&mut self, time: f64) -> Result<()> {
        if !time.is_finite() {
            return Err(DemError::Input(format!("time {time} is not finite")));
        }
        self.world.time = time;
        if self.series.is_none() {
            self.start_time = time;
        }
        Ok(())
    }

    /// One CFD step `dt` [s] in the given fluid ([`World::set_fluid`]),
    /// then a line of the time series.
    pub fn step(&mut self, u: &[f64], grad_p: &[f64], curl_u: Option<&[f64]>, rho: f64, nu: f64, dt: f64) -> Result<()> {
        self.world.set_fluid(u, grad_p, curl_u, rho, nu)?;
        self.world.evolve(dt)?;
        // A decomposed DEM's figures are summed over its ranks; rank 0 writes.
        let figures = self.world.figures();
        if !self.is_master() {
            return Ok(());
        }
        if self.series.is_none() {
            self.series = Some(TimeSeries::open(&self.world.case_dir, &self.start_name())?);
        }
        if let Some(s) = self.series.as_mut() {
            s.append_figures(&figures)?;
        }
        Ok(())
    }

    /// Hand the plug monitor the fluid figures of the step just finished;
    /// it appends a line to `postProcessing/plugMonitor/<start>/plugMonitor.dat`.
    /// None when the case has no `monitor` dictionary.
    pub fn monitor(&mut self, s: FlowSample) -> Result<Option<MonitorReport>> {
        let Some(props) = self.world.settings.monitor.clone() else { return Ok(None) };
        for (v, name) in [(s.mean_velocity, "mean_velocity"), (s.flow_rate, "flow_rate"), (s.pressure_drop, "pressure_drop")] {
            if !v.is_finite() {
                return Err(DemError::Input(format!("monitor sample: {name} {v} is not finite at t = {} s", s.time)));
            }
        }
        if s.time - self.deposit_time >= DEPOSIT_INTERVAL {
            self.deposited = self.world.deposited(props.deposit_speed);
            self.deposit_time = s.time;
        }
        let n = match self.world.parallel.as_ref() {
            Some(par) => {
                // The scene's count; the monitor itself is rank 0's, whose
                // decisions the solver sends to every rank.
                let mut v = [par.owned as f64];
                par.comm.sum(&mut v);
                if !par.comm.is_master() {
                    return Ok(None);
                }
                v[0] as usize
            }
            None => self.world.particles.len(),
        };
        if self.monitor.is_none() {
            let t_inj = self.world.settings.injection.as_ref().map_or(f64::INFINITY, |i| i.start_time);
            let mut m = PlugMonitor::open(props.clone(), t_inj, &self.world.case_dir, &self.start_name())?;
            if let Some(saved) = self.world.monitor_state {
                m.restore(saved);
            }
            self.monitor = Some(m);
        }
        let m = self.monitor.as_mut().expect("opened above");
        let newly = m.sample(s, n, self.deposited)?;
        let state = m.state();
        self.world.monitor_state = Some(state);
        Ok(Some(MonitorReport {
            blocked: m.blocked(),
            newly_blocked: newly,
            stop: m.blocked() && props.stop_when_blocked,
            state,
            deposited: self.deposited,
            progress_interval: props.progress_interval,
        }))
    }

    /// Write the restart state and the particles into `dir`, and the
    /// monitor's summary.
    /// True unless this is a rank other than 0 of a decomposed DEM.
    fn is_master(&self) -> bool {
        self.world.parallel.as_ref().is_none_or(|p| p.comm.is_master())
    }

    pub fn write(&self, dir: &Path) -> Result<()> {
        io::write_state(&self.world, dir)?;
        self.write_summary()
    }

    /// The summary of the plug monitor, if it is open (also as the run ends).
    pub fn write_summary(&self) -> Result<()> {
        if !self.is_master() {
            return Ok(());
        }
        match &self.monitor {
            Some(m) => m.write_summary(self.world.time),
            None => Ok(()),
        }
    }
}
