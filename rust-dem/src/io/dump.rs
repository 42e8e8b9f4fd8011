//! LIGGGHTS-compatible particle output: `dump custom` text files, as
//! LIGGGHTS writes them with
//! `dump ID all custom N dump*.liggghts id type x y z vx vy vz omegax omegay omegaz radius`,
//! so that the post-processing users have for LIGGGHTS (LPP, Pizza.py, a
//! LAMMPS dump reader) reads a rust-dem run. One file per dump time,
//! `postProcessing/dem/dump/dump<step>.liggghts`, `<step>` the number of
//! DEM sub-steps since t = 0 (LIGGGHTS' TIMESTEP).
//!
//! LIGGGHTS numbers its atoms from 1: a dump's id is rust-dem's id + 1.
//! Every particle is of type 1 (one material). The box is the mesh's
//! bounding box, `pp` along the periodic axes and `ff` along the others.

use crate::broad_phase::Periodicity;
use crate::error::{DemError, Result};
use crate::particles::Particles;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// The folder of a case's dumps.
pub fn dir_of(case_dir: &Path) -> PathBuf {
    case_dir.join("postProcessing").join("dem").join("dump")
}

/// Write the particles `p` at DEM step `step` in the box `per` to `path`
/// (written to a temporary file first, then renamed: a dump is whole or
/// absent). The particles are written in id order.
pub fn write_dump(p: &Particles, per: &Periodicity, step: u64, path: &Path) -> Result<()> {
    let err = |e: std::io::Error| DemError::Io(format!("{}: {e}", path.display()));
    let n = p.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| p.id[i]);
    let mut s = String::with_capacity(160 * n + 256);
    let flag = |k: usize| if per.axes[k] { "pp" } else { "ff" };
    let _ = write!(s, "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS {} {} {}\n", flag(0), flag(1), flag(2));
    for k in 0..3 {
        let _ = writeln!(s, "{:e} {:e}", per.lo[k], per.lo[k] + per.len[k]);
    }
    s.push_str("ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius \n");
    for i in order {
        let (x, v, w) = (&p.pos[i], &p.vel[i], &p.omega[i]);
        let _ = writeln!(
            s,
            "{} 1 {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} ",
            p.id[i] + 1,
            x.x,
            x.y,
            x.z,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z,
            p.radius[i]
        );
    }
    if let Some(d) = path.parent() {
        fs::create_dir_all(d).map_err(err)?;
    }
    let tmp = path.with_extension("liggghts.tmp");
    fs::write(&tmp, s).map_err(err)?;
    fs::rename(&tmp, path).map_err(err)
}

/// When the dumps are due: every `interval` [s] from t = 0.
#[derive(Debug, Clone, Copy)]
pub struct DumpSchedule {
    interval: f64,
    next: f64,
}

impl DumpSchedule {
    /// Dumps every `interval` [s], the first after `time` [s] (a run that
    /// starts at `time` has written the dump of `time`, if one was due).
    pub fn new(interval: f64, time: f64) -> DumpSchedule {
        let next = ((time / interval + 1e-9).floor() + 1.0) * interval;
        DumpSchedule { interval, next }
    }

    /// True when `time` [s] reached the next dump (then the one after is
    /// next); `tol` [s]: the time's round-off allowance (a fraction of the
    /// step).
    pub fn due(&mut self, time: f64, tol: f64) -> bool {
        if time + tol < self.next {
            return false;
        }
        while self.next <= time + tol {
            self.next += self.interval;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dumps_come_at_multiples_of_the_interval() {
        let mut d = DumpSchedule::new(0.01, 0.0);
        let due: Vec<bool> = (1..=25).map(|k| d.due(k as f64 * 0.001, 1e-9)).collect();
        assert_eq!(due.iter().filter(|&&x| x).count(), 2);
        assert!(due[9] && due[19]);
        // A restart at a dump time does not dump it again.
        let mut r = DumpSchedule::new(0.01, 0.01);
        assert!(!r.due(0.015, 1e-9));
        assert!(r.due(0.02, 1e-9));
    }
}
