//! The particles as an OpenFOAM Lagrangian cloud, `<time>/lagrangian/<cloudName>/`,
//! so that ParaView's built-in OpenFOAM reader (what `paraFoam` and
//! `paraview case.foam` open) shows them beside the fluid fields.
//!
//! Files (all ASCII, one entry per particle, in the same order):
//!
//! | file | class | contents |
//! | --- | --- | --- |
//! | `positions` | `Cloud<passiveParticle>` | `(x y z) celli` [m] and the mesh cell |
//! | `d` | `scalarField` | diameter [m] |
//! | `U` | `vectorField` | velocity [m/s] |
//! | `omega` | `vectorField` | angular velocity [rad/s] |
//! | `id` | `labelField` | the particle's stable id |
//! | `cell` | `labelField` | the mesh cell holding the centre (as in `positions`) |
//!
//! Why `positions` holds Cartesian coordinates and not the barycentric ones of
//! OpenFOAM v1712 and later:
//! * VTK's `vtkOpenFOAMReader` (ParaView 5.11, the one in Debian 12) reads only
//!   `positions`, each entry as `(x y z)` followed by one label (the cell), and
//!   only lists a cloud whose `positions` has a class containing `Cloud`. It
//!   never reads a `coordinates` file, and barycentric `(a b c d) celli tetFacei
//!   tetPti` entries fail to parse there.
//! * OpenFOAM v1912 reads the same file when `<time>/uniform/lagrangian/<cloud>/
//!   cloudProperties` says `geometry positions;` (written here too; without
//!   that file v1912 looks for `coordinates` and finds no particles): the
//!   "positions" geometry is `(x y z) celli` (`particle::positionsCompat1706`),
//!   and each particle is located by tracking from its cell's centre to the
//!   position, so no tet decomposition is needed here. `foamToVTK` converts it.

use crate::error::{DemError, Result};
use crate::particles::Particles;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// The time folder of a state written into `state_dir` (`<time>/dem`).
pub fn time_dir_of(state_dir: &Path) -> &Path {
    state_dir.parent().unwrap_or(Path::new("."))
}

/// Write the particles as the Lagrangian cloud `name` of the time folder
/// `time_dir`: `<time>/lagrangian/<name>/` and its geometry entry in
/// `<time>/uniform/lagrangian/<name>/cloudProperties` (folders created if
/// needed; existing files of the same names are replaced).
pub fn write_cloud(p: &Particles, time_dir: &Path, name: &str) -> Result<()> {
    let rows: Vec<usize> = (0..p.len()).collect();
    let cells = p.cell.iter().map(|&c| c as u64).collect::<Vec<u64>>();
    write_cloud_files(p, &rows, &cells, None, time_dir, name)
}

/// How a decomposed run (`decomposePar`) splits the mesh: for each cell of
/// the undecomposed mesh, its processor and its label there.
#[derive(Debug, Clone)]
pub struct Decomposition {
    pub processor: Vec<u32>,
    pub local_cell: Vec<u32>,
    pub n_procs: usize,
}

/// The cloud of a decomposed run, as `reconstructPar` and ParaView's
/// "Decomposed Case" read it: each processor's particles (those whose cell
/// it holds) in `<case>/processorN/<time>/lagrangian/<name>/`, with that
/// processor's cell label in `positions` (where OpenFOAM starts locating
/// the particle) and the undecomposed mesh's in the `cell` field (which
/// `reconstructPar` concatenates unchanged, so that it is right after).
pub fn write_decomposed_clouds(p: &Particles, d: &Decomposition, time_dir: &Path, name: &str) -> Result<()> {
    let case = time_dir.parent().unwrap_or(Path::new("."));
    let time = time_dir.file_name().ok_or_else(|| DemError::Io(format!("{}: not a time folder", time_dir.display())))?;
    let mut rows = vec![Vec::new(); d.n_procs];
    for (i, &c) in p.cell.iter().enumerate() {
        let proc = *d.processor.get(c).ok_or_else(|| {
            DemError::State(format!("particle {} is in cell {c}, beyond the decomposition's {} cells", p.id[i], d.processor.len()))
        })? as usize;
        rows[proc].push(i);
    }
    for (proc, rows) in rows.iter().enumerate() {
        let local = rows.iter().map(|&i| d.local_cell[p.cell[i]] as u64).collect::<Vec<u64>>();
        let dir = case.join(format!("processor{proc}")).join(time);
        write_rows_with_cells(p, rows, &local, &dir, name)?;
    }
    Ok(())
}

