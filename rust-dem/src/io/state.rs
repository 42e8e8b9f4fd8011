//! Files: the restart state and the particles as VTK in each written time
//! directory (`<time>/dem/`), and the DEM time series under `postProcessing/dem/`.

use crate::Vec3;
use crate::contact::History;
use crate::error::{DemError, Result};
use crate::insertion::InjectorState;
use crate::particles::Particles;
use crate::world::{Stats, World};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::Path;

/// Everything needed to continue a run exactly.
#[derive(Serialize, Deserialize)]
struct State {
    format: String,
    time: f64,
    next_id: u64,
    particles: Particles,
    history: Vec<(u64, u64, History)>,
    /// Positions the neighbour list was built from (same order as particles).
    list_build: Vec<crate::Vec3>,
    /// Skins the neighbour list was built with, when one differs from the
    /// shared skin (absent: all are the shared skin).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    list_skin: Vec<f64>,
    injector: Option<InjectorState>,
    stats: Stats,
    /// Plug-monitor state (absent in states written without a monitor).
    #[serde(default)]
    monitor: Option<crate::monitor::MonitorState>,
    /// A decomposed run's (parallel.rs; absent otherwise): what a restart on
    /// as many ranks needs to continue to the last bit. A serial run, or one
    /// on another number of ranks, reads the state without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    decomposed: Option<DecomposedState>,
}

/// The ranks of the run that wrote a state, each particle's rank and place
/// there, the halo of the lists' last build, and each rank's own copy of
/// the pairs it shares with another (`list_build` and `list_skin` are then
/// every particle's, or empty when some rank's lists were not valid).
#[derive(Serialize, Deserialize)]
struct DecomposedState {
    ranks: usize,
    rank_of: Vec<u32>,
    order_of: Vec<u32>,
    halo: f64,
    rank_history: Vec<(u32, u64, u64, History)>,
}

const FORMAT: &str = "rust-dem state 2";

fn io_err(path: &Path, e: impl std::fmt::Display) -> DemError {
    DemError::Io(format!("{}: {e}", path.display()))
}

/// Write the state (and the VTK particles and the cloud when switched on)
/// into `dir` (normally `<case>/<time>/dem`). The state comes last and is
/// written to a temporary name first, so that a crash while writing never
/// leaves a half-written state, and a state marks a complete time.
pub fn write_state(world: &World, dir: &Path) -> Result<()> {
    // A decomposed DEM (parallel.rs) is gathered on rank 0, which writes the
    // state a serial run would, without the lists' build positions (a
    // restart rebuilds them); every rank must call this.
    let gathered;
    let mut decomposed = None;
    let (particles, history, list_build, list_skin, stats) = match &world.parallel {
        Some(par) => {
            let active = world.contacts.active(&world.particles);
            let figures = world.figures();
            let Some(g) = par.gather(&world.particles, &world.contacts, &active)? else { return Ok(()) };
            let mut stats = world.stats.clone();
            stats.injected = figures.injected;
            stats.removed = figures.removed;
            stats.lost = figures.lost;
            stats.damping_limited = figures.damping_limited;
            decomposed = Some(DecomposedState { ranks: g.ranks, rank_of: g.rank_of, order_of: g.order_of, halo: g.halo, rank_history: g.rank_history });
            gathered = g.particles;
            (&gathered, g.history, g.build, g.skins, stats)
        }
        None => {
            let mut history: Vec<(u64, u64, History)> = world.contacts.active(&world.particles).into_iter().map(|(k, v)| (k.0, k.1, v)).collect();
            history.sort_by_key(|h| (h.0, h.1));
            // Skins only when one differs from the shared one (older readers
            // and uniform lists need none).
            let s = world.contacts.build_skins();
            let list_skin = if s.iter().all(|&k| k == world.settings.skin) { Vec::new() } else { s.to_vec() };
            (&world.particles, history, world.contacts.build_positions().to_vec(), list_skin, world.stats.clone())
        }
    };
    fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let state = State {
        format: FORMAT.into(),
        time: world.time,
        next_id: world.next_id,
        particles: particles.clone(),
        history,
        list_build,
        list_skin,
        injector: world.injector.as_ref().map(|i| i.state.clone()),
        stats,
        monitor: world.monitor_state,
        decomposed,
    };
    // The outputs first and the state last, by a rename: a time with
    // state.json has everything (the solver writes its fields before).
    if world.settings.output.vtk {
        write_vtk(particles, &dir.join("particles.vtk"))?;
    }
    if let Some(name) = &world.settings.output.cloud {
        let time_dir = crate::io::cloud::time_dir_of(dir);
        crate::io::cloud::write_cloud(particles, time_dir, name)?;
        if let Some(d) = &world.decomposition {
            crate::io::cloud::write_decomposed_clouds(particles, d, time_dir, name)?;
        }
    }
    let path = dir.join("state.json");
    let tmp = dir.join("state.json.tmp");
    let text = serde_json::to_string(&state).map_err(|e| io_err(&path, e))?;
    fs::write(&tmp, text).map_err(|e| io_err(&tmp, e))?;
    fs::rename(&tmp, &path).map_err(|e| io_err(&path, e))?;
    Ok(())
}

