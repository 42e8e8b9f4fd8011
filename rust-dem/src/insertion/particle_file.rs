//! A file of initial particles: one per line, `x y z` or `x y z radius`
//! [m], `#` comments.

use crate::Vec3;
use crate::error::{DemError, Result};
use std::path::Path;

/// One particle of the file.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Line number (from 1).
    pub line: usize,
    /// Centre [m].
    pub pos: Vec3,
    /// Radius [m].
    pub radius: f64,
    /// Mass [kg].
    pub mass: f64,
}

/// Reads the lines of `path`; each particle is handed to `add` in file
/// order (its error is returned with the line number), a line that is not
/// 3 or 4 numbers is refused with its number. Particles without a radius
/// get `radius` [m]; masses are rho 4/3 pi r^3 with `rho` [kg/m^3].
/// Returns the line numbers of the particles added.
pub fn read(path: &Path, radius: f64, rho: f64, mut add: impl FnMut(&Entry) -> Result<()>) -> Result<Vec<usize>> {
    let text = std::fs::read_to_string(path).map_err(|e| DemError::Io(format!("{}: {e}", path.display())))?;
    let mut lines = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let v: Vec<f64> = line.split_whitespace().map(|t| t.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| {
            DemError::Input(format!("{} line {}: expected 'x y z' or 'x y z radius', found '{line}'", path.display(), k + 1))
        })?;
        if v.len() != 3 && v.len() != 4 {
            return Err(DemError::Input(format!("{} line {}: expected 3 or 4 numbers, found {}", path.display(), k + 1, v.len())));
        }
        let r = if v.len() == 4 { v[3] } else { radius };
        let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let e = Entry { line: k + 1, pos: Vec3::new(v[0], v[1], v[2]), radius: r, mass: m };
        add(&e).map_err(|err| DemError::Input(format!("{} line {}: {err}", path.display(), k + 1)))?;
        lines.push(k + 1);
    }
    Ok(lines)
}