/// The particles `rows` (indices into `p`) as the cloud `name` of a
/// processor's `time_dir`: `local[k]` is row k's cell there (in
/// `positions`), the `cell` field the undecomposed mesh's.
fn write_rows_with_cells(p: &Particles, rows: &[usize], local: &[u64], time_dir: &Path, name: &str) -> Result<()> {
    let global = rows.iter().map(|&i| p.cell[i] as u64).collect::<Vec<u64>>();
    write_cloud_files(p, rows, local, Some(&global), time_dir, name)
}

/// Write the particles `rows` (indices into `p`) as the cloud `name` of
/// `time_dir`: `pos_cells[k]` is row k's cell label in `positions`, and in
/// the `cell` field unless `field_cells` gives another.
fn write_cloud_files(
    p: &Particles,
    rows: &[usize],
    pos_cells: &[u64],
    field_cells: Option<&[u64]>,
    time_dir: &Path,
    name: &str,
) -> Result<()> {
    let props = time_dir.join("uniform").join("lagrangian").join(name);
    fs::create_dir_all(&props).map_err(|e| io_err(&props, e))?;
    let mut s = header("dictionary", &location(time_dir, &props), "cloudProperties");
    s.push_str("geometry        positions;      // (x y z) celli in 'positions', not barycentric 'coordinates'\n");
    write_file(&props, "cloudProperties", s)?;

    let dir = time_dir.join("lagrangian").join(name);
    fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    let dir = dir.as_path();
    let location = location(time_dir, dir);
    let n = rows.len();
    let cells = pos_cells.iter().map(|&c| label(c, "cell", dir)).collect::<Result<Vec<i32>>>()?;
    let field = match field_cells {
        Some(f) => f.iter().map(|&c| label(c, "cell", dir)).collect::<Result<Vec<i32>>>()?,
        None => cells.clone(),
    };
    let ids = rows.iter().map(|&i| label(p.id[i], "id", dir)).collect::<Result<Vec<i32>>>()?;

    let mut s = list_header("Cloud<passiveParticle>", &location, "positions", n);
    for (&i, c) in rows.iter().zip(&cells) {
        let x = p.pos[i];
        let _ = writeln!(s, "({:e} {:e} {:e}) {c}", x.x, x.y, x.z);
    }
    write_list(dir, "positions", s)?;

    let mut s = list_header("scalarField", &location, "d", n);
    for &i in rows {
        let _ = writeln!(s, "{:e}", 2.0 * p.radius[i]);
    }
    write_list(dir, "d", s)?;

    for (name, v) in [("U", &p.vel), ("omega", &p.omega)] {
        let mut s = list_header("vectorField", &location, name, n);
        for &i in rows {
            let x = v[i];
            let _ = writeln!(s, "({:e} {:e} {:e})", x.x, x.y, x.z);
        }
        write_list(dir, name, s)?;
    }

    for (name, v) in [("id", &ids), ("cell", &field)] {
        let mut s = list_header("labelField", &location, name, n);
        for x in v {
            let _ = writeln!(s, "{x}");
        }
        write_list(dir, name, s)?;
    }
    Ok(())
}

/// Check a cloud name from `output { cloudName ...; }`: it becomes one folder
/// name and an OpenFOAM word, so letters, digits, `_`, `-` and `.` only, not
/// starting with `.`. Returns the reason when it is refused.
pub fn check_name(name: &str) -> std::result::Result<(), String> {
    if name.is_empty() {
        return Err("it is empty".into());
    }
    if name.starts_with('.') {
        return Err("it starts with '.'".into());
    }
    match name.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))) {
        Some(c) => Err(format!("it contains '{c}'; use letters, digits, '_', '-' and '.' only")),
        None => Ok(()),
    }
}

/// OpenFOAM's 32-bit label (this build: WM_LABEL_SIZE 32) of an index.
fn label(v: u64, what: &str, dir: &Path) -> Result<i32> {
    i32::try_from(v).map_err(|_| io_err(dir, format!("particle {what} {v} does not fit an OpenFOAM 32-bit label")))
}

/// The `location` header entry of a file in `dir`: the path from the time
/// folder's name on, e.g. `0.5/lagrangian/demCloud`.
fn location(time_dir: &Path, dir: &Path) -> String {
    let time = time_dir.file_name().map(|t| t.to_string_lossy()).unwrap_or_default();
    let rest = dir.strip_prefix(time_dir).unwrap_or(dir);
    format!("{time}/{}", rest.display())
}