/// Read a state written by [`write_state`] from `dir` into `world`.
pub fn read_state(world: &mut World, dir: &Path) -> Result<()> {
    let path = dir.join("state.json");
    let text = fs::read_to_string(&path).map_err(|e| io_err(&path, e))?;
    let s: State = serde_json::from_str(&text).map_err(|e| io_err(&path, format!("not a valid DEM state: {e}")))?;
    if s.format != FORMAT {
        return Err(io_err(&path, format!("format '{}' is not '{FORMAT}'", s.format)));
    }
    let mut p = s.particles;
    let n = p.len();
    let lens = [p.pos.len(), p.vel.len(), p.omega.len(), p.radius.len(), p.mass.len(), p.force.len(), p.torque.len(), p.cell.len()];
    if lens.iter().any(|&l| l != n) {
        return Err(io_err(&path, format!("not a valid DEM state: the particle arrays differ in length ({n} ids, {lens:?})")));
    }
    if p.damping.len() != n {
        // A state written before the damping sums were kept: they start at
        // zero, and the damping limit acts from the next force evaluation.
        p.damping = vec![0.0; n];
    }
    if p.disp.len() != n {
        // A state written before the sub-cycled contacts: no correction.
        p.disp = vec![Vec3::zeros(); n];
    }
    if p.wake.len() != n {
        // Written without wake histories (the correction off, or all empty).
        p.wake = vec![Default::default(); n];
    }
    validate(&p, s.next_id, &path)?;
    if let Some(mesh) = world.mesh() {
        // Every particle inside this case's mesh (the saved cells are kept:
        // a particle on a face keeps the cell the run had).
        if let Some(i) = (0..n).find(|&i| p.cell[i] >= mesh.n_cells() || mesh.search(&p.pos[i]).is_none()) {
            return Err(io_err(
                &path,
                format!(
                    "particle {} at {:?} m is outside the mesh of this case (was the state written for another mesh?)",
                    p.id[i],
                    p.pos[i].as_slice()
                ),
            ));
        }
        // The wake histories name cells of this mesh, with finite forces.
        let bad_block = |w: &crate::coupling::self_induced::Wake| {
            w.blocks.iter().any(|b| b.cell as usize >= mesh.n_cells() || b.len == 0 || !b.f.iter().all(|v| v.is_finite()))
                || !w.r.iter().chain(w.f_step.iter()).all(|v| v.is_finite())
        };
        if let Some(i) = (0..n).find(|&i| bad_block(&p.wake[i])) {
            return Err(io_err(
                &path,
                format!("particle {}: its wake history names a cell outside this mesh, an empty block or a non-finite force", p.id[i]),
            ));
        }
    }
    world.time = s.time;
    world.next_id = s.next_id;
    world.particles = p;
    world.contacts = Default::default();
    world.contacts.pending = s.history.into_iter().map(|(a, b, v)| ((a, b), v)).collect();
    world.contacts.restore_build = Some(s.list_build.clone());
    world.contacts.restore_skins = (!s.list_skin.is_empty()).then(|| s.list_skin.clone());
    world.stats = s.stats;
    world.monitor_state = s.monitor;
    match (world.injector.as_mut(), s.injector) {
        (Some(inj), Some(st)) => inj.restore(st, &world.settings.source.display().to_string()),
        (Some(_), None) => {}
        (None, _) => {}
    }
    if let Some(par) = world.parallel.as_mut() {
        // A decomposed DEM (decomposed before it reads): every rank read the
        // whole scene and keeps its own, as the run that wrote it had them
        // when it had as many ranks, else by its own split; the scene's
        // counters stay with rank 0.
        let n = world.particles.len();
        match s.decomposed {
            Some(d) if d.ranks == par.comm.size() && d.rank_of.len() == n && d.order_of.len() == n => {
                let skins = if s.list_skin.len() == n { s.list_skin.clone() } else { vec![world.settings.skin; n] };
                let build = (s.list_build.len() == n).then_some((&s.list_build[..], &skins[..], d.halo));
                par.keep_as_written(&mut world.particles, &mut world.contacts, &d.rank_of, &d.order_of, build, &d.rank_history);
            }
            _ => par.keep_owned(&mut world.particles, &mut world.contacts),
        }
        if !par.comm.is_master() {
            world.stats.clear_scene_counters();
        }
    }
    world.refresh_void_fraction();
    Ok(())
}

/// Checks of a state as it is read, each naming the particle that fails:
/// ids unique and below the next id, finite positions, velocities and
/// spins, positive finite radii and masses.
fn validate(p: &Particles, next_id: u64, path: &Path) -> Result<()> {
    let bad = |msg: String| Err(io_err(path, format!("not a valid DEM state: {msg}")));
    let mut ids: Vec<u64> = p.id.clone();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return bad(format!("particle id {} appears twice", w[0]));
    }
    if let Some(&max) = ids.last() {
        if max >= next_id {
            return bad(format!("particle id {max} is not below next_id {next_id} (a new particle would take an id in use)"));
        }
    }
    for i in 0..p.len() {
        let finite = p.pos[i].iter().chain(p.vel[i].iter()).chain(p.omega[i].iter()).all(|v| v.is_finite());
        if !finite {
            return bad(format!("particle {} has a non-finite position, velocity or spin", p.id[i]));
        }
        if !(p.radius[i] > 0.0 && p.radius[i].is_finite() && p.mass[i] > 0.0 && p.mass[i].is_finite()) {
            return bad(format!("particle {} has radius {:e} m and mass {:e} kg; both must be positive and finite", p.id[i], p.radius[i], p.mass[i]));
        }
    }
    Ok(())
}

/// The particles as a legacy-VTK point cloud (ParaView and meshio read it):
/// points, `id`, `diameter`, `velocity`, `omega`. An unstructured grid of
/// vertex cells (VTK cell type 1), since meshio 5 reads no legacy POLYDATA.
pub fn write_vtk(p: &Particles, path: &Path) -> Result<()> {
    let n = p.len();
    let mut s = String::with_capacity(64 * n + 256);
    s.push_str("# vtk DataFile Version 3.0\nrust-dem particles\nASCII\nDATASET UNSTRUCTURED_GRID\n");
    let _ = writeln!(s, "POINTS {n} double");
    for x in &p.pos {
        let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
    }
    let _ = writeln!(s, "CELLS {n} {}", 2 * n);
    for i in 0..n {
        let _ = writeln!(s, "1 {i}");
    }
    let _ = writeln!(s, "CELL_TYPES {n}");
    s.push_str(&"1\n".repeat(n));
    let _ = writeln!(s, "POINT_DATA {n}");
    s.push_str("SCALARS id double 1\nLOOKUP_TABLE default\n");
    for id in &p.id {
        let _ = writeln!(s, "{id}");
    }
    s.push_str("SCALARS diameter double 1\nLOOKUP_TABLE default\n");
    for r in &p.radius {
        let _ = writeln!(s, "{:e}", 2.0 * r);
    }
    for (name, v) in [("velocity", &p.vel), ("omega", &p.omega)] {
        let _ = writeln!(s, "VECTORS {name} double");
        for x in v.iter() {
            let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
        }
    }
    fs::write(path, s).map_err(|e| io_err(path, e))
}