fn header(class: &str, location: &str, object: &str) -> String {
    format!(
        "FoamFile\n{{\n    version     2.0;\n    format      ascii;\n    class       {class};\n    \
         location    \"{location}\";\n    object      {object};\n}}\n\
         // Written by rust-dem (see rust-dem/src/cloud.rs for the format).\n\n"
    )
}

/// A file header and the opening of a list of `n` entries.
fn list_header(class: &str, location: &str, object: &str, n: usize) -> String {
    let mut s = String::with_capacity(64 * n + 512);
    s.push_str(&header(class, location, object));
    let _ = write!(s, "{n}\n(\n");
    s
}

/// Write a list file: close the list, then [`write_file`].
fn write_list(dir: &Path, name: &str, mut text: String) -> Result<()> {
    text.push_str(")\n");
    write_file(dir, name, text)
}

/// Write the file (temporary name first, then renamed, so that a reader
/// never sees half a file).
fn write_file(dir: &Path, name: &str, text: String) -> Result<()> {
    let path = dir.join(name);
    let tmp = dir.join(format!(".{name}.tmp"));
    fs::write(&tmp, text).map_err(|e| io_err(&tmp, e))?;
    fs::rename(&tmp, &path).map_err(|e| io_err(&path, e))
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> DemError {
    DemError::Io(format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    fn two_particles() -> Particles {
        let mut p = Particles::default();
        p.push(7, Vec3::new(1e-3, 2e-3, 3e-4), Vec3::new(0.5, -0.25, 0.0), 2e-4, 1e-9, 12);
        p.push(9, Vec3::new(4e-3, 5e-3, 6e-4), Vec3::new(0.0, 1.0, 0.0), 1e-4, 1e-9, 40);
        p.omega[1] = Vec3::new(0.0, 0.0, 3.0);
        p
    }

    /// The entries between the list's parentheses, one per line.
    fn body(text: &str) -> Vec<String> {
        let start = text.find("\n(\n").expect("a list") + 3;
        let end = text.rfind(")\n").expect("the list's end");
        text[start..end].lines().map(str::to_owned).collect()
    }

    #[test]
    fn cloud_files_hold_one_entry_per_particle_in_order() {
        let dir = std::env::temp_dir().join(format!("rust-dem-cloud-{}", std::process::id()));
        let time = dir.join("0.5");
        assert_eq!(time_dir_of(&time.join("dem")), time);
        write_cloud(&two_particles(), &time, "demCloud").unwrap();
        let cloud = time.join("lagrangian").join("demCloud");
        let props = fs::read_to_string(time.join("uniform/lagrangian/demCloud/cloudProperties")).unwrap();
        assert!(props.contains("class       dictionary;") && props.contains("\ngeometry        positions;"), "{props}");
        assert!(props.contains("location    \"0.5/uniform/lagrangian/demCloud\";"), "{props}");

        let read = |f: &str| fs::read_to_string(cloud.join(f)).unwrap();
        let pos = read("positions");
        assert!(pos.contains("class       Cloud<passiveParticle>;") && pos.contains("object      positions;"));
        assert!(pos.contains("location    \"0.5/lagrangian/demCloud\";"), "{pos}");
        assert!(pos.contains("\n2\n(\n"));
        assert_eq!(body(&pos), ["(1e-3 2e-3 3e-4) 12", "(4e-3 5e-3 6e-4) 40"]);
        assert_eq!(body(&read("d")), ["4e-4", "2e-4"]);
        assert_eq!(body(&read("U")), ["(5e-1 -2.5e-1 0e0)", "(0e0 1e0 0e0)"]);
        assert_eq!(body(&read("omega")), ["(0e0 0e0 0e0)", "(0e0 0e0 3e0)"]);
        assert_eq!(body(&read("id")), ["7", "9"]);
        assert_eq!(body(&read("cell")), ["12", "40"]);
        assert!(read("id").contains("class       labelField;") && read("U").contains("class       vectorField;"));

        // An empty cloud is an empty list, which both readers accept.
        write_cloud(&Particles::default(), &time, "demCloud").unwrap();
        assert!(read("positions").ends_with("\n0\n(\n)\n"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn cloud_names_that_are_not_one_folder_name_are_refused() {
        assert!(check_name("demCloud").is_ok() && check_name("ice-1.v2").is_ok());
        for bad in ["", ".hidden", "a/b", "two words", "x;"] {
            assert!(check_name(bad).is_err(), "{bad:?} accepted");
        }
        assert!(check_name("a/b").unwrap_err().contains("'/'"));
    }
}