/// The figures of one line of the time series ([`World::figures`]: of the
/// whole scene, also when it is decomposed).
#[derive(Debug, Clone, Copy)]
pub struct Figures {
    /// Time [s].
    pub time: f64,
    /// Particles in the scene.
    pub particles: u64,
    /// Injected so far.
    pub injected: u64,
    /// Removed through outlets so far.
    pub removed: u64,
    /// Lost (tunnelled, left through a wall) so far.
    pub lost: u64,
    /// Contacts (pairs and walls) at the last evaluation.
    pub contacts: u64,
    /// Kinetic energy, translation and rotation [J].
    pub kinetic_energy: f64,
    /// Largest overlap / radius of the step.
    pub max_overlap_ratio: f64,
    /// Volume balance of the void fraction.
    pub volume: crate::coupling::VolumeBalance,
    /// Sub-steps of the step.
    pub substeps: usize,
    /// Damping-limited contact-steps so far.
    pub damping_limited: u64,
}

/// Appends one line per CFD step to `postProcessing/dem/<start>/dem.dat`.
pub struct TimeSeries {
    file: fs::File,
}

impl TimeSeries {
    /// Open (create) the series for a run starting at `start_name` (the
    /// OpenFOAM name of the start time, as function objects use it).
    pub fn open(case_dir: &Path, start_name: &str) -> Result<TimeSeries> {
        let dir = case_dir.join("postProcessing").join("dem").join(start_name);
        fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
        let path = dir.join("dem.dat");
        let mut file = fs::File::create(&path).map_err(|e| io_err(&path, e))?;
        writeln!(
            file,
            "# rust-dem time series\n# Time\tparticles\tinjected\tremoved\tlost\tcontacts\tkineticEnergy[J]\tmaxOverlapByRadius\tparticleVolume[m3]\tfieldVolume[m3]\tclippedVolume[m3]\tsubSteps\tdampingLimited"
        )
        .map_err(|e| io_err(&path, e))?;
        Ok(TimeSeries { file })
    }

    /// Append the current figures of `world` (a serial world; a decomposed
    /// one: [`World::figures`] on every rank, then [`Self::append_figures`]).
    pub fn append(&mut self, world: &World) -> Result<()> {
        self.append_figures(&world.figures())
    }

    /// Append one line of figures.
    pub fn append_figures(&mut self, f: &Figures) -> Result<()> {
        writeln!(
            self.file,
            "{:.9e}\t{}\t{}\t{}\t{}\t{}\t{:.6e}\t{:.4}\t{:.16e}\t{:.16e}\t{:.16e}\t{}\t{}",
            f.time,
            f.particles,
            f.injected,
            f.removed,
            f.lost,
            f.contacts,
            f.kinetic_energy,
            f.max_overlap_ratio,
            f.volume.particles,
            f.volume.field,
            f.volume.clipped,
            f.substeps,
            f.damping_limited
        )
        .map_err(|e| DemError::Io(format!("postProcessing/dem: {e}")))
    }
}
