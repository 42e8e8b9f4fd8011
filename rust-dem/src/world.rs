//! The DEM world: the state of one simulation (particles, walls, contacts
//! with their history, the fluid sample, the coupling sums) and the one
//! `step` that puts the stages in order (docs/architecture.md):
//!
//! insertion -> [integration (kick, drift) -> cell location -> broad phase
//! -> narrow phase + contact and fluid forces -> exchange sums] per
//! sub-step -> integration (last half kick) -> cell location, removal ->
//! void fraction.
//!
//! Each stage lives in its own module; this file only holds the state and
//! calls them.

use crate::Vec3;
use crate::broad_phase::{NeighbourList, Periodicity, particle_skins};
use crate::config::Settings;
use crate::contact::{ContactLaw, ContactLaws};
use crate::coupling::{self, CouplingFields, self_induced};
use crate::diagnostics::timers::lap;
use crate::diagnostics::{Guards, Warnings, overlap};
use crate::error::{DemError, Result};
use crate::fluid_forces::{FluidSample, interpolation};
use crate::forces::{self, ForceInputs, PairScratch};
use crate::geometry::{FoamMesh, Geometry, Walls};
use crate::insertion::{Injector, particle_file};
use crate::integration::{PAR_MIN, cells, verlet};
use crate::particles::Particles;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use crate::coupling::Exchange;
pub use crate::diagnostics::{StageTimers, Stats};

/// Below this many particles a step runs on one thread.
const SMALL_SCENE: usize = 2000;

/// Most DEM sub-steps one call of `evolve` may take: a CFD step this much
/// longer than the DEM step is a mistake (a deltaT in the wrong unit, a
/// stiffness far too high), and would otherwise run for days without a word.
pub const MAX_SUBSTEPS: f64 = 1e6;

/// The world's threads: a pool of the configured size and a one-thread
/// pool for small scenes, where waking more threads costs more than it saves.
struct Pools {
    large: Arc<rayon::ThreadPool>,
    small: Arc<rayon::ThreadPool>,
}

impl Pools {
    /// `threads` DEM threads (0: rayon's default, from RAYON_NUM_THREADS or
    /// the cores).
    fn new(threads: usize) -> Result<Pools> {
        // The worker threads never trap floating-point exceptions, whatever
        // the thread that created them did (fp_env.rs).
        let large = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .start_handler(|_| crate::fp_env::mask_this_thread())
            .thread_name(|k| format!("rust-dem-{k}"))
            .build()
            .map_err(|e| DemError::Input(format!("cannot start {threads} DEM threads: {e}")))?;
        let small = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .start_handler(|_| crate::fp_env::mask_this_thread())
            .thread_name(|_| "rust-dem-s".into())
            .build()
            .map_err(|e| DemError::Input(format!("cannot start a DEM thread: {e}")))?;
        Ok(Pools { large: Arc::new(large), small: Arc::new(small) })
    }

    /// The pool for a scene of `n` particles.
    fn for_scene(&self, n: usize) -> Arc<rayon::ThreadPool> {
        if n < SMALL_SCENE { self.small.clone() } else { self.large.clone() }
    }
}

/// Everything one DEM simulation owns.
pub struct World {
    /// Settings (from constant/demProperties).
    pub settings: Settings,
    /// Case directory (time series are written below it).
    pub case_dir: PathBuf,
    /// Particles.
    pub particles: Particles,
    /// Simulated time [s].
    pub time: f64,
    /// Next particle id.
    pub next_id: u64,
    /// DEM step limit [s].
    pub dem_dt: f64,
    /// Broad phase: the neighbour list with the contact histories.
    pub contacts: NeighbourList,
    /// Injector, if injection is on.
    pub injector: Option<Injector>,
    /// Map the particle volume to the void fraction after each step (a
    /// DEM-only run with no consumer of the field switches it off).
    pub void_fraction_on: bool,
    /// Plug-monitor state (reference velocity, blockage), kept in the
    /// restart state.
    pub monitor_state: Option<crate::monitor::MonitorState>,
    /// A decomposed run's split of the mesh (set by the solver): the cloud
    /// is written per processor too.
    pub decomposition: Option<crate::io::cloud::Decomposition>,
    /// This rank's part when the DEM itself is decomposed over MPI ranks
    /// (the DEM-only runner under mpirun; parallel.rs): the particles are
    /// `[owned | ghosts]`.
    pub parallel: Option<crate::parallel::Decomposed>,
    /// Statistics.
    pub stats: Stats,
    /// Time per stage.
    pub timers: StageTimers,
    /// Run-time checks of the step (contact time, displacement, tunnelling).
    pub guards: Guards,
    /// Largest gamma_n dt / m* of any contact so far (see
    /// `forces::ContactStats::contact_damping`; above 1 it is warned).
    pub max_contact_damping: f64,
    /// Mesh, walls, periodic box (once the mesh is set).
    geometry: Option<Geometry>,
    /// Contact laws of pairs and walls.
    laws: ContactLaws,
    /// The fluid of the current CFD step.
    fluid: FluidSample,
    /// Void fraction and exchange sums.
    coupling: CouplingFields,
    /// Per-pair scratch of the force evaluation.
    scratch: PairScratch,
    /// Where each particle's cell was last found (cells::update).
    cell_margins: Vec<cells::CellMargin>,
    /// Once-printed warnings.
    warnings: Warnings,
    /// Largest overlap / radius of the latest force evaluation (1 before the
    /// first): a bound on every wall overlap at the positions before a drift.
    last_overlap_ratio: f64,
    /// The measured kernel of the self-induced velocity correction, when on.
    wake_kernel: Option<Arc<self_induced::Kernel>>,
    /// The DEM sub-step of the last CFD step [s] (0 before the first).
    last_h: f64,
    /// When the LIGGGHTS dumps are due (output/dumpInterval), from the
    /// first step of this run on.
    dumps: Option<crate::io::dump::DumpSchedule>,
    pools: Pools,
}

/// The self-induced velocity of the particles that changed cell within a
/// step, for their new cell.
fn wake_refresh(p: &mut Particles, geo: &Geometry, k: &self_induced::Kernel, fluid: &FluidSample) {
    let (mesh, per) = (&geo.mesh, &geo.per);
    p.wake.par_iter_mut().zip(p.cell.par_iter()).with_min_len(1024).for_each(|(w, &c)| {
        if w.r_cell != c as u32 {
            let at = mesh.cell_centres[c];
            let u_free = fluid.cells[c].u - w.r;
            w.r = self_induced::velocity(k, per, &mesh.cell_centres, w, &at, mesh.cell_volumes[c], &u_free);
            w.r_cell = c as u32;
        }
    });
}

/// Sum the exchange sums of a decomposed DEM over its ranks.
fn reduce_sums(sums: &mut coupling::ExchangeSums, comm: &crate::parallel::Comm) {
    let n = sums.beta.len();
    let mut flat = Vec::with_capacity(7 * n);
    flat.extend_from_slice(&sums.beta);
    for v in sums.beta_v.iter().chain(&sums.explicit) {
        flat.extend_from_slice(v.as_slice());
    }
    comm.sum(&mut flat);
    sums.beta.copy_from_slice(&flat[..n]);
    for (k, v) in sums.beta_v.iter_mut().chain(sums.explicit.iter_mut()).enumerate() {
        let at = n + 3 * k;
        *v = Vec3::new(flat[at], flat[at + 1], flat[at + 2]);
    }
}

/// Add what each particle gave the fluid at the last force evaluation
/// (`exchange`, see forces::PairScratch) to its wake, over rho.
fn wake_record(p: &mut Particles, exchange: &[(f64, Vec3)], fluid: &FluidSample) {
    let inv_rho = 1.0 / fluid.props.rho;
    let (cells, vel) = (&p.cell, &p.vel);
    p.wake.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, w)| {
        let (beta, explicit) = exchange[i];
        // The fluid receives minus the drag: beta (U_cell - v - R) plus
        // the explicit part (lift, interpolation; see forces::evaluate).
        w.f_step -= ((fluid.cells[cells[i]].u - vel[i] - w.r) * beta + explicit) * inv_rho;
        w.n_sub += 1;
    });
}

impl World {
    /// A world for the case in `case_dir`, reading `constant/demProperties`
    /// and `constant/g` there.
    pub fn from_case(case_dir: &Path) -> Result<World> {
        let settings = Settings::read_case(case_dir)?;
        let gravity = crate::config::read_gravity(case_dir)?;
        Self::new(settings, gravity, case_dir)
    }

    /// A world from settings.
    pub fn new(settings: Settings, gravity: Vec3, case_dir: &Path) -> Result<World> {
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(DemError::Input(format!("gravity {:?} is not finite", gravity.as_slice())));
        }
        let dem_dt = settings.dem_time_step()?;
        let laws = ContactLaw::from_settings(&settings);
        let wake_kernel = match &settings.coupling.self_induced_kernel {
            Some(f) => Some(Arc::new(self_induced::Kernel::read(&case_dir.join(f)).map_err(|e| {
                DemError::Input(format!("{}, coupling.selfInducedKernel: {e}", settings.source.display()))
            })?)),
            None => None,
        };
        let threads = match settings.threads {
            0 => std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.parse().ok()).unwrap_or(0),
            n => n,
        };
        Ok(World {
            case_dir: case_dir.to_path_buf(),
            particles: Particles::default(),
            time: 0.0,
            next_id: 0,
            dem_dt,
            contacts: NeighbourList::default(),
            injector: None,
            void_fraction_on: true,
            monitor_state: None,
            decomposition: None,
            parallel: None,
            stats: Stats::default(),
            timers: StageTimers::default(),
            guards: Guards::default(),
            max_contact_damping: 0.0,
            geometry: None,
            laws,
            fluid: FluidSample::new(0, gravity),
            coupling: CouplingFields::new(0),
            scratch: PairScratch::default(),
            cell_margins: Vec::new(),
            warnings: Warnings::default(),
            last_overlap_ratio: 1.0,
            wake_kernel,
            last_h: 0.0,
            dumps: None,
            pools: Pools::new(threads)?,
            settings,
        })
    }

    /// Hand over the fluid mesh: builds the walls from the wall patches, the
    /// periodic box from the mesh bounds and the injector on its patch.
    pub fn set_mesh(&mut self, mesh: FoamMesh) -> Result<()> {
        let src = self.settings.source.display().to_string();
        let names: Vec<String> = match &self.settings.walls.patches {
            Some(p) => p.clone(),
            None => mesh.patches.iter().filter(|p| p.kind == "wall").map(|p| p.name.clone()).collect(),
        };
        let r = self.settings.particles.radius();
        let mut triangles = crate::geometry::walls::patch_triangles(&mesh, &names, &src)?;
        for file in &self.settings.walls.stl {
            triangles.extend(crate::geometry::walls::read_stl(&self.case_dir.join(file))?);
        }
        let walls = Walls::from_triangles(triangles, mesh.bounds, r + self.settings.skin);
        let (lo, hi) = mesh.bounds;
        let per = Periodicity { lo, len: hi - lo, axes: self.settings.periodic };
        for k in 0..3 {
            if per.axes[k] && per.len[k] < 2.0 * self.settings.particles.diameter {
                return Err(DemError::Input(format!(
                    "{src}: periodic axis {} is {:e} m long, less than two particle diameters",
                    ["x", "y", "z"][k],
                    per.len[k]
                )));
            }
        }
        // A periodic axis must not be bounded by walls or open patches: the
        // particles at the two ends would touch across the domain.
        for k in (0..3).filter(|&k| per.axes[k]) {
            let tol = 1e-9 * per.len[k].max(f64::MIN_POSITIVE);
            for p in mesh.patches.iter().filter(|p| p.kind == "wall" || p.kind == "patch") {
                let bounds_axis = (p.start..p.start + p.size).any(|f| {
                    let (n, c) = (mesh.face_normals[f], mesh.face_centres[f]);
                    n[k].abs() > 0.99 * n.norm() && ((c[k] - lo[k]).abs() < tol || (c[k] - hi[k]).abs() < tol)
                });
                if bounds_axis {
                    return Err(DemError::Input(format!(
                        "{src}: 'periodic' has axis {}, but patch '{}' (type {}) bounds the mesh along it; \
                         a periodic axis needs the mesh's faces there to be empty or cyclic patches (or remove the axis from 'periodic')",
                        ["x", "y", "z"][k],
                        p.name,
                        p.kind
                    )));
                }
            }
        }
        let mut outflow = vec![false; mesh.patches.len()];
        for name in &self.settings.coupling.outlet_patches {
            match mesh.patch_index(name) {
                Some(i) => outflow[i] = true,
                None => {
                    let have: Vec<&str> = mesh.patches.iter().map(|p| p.name.as_str()).collect();
                    return Err(DemError::Input(format!(
                        "{src}, dictionary 'coupling': outlet patch '{name}' is not in the mesh; the mesh has patches: {}",
                        have.join(", ")
                    )));
                }
            }
        }
        // Particles also leave through every non-wall, non-empty patch that
        // is not periodic (e.g. back out through an inlet).
        for (i, p) in mesh.patches.iter().enumerate() {
            if p.kind == "patch" {
                outflow[i] = true;
            }
        }
        self.injector = match &self.settings.injection {
            Some(props) => Some(Injector::new(props, &mesh, &src)?),
            None => None,
        };
        if let Some(k) = &self.wake_kernel {
            let off = k.check_mesh(&mesh)?;
            crate::diagnostics::messages::info(&format!(
                "self-induced velocity correction: kernel {} ({:.4e} x {:.4e} x {:.4e} m cells, reach {:?}, {} steps of {:e} s, nu {:e} m2/s); \
                 {:.1} % of the mesh's cells differ from its cells by more than 10 % along an axis (their response is scaled by the cell volume)",
                k.source, k.cell.x, k.cell.y, k.cell.z, k.reach, k.window(), k.dt, k.nu, 100.0 * off
            ));
        }
        let n = mesh.n_cells();
        self.fluid.cells = FluidSample::new(n, self.fluid.props.g).cells;
        self.coupling = CouplingFields::new(n);
        self.geometry = Some(Geometry { mesh, walls, per, outflow });
        if let Some(file) = self.settings.initial_particles.clone() {
            if self.particles.is_empty() {
                self.load_particles(&self.case_dir.join(file))?;
            }
        }
        // The void fraction of the particles present at the start, so that
        // the first d(alpha)/dt sees no jump from an empty field.
        self.refresh_void_fraction();
        Ok(())
    }

    /// Add a particle of the settings' size at `pos` with velocity `vel`;
    /// returns its id. Refused outside the mesh.
    pub fn add_particle(&mut self, pos: Vec3, vel: Vec3) -> Result<u64> {
        let r = self.settings.particles.radius();
        let m = self.settings.particles.mass();
        self.add_particle_sized(pos, vel, r, m)
    }

    /// Add a particle of radius `r` [m] and mass `m` [kg]; returns its id.
    pub fn add_particle_sized(&mut self, mut pos: Vec3, vel: Vec3, r: f64, m: f64) -> Result<u64> {
        let Some(geo) = self.geometry.as_ref() else {
            return Err(DemError::State("add_particle called before the mesh was set".into()));
        };
        if !(r > 0.0 && m > 0.0 && pos.iter().chain(vel.iter()).all(|v| v.is_finite())) {
            return Err(DemError::Input(format!("particle at {:?}: radius and mass must be positive and values finite", pos.as_slice())));
        }
        geo.per.wrap(&mut pos);
        let cell = match geo.mesh.search(&pos) {
            Some(c) => c,
            None => return Err(DemError::Input(format!("particle at {:?} is outside the mesh", pos.as_slice()))),
        };
        self.contacts.invalidate(&self.particles);
        let id = self.next_id;
        self.next_id += 1;
        self.particles.push(id, pos, vel, r, m, cell);
        Ok(id)
    }

    /// Add the particles listed in `path`: one per line, `x y z`,
    /// `x y z radius` or `x y z radius vx vy vz` [m, m/s], `#` comments. Particles overlapping a wall are
    /// refused with their line number.
    pub fn load_particles(&mut self, path: &Path) -> Result<usize> {
        let (radius, rho) = (self.settings.particles.radius(), self.settings.particles.density);
        let lines = particle_file::read(path, radius, rho, |e| self.add_particle_sized(e.pos, e.vel, e.radius, e.mass).map(|_| ()))?;
        let n = lines.len();
        // Overlaps: a settled bed has small ones; one above overlapWarning
        // of the radius means a bad file and is refused.
        let (worst, where_) = match self.geometry.as_ref() {
            Some(geo) => overlap::worst(&self.particles, geo, self.particles.len() - n),
            None => (0.0, (0, None)),
        };
        let limit = self.settings.contact.overlap_warning;
        if worst > limit {
            let (a, b) = where_;
            let what = match b {
                Some(b) => format!("particles on lines {} and {}", lines[a], lines[b]),
                None => format!("the particle on line {} and a wall", lines[a]),
            };
            return Err(DemError::Input(format!(
                "{}: {what} overlap by {:.0} % of the radius (overlapWarning {:.0} %); move them apart",
                path.display(),
                100.0 * worst,
                100.0 * limit
            )));
        }
        if worst > 0.0 {
            crate::diagnostics::messages::info(&format!("{}: {n} particles, largest initial overlap {:.2} % of the radius", path.display(), 100.0 * worst));
        }
        Ok(n)
    }

    /// The mesh (after `set_mesh`).
    pub fn mesh(&self) -> Option<&FoamMesh> {
        self.geometry.as_ref().map(|g| &g.mesh)
    }

    /// The wall triangles (after `set_mesh`).
    pub fn walls(&self) -> Option<&Walls> {
        self.geometry.as_ref().map(|g| &g.walls)
    }

    /// The periodic box (after `set_mesh`).
    pub fn periodicity(&self) -> Option<&Periodicity> {
        self.geometry.as_ref().map(|g| &g.per)
    }

    /// True when the solver must pass curl(U) (lift is on).
    pub fn needs_curl(&self) -> bool {
        self.settings.coupling.forces.lift
    }

    /// Set the fluid fields of the coming step. `u`, `grad_p`: 3 values per
    /// cell; `curl_u`: 3 per cell or None when lift is off; rho [kg/m^3],
    /// nu [m^2/s] kinematic viscosity.
    pub fn set_fluid(&mut self, u: &[f64], grad_p: &[f64], curl_u: Option<&[f64]>, rho: f64, nu: f64) -> Result<()> {
        let n = self.fluid.cells.len();
        let Some(geo) = self.geometry.as_ref() else {
            return Err(DemError::State("set_fluid called before the mesh was set".into()));
        };
        if u.len() != 3 * n || grad_p.len() != 3 * n || curl_u.is_some_and(|c| c.len() != 3 * n) {
            return Err(DemError::Input(format!("fluid fields must have 3 x {n} values (one vector per cell)")));
        }
        if !(rho > 0.0 && rho.is_finite() && nu > 0.0 && nu.is_finite()) {
            return Err(DemError::Input(format!("fluid density {rho} and viscosity {nu} must be positive")));
        }
        // A non-finite fluid is the fluid solver's failure: name it, before
        // it makes the particles non-finite and the DEM step takes the blame.
        for (what, f) in [("velocity U", Some(u)), ("pressure gradient", Some(grad_p)), ("curl(U)", curl_u)] {
            if let Some(k) = f.and_then(|f| f.iter().position(|x| !x.is_finite())) {
                let c = k / 3;
                return Err(DemError::Physics(format!(
                    "the fluid {what} handed to the DEM is not finite in cell {c} (centre {:?} m) at t = {} s: \
                     the fluid solution diverged (check the CFD step's Courant number and the solver's residuals)",
                    geo.mesh.cell_centres[c].as_slice(),
                    self.time
                )));
            }
        }
        if self.needs_curl() && curl_u.is_none() {
            return Err(DemError::Input("lift is on: curl(U) must be passed".into()));
        }
        let mu = rho * nu;
        if let Some(given) = self.settings.fluid_viscosity {
            let lubricated = self.settings.contact.lubrication != crate::config::Lubrication::None;
            if lubricated && !self.warnings.viscosity_overridden && (given - mu).abs() > 1e-6 * mu {
                self.warnings.viscosity_overridden = true;
                crate::diagnostics::messages::warning(&format!(
                    "{}: fluidViscosity {given} Pa s is not used: the lubrication law takes the fluid's \
                     viscosity rho nu = {mu:.6e} Pa s (constant/transportProperties). Remove fluidViscosity, or make the two agree. Printed once.",
                    self.settings.source.display()
                ));
            }
        }
        if let Some(k) = &self.wake_kernel {
            if !self.warnings.wake_viscosity && (k.nu - nu).abs() > 0.01 * nu {
                self.warnings.wake_viscosity = true;
                crate::diagnostics::messages::warning(&format!(
                    "{}: the self-induced kernel was measured at nu {:e} m2/s, the fluid's is {nu:e} m2/s: \
                     the correction is off by about their ratio; make the kernel again (tools/makeSelfInducedKernel CASE). Printed once.",
                    k.source, k.nu
                ));
            }
        }
        self.fluid.set(u, grad_p, curl_u, &self.coupling.alpha, rho, mu);
        if self.settings.coupling.forces.interpolate {
            interpolation::velocity_gradients(&geo.mesh, &mut self.fluid.cells);
        }
        self.laws.set_viscosity(mu);
        Ok(())
    }

    /// Advance the particles from `self.time` by `dt` (one CFD step) in equal
    /// sub-steps no longer than the DEM step; the exchange sums cover them.
    pub fn evolve(&mut self, dt: f64) -> Result<()> {
        let Some(geo) = self.geometry.take() else {
            return Err(DemError::State("evolve called before the mesh was set".into()));
        };
        // The whole step runs inside the world's pool: its parallel loops
        // then need no hop between threads.
        if let (Some(interval), None) = (self.settings.output.dump_interval, self.dumps) {
            self.dumps = Some(crate::io::dump::DumpSchedule::new(interval, self.time));
        }
        let pool = self.pools.for_scene(self.particles.len());
        let result = pool.install(|| self.step(&geo, dt));
        self.geometry = Some(geo);
        result?;
        let due = self.dumps.as_mut().is_some_and(|d| d.due(self.time, 1e-6 * dt));
        if due { self.dump() } else { Ok(()) }
    }

    /// Write the particles as a LIGGGHTS `dump custom` file now
    /// (`postProcessing/dem/dump/dump<step>.liggghts`, io::dump); in a
    /// decomposed run rank 0 writes the whole scene (every rank calls it).
    pub fn dump(&self) -> Result<()> {
        let Some(geo) = self.geometry.as_ref() else {
            return Err(DemError::State("dump called before the mesh was set".into()));
        };
        let h = if self.last_h > 0.0 { self.last_h } else { self.dem_dt };
        let step = (self.time / h).round().max(0.0) as u64;
        let path = crate::io::dump::dir_of(&self.case_dir).join(format!("dump{step}.liggghts"));
        match &self.parallel {
            None => crate::io::dump::write_dump(&self.particles, &geo.per, step, &path),
            Some(par) => {
                let active = Default::default();
                match par.gather(&self.particles, &self.contacts, &active)? {
                    Some(g) => crate::io::dump::write_dump(&g.particles, &geo.per, step, &path),
                    None => Ok(()),
                }
            }
        }
    }

    /// One CFD step: the stages in order.
    fn step(&mut self, geo: &Geometry, dt: f64) -> Result<()> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(DemError::Input(format!("CFD time step {dt} must be positive")));
        }
        let ratio = (dt / self.dem_dt) * (1.0 - 1e-12);
        if ratio > MAX_SUBSTEPS {
            return Err(DemError::Input(format!(
                "a CFD step of {dt:e} s needs {ratio:.3e} DEM sub-steps of {:e} s, more than the {MAX_SUBSTEPS:e} one step may take: \
                 reduce the CFD step (deltaT in system/controlDict), or the contact stiffness (youngsModulus in {}), which sets the DEM step",
                self.dem_dt,
                self.settings.source.display()
            )));
        }
        let n_sub = ratio.ceil().max(1.0) as usize;
        let h = dt / n_sub as f64;
        self.last_h = h;
        self.coupling.sums.reset(geo.mesh.n_cells());
        self.stats.max_overlap_ratio = 0.0;
        self.stats.substeps = n_sub;
        if let Some(tp) = &self.settings.contact.temperature {
            self.laws.apply_temperature(tp, self.time, self.settings.contact.wall_ratio);
        }
        self.insert(geo, dt)?;
        if let Some(k) = self.wake_kernel.clone() {
            if !self.warnings.wake_step && (k.dt - dt).abs() > 1e-6 * dt {
                self.warnings.wake_step = true;
                crate::diagnostics::messages::warning(&format!(
                    "{}: the self-induced kernel was measured with a CFD step of {:e} s, this step is {dt:e} s: \
                     its lags are read as steps of this one; make the kernel again for the case's deltaT. Printed once.",
                    k.source, k.dt
                ));
            }
            let t0 = std::time::Instant::now();
            self.wake_begin(geo, &k);
            lap(&mut self.timers.coupling, t0);
        }
        let watch = self.watch_speed(h)?;

        let exchange = self.settings.coupling.forces.drag || self.settings.coupling.forces.lift;
        // Velocity Verlet with the two half kicks between sub-steps fused
        // into one pass with the drift: memory is read once per sub-step.
        for s in 0..n_sub {
            let t0 = std::time::Instant::now();
            self.drift(geo, if s == 0 { 0.5 * h } else { h }, h, watch)?;
            lap(&mut self.timers.integrate, t0);
            if exchange {
                // With fluid forces, cells follow the particles every sub-step
                // (the drag and its reaction belong to the cell a particle is in).
                let t0 = std::time::Instant::now();
                cells::update(&mut self.particles, geo, &mut self.cell_margins);
                lap(&mut self.timers.locate, t0);
                if let Some(k) = &self.wake_kernel {
                    wake_refresh(&mut self.particles, geo, k, &self.fluid);
                }
            }
            self.compute_forces(geo, h)?;
            let fraction = self.dem_dt / self.settings.particles.rayleigh_time();
            overlap::check_limit(self.last_overlap_ratio, &self.particles, geo, self.time, fraction, &self.settings.source)?;
            if exchange {
                // The velocities the drag of this sub-step was computed with.
                let t0 = std::time::Instant::now();
                let owned = self.owned();
                coupling::exchange::accumulate(&mut self.coupling.sums, &self.particles, &self.scratch.exchange, self.wake_kernel.is_some(), owned);
                if self.wake_kernel.is_some() {
                    wake_record(&mut self.particles, &self.scratch.exchange, &self.fluid);
                }
                lap(&mut self.timers.coupling, t0);
            }
            self.time += h;
        }
        let t0 = std::time::Instant::now();
        verlet::kick(&mut self.particles, 0.5 * h);
        self.check_finite()?;
        lap(&mut self.timers.integrate, t0);
        // Without fluid forces cells are needed only once per CFD step (for
        // the void fraction and removal at outlets).
        let t0 = std::time::Instant::now();
        let owned = self.owned();
        let removed = cells::locate(&mut self.particles, &mut self.contacts, geo, self.time, owned);
        if let Some(par) = self.parallel.as_mut() {
            par.owned -= (removed.outflow + removed.lost) as usize;
        }
        self.stats.removed += removed.outflow;
        self.stats.lost += removed.lost;
        let t0 = lap(&mut self.timers.locate, t0);

        if let Some(par) = self.parallel.as_ref().filter(|_| exchange) {
            // Each rank summed what its own particles gave: the fluid gets
            // the sum over the ranks.
            reduce_sums(&mut self.coupling.sums, &par.comm);
        }
        // Void fraction from the end-of-step positions.
        if self.void_fraction_on {
            let owned = self.owned();
            let comm = self.parallel.as_ref().map(|p| &p.comm);
            self.stats.volume = self.coupling.map_volume(geo, &self.particles, owned, &self.settings.coupling, comm);
            lap(&mut self.timers.coupling, t0);
        }
        self.warnings.overlap(self.stats.max_overlap_ratio, self.settings.contact.overlap_warning, self.time);
        Ok(())
    }

    /// Start of a CFD step of `dt` with the self-induced correction on: each
    /// particle's last force becomes history, and its self-induced
    /// velocity for this step is computed (coupling::self_induced).
    fn wake_begin(&mut self, geo: &Geometry, k: &self_induced::Kernel) {
        let (mesh, per, fluid) = (&geo.mesh, &geo.per, &self.fluid.cells);
        let cell = &self.particles.cell;
        self.particles.wake.par_iter_mut().zip(cell.par_iter()).with_min_len(256).for_each(|(w, &c)| {
            let at = mesh.cell_centres[c];
            // The stream the particle's wake lives in: its cell's velocity
            // less its own wake of the last step.
            let u_free = fluid[c].u - w.r;
            self_induced::age(k, per, &mesh.cell_centres, w, c, &at);
            w.r = self_induced::velocity(k, per, &mesh.cell_centres, w, &at, mesh.cell_volumes[c], &u_free);
            w.r_cell = c as u32;
        });
    }

    /// Insertion stage: the particles due in a CFD step of `dt` [s], with
    /// their forces before the first half kick.
    fn insert(&mut self, geo: &Geometry, dt: f64) -> Result<()> {
        let Some(inj) = self.injector.as_mut() else { return Ok(()) };
        let r = self.settings.particles.radius();
        let m = self.settings.particles.mass();
        let fluid = &self.fluid.cells;
        // Indices change when particles are added: keep the contact
        // histories by id first.
        let u = |c: usize| fluid[c].u;
        let rate = inj.rate(&geo.mesh, &u, self.settings.particles.volume());
        if inj.due(self.time, dt, rate) {
            self.contacts.invalidate(&self.particles);
        }
        let t0 = std::time::Instant::now();
        let placed = match self.parallel.as_mut() {
            None => inj.inject(self.time, dt, &mut self.particles, &geo.mesh, &geo.walls, &geo.per, (r, m), &u, rate, &mut self.next_id),
            Some(par) => {
                // Decomposed: every rank runs the same injector on the same
                // particles (those of all ranks that can stand in the way),
                // so all place the same particles with the same ids; each
                // keeps those in its cells.
                let mut view = if inj.due(self.time, dt, rate) {
                    let reach = inj.reach(r);
                    let p = &self.particles;
                    par.gather_where(p, |i| crate::parallel::box_dist2(&p.pos[i], &reach, &geo.per).sqrt() < r + p.radius[i])?
                } else {
                    Particles::default()
                };
                let n0 = view.len();
                let placed = inj.inject(self.time, dt, &mut view, &geo.mesh, &geo.walls, &geo.per, (r, m), &u, rate, &mut self.next_id);
                if placed > 0 {
                    self.contacts.invalidate(&self.particles);
                    self.particles.truncate(par.owned);
                    let me = par.comm.rank();
                    for k in n0..view.len() {
                        if par.split.owner(&view.pos[k], view.cell[k]) == me {
                            self.particles.push(view.id[k], view.pos[k], view.vel[k], view.radius[k], view.mass[k], view.cell[k]);
                            par.owned += 1;
                        }
                    }
                }
                // The scene's count is the sum over the ranks: rank 0's.
                if par.comm.is_master() { placed } else { 0 }
            }
        };
        lap(&mut self.timers.insertion, t0);
        self.stats.injected += placed as u64;
        if self.parallel.is_some() || placed > 0 {
            // New particles get their forces before the first half kick (in
            // a decomposed run, on every rank when one placed any).
            let any = match self.parallel.as_ref() {
                Some(par) => par.comm.any(placed > 0),
                None => true,
            };
            if any {
                self.compute_forces(geo, 0.0)?;
            }
        }
        Ok(())
    }

    /// The speed above which a particle's contacts would be resolved by too
    /// few steps of `h` [s], or it would move more than a radius per step
    /// (for the smallest particle, whose contacts are the shortest); checks
    /// linear contacts against the step first.
    fn watch_speed(&mut self, h: f64) -> Result<f64> {
        let (r_min, m_min) = self.particles.radius.iter().zip(&self.particles.mass).fold((f64::MAX, f64::MAX), |a, (&r, &m)| if r < a.0 { (r, m) } else { a });
        if self.particles.is_empty() {
            return Ok(f64::INFINITY);
        }
        let (pair, wall) = (&self.laws.pair.normal, &self.laws.wall.normal);
        self.guards.check_linear(h, pair, wall, r_min, m_min)?;
        Ok(Guards::watch_speed(h, pair, wall, r_min, m_min))
    }

    /// Integration stage of a sub-step: kick by `k` [s] and drift by `h` [s]
    /// ([`verlet::kick_drift`]), then what the drift found: a non-finite
    /// state is an error naming the particle; a wrapped particle gets the
    /// wall candidates of its new side; a tunnelled one is removed and
    /// counted as lost; the fastest one faster than `watch` [m/s] has its
    /// speed checked against the step ([`Guards::check_step`]).
    fn drift(&mut self, geo: &Geometry, k: f64, h: f64, watch: f64) -> Result<()> {
        let mut flags = verlet::kick_drift(&mut self.particles, &self.contacts, geo, self.last_overlap_ratio, k, h, watch);
        // A ghost's drift is replaced by its owner's before the next force
        // evaluation; only the owner acts on what its drift found.
        let owned = self.owned();
        flags.retain(|f| f.i < owned);
        if let Some(f) = flags.iter().find(|f| !f.finite) {
            return Err(self.non_finite(f.i));
        }
        let fastest = verlet::fastest(&self.particles, &flags);
        if !flags.is_empty() && !geo.walls.triangles.is_empty() {
            for f in flags.iter().filter(|f| f.wrapped) {
                let x = self.particles.pos[f.i];
                self.contacts.add_wall_candidates(f.i, &x, self.particles.radius[f.i], &geo.walls);
            }
        }
        let lost = verlet::remove_tunnelled(&mut self.particles, &mut self.contacts, geo, &flags, self.time + h, h);
        self.stats.lost += lost;
        self.guards.crossings += lost;
        if let Some(par) = self.parallel.as_mut() {
            par.owned -= lost as usize;
        }
        if let Some(fast) = fastest {
            let tr = self.settings.particles.rayleigh_time();
            self.guards.check_step(&fast, h, &self.laws.pair.normal, &self.laws.wall.normal, tr, self.time + h)?;
        }
        Ok(())
    }

    /// Broad phase (a rebuild when particles moved far enough), then the
    /// narrow phase with the contact, fluid and body forces at the current
    /// positions, for a sub-step of `h` [s] (0: after an insertion).
    fn compute_forces(&mut self, geo: &Geometry, h: f64) -> Result<()> {
        let skin = self.settings.skin;
        let t0 = std::time::Instant::now();
        if let Some(par) = self.parallel.as_mut() {
            // A restart on as many ranks as the run that wrote the state:
            // its ghosts and lists of the last build, made again.
            if let Some((build, skins)) = par.restore_ghosts(&mut self.particles, &geo.per)? {
                self.contacts.restore_build = Some(build);
                self.contacts.restore_skins = Some(skins);
                self.contacts.rebuild(&mut self.particles, &geo.walls, skin, None, &geo.per);
            }
            // Decomposed: one rebuild on every rank when one needs it (with
            // the migration and the new ghosts), else the ghosts' update.
            let local = par.needs_rebuild(&self.contacts, &self.particles, &geo.per);
            if par.comm.any(local) {
                if matches!(par.split, crate::parallel::Split::Cells { .. }) {
                    // Ownership goes by cell: the cells of now (without
                    // fluid forces they are found only at the end of a step).
                    cells::update(&mut self.particles, geo, &mut self.cell_margins);
                }
                let adaptive = self.settings.adaptive_skin.then_some(self.dem_dt);
                let skins = par.redistribute(&mut self.particles, &mut self.contacts, &geo.per, skin, adaptive)?;
                self.contacts.rebuild(&mut self.particles, &geo.walls, skin, skins.as_deref(), &geo.per);
            } else {
                par.forward(&mut self.particles)?;
            }
        } else {
            // After a restart the first build restores the lists of the run that
            // wrote the state; that run may have rebuilt them right here.
            while self.contacts.needs_rebuild(&self.particles.pos, &geo.per) {
                let skins = self.settings.adaptive_skin.then(|| particle_skins(&self.particles.vel, skin, self.dem_dt));
                if !self.contacts.rebuild(&mut self.particles, &geo.walls, skin, skins.as_deref(), &geo.per) {
                    break;
                }
            }
        }
        let owned = self.owned();
        let t0 = lap(&mut self.timers.neighbour_list, t0);
        let inp = ForceInputs {
            centres: &geo.mesh.cell_centres,
            laws: &self.laws,
            walls: &geo.walls,
            per: &geo.per,
            gravity: self.fluid.props.g,
            forces: self.settings.coupling.forces,
            fluid: &self.fluid.cells,
            fluid_props: &self.fluid.props,
            dt: h,
            wake_on: self.wake_kernel.is_some(),
            owned,
        };
        let st = forces::evaluate(&mut self.particles, &mut self.contacts, &mut self.scratch, &inp);
        lap(&mut self.timers.forces, t0);
        self.stats.contacts = st.contacts;
        self.stats.max_overlap_ratio = self.stats.max_overlap_ratio.max(st.max_overlap_ratio);
        self.stats.damping_limited += st.damping_limited as u64;
        if h > 0.0 {
            self.max_contact_damping = self.max_contact_damping.max(st.contact_damping);
        }
        self.warnings.after_forces(&st, self.time, h);
        self.last_overlap_ratio = st.max_overlap_ratio;
        Ok(())
    }

    /// Decompose the DEM over the ranks of `comm`: `n` equal boxes per axis
    /// over the mesh's bounding box, one per rank. Every rank holds the
    /// whole scene when it is called (as read from the case or a state);
    /// each keeps what its box owns. Counters of the scene (injected,
    /// removed, lost) stay with rank 0, so that their sums are the scene's.
    pub fn decompose(&mut self, comm: crate::parallel::Comm, n: [usize; 3]) -> Result<()> {
        let Some(geo) = self.geometry.as_ref() else {
            return Err(DemError::State("decompose called before the mesh was set".into()));
        };
        let split = crate::parallel::Split::Boxes(crate::parallel::Domain::new(n, geo.per.lo, geo.per.len));
        self.decompose_with(comm, split)
    }

    /// Decompose the DEM by the cells of a decomposed mesh: `processor[c]`
    /// is the rank of cell c of this world's (undecomposed) mesh, among the
    /// ranks of the MPI run the host started (the solver's).
    pub fn decompose_cells(&mut self, comm: crate::parallel::Comm, processor: Vec<u32>) -> Result<()> {
        let Some(geo) = self.geometry.as_ref() else {
            return Err(DemError::State("decompose called before the mesh was set".into()));
        };
        let mesh = &geo.mesh;
        if processor.len() != mesh.n_cells() {
            return Err(DemError::Input(format!("the decomposition has {} cells, the mesh {}", processor.len(), mesh.n_cells())));
        }
        let n = comm.size();
        if let Some(c) = processor.iter().position(|&p| p as usize >= n) {
            return Err(DemError::Input(format!("cell {c}: processor {} is not in [0, {n})", processor[c])));
        }
        // Each processor's bounding box, from the points of its cells' faces.
        let mut bounds = vec![(Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)); n];
        for f in 0..mesh.owner.len() {
            for c in [Some(mesh.owner[f]), mesh.neighbour.get(f).copied()].into_iter().flatten() {
                let b = &mut bounds[processor[c] as usize];
                for x in mesh.face(f) {
                    b.0 = b.0.inf(&x);
                    b.1 = b.1.sup(&x);
                }
            }
        }
        self.decompose_with(comm, crate::parallel::Split::Cells { processor, bounds })
    }

    fn decompose_with(&mut self, comm: crate::parallel::Comm, split: crate::parallel::Split) -> Result<()> {
        let src = self.settings.source.display().to_string();
        if self.wake_kernel.is_some() {
            return Err(DemError::Input(format!(
                "{src}: coupling.selfInducedKernel is not built for a decomposed DEM yet (docs/parallel.md): remove it, set coupling/parallelDem master (the DEM whole on the first rank), or run as one process"
            )));
        }
        let mut par = crate::parallel::Decomposed::new(comm, split)?;
        par.keep_owned(&mut self.particles, &mut self.contacts);
        if !par.comm.is_master() {
            self.stats.clear_scene_counters();
        }
        self.parallel = Some(par);
        Ok(())
    }

    /// Particles of this process that are its own (all but the ghosts of a
    /// decomposed run).
    pub fn owned(&self) -> usize {
        self.parallel.as_ref().map_or(self.particles.len(), |p| p.owned)
    }

    /// The figures of the time series, of the whole scene: in a decomposed
    /// run summed (or the largest) over the ranks, which must all call it.
    pub fn figures(&self) -> crate::io::Figures {
        let n = self.owned();
        let p = &self.particles;
        // As Particles::kinetic_energy sums it (+ 0.0: an empty sum is -0.0).
        let ke = (0..n)
            .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared() + 0.5 * p.inertia(i) * p.omega[i].norm_squared())
            .sum::<f64>()
            + 0.0;
        let s = &self.stats;
        let mut f = crate::io::Figures {
            time: self.time,
            particles: n as u64,
            injected: s.injected,
            removed: s.removed,
            lost: s.lost,
            contacts: s.contacts as u64,
            kinetic_energy: ke,
            max_overlap_ratio: s.max_overlap_ratio,
            volume: s.volume,
            substeps: s.substeps,
            damping_limited: s.damping_limited,
        };
        if let Some(par) = &self.parallel {
            let mut sums = [f.particles as f64, f.injected as f64, f.removed as f64, f.lost as f64, f.contacts as f64, ke, f.damping_limited as f64];
            par.comm.sum(&mut sums);
            let mut top = [f.max_overlap_ratio];
            par.comm.max(&mut top);
            f.particles = sums[0] as u64;
            f.injected = sums[1] as u64;
            f.removed = sums[2] as u64;
            f.lost = sums[3] as u64;
            f.contacts = sums[4] as u64;
            f.kinetic_energy = sums[5];
            f.damping_limited = sums[6] as u64;
            f.max_overlap_ratio = top[0];
        }
        f
    }

    /// Recompute the void fraction from the particle positions (after a
    /// restart, so that an exchange before the next step is already right).
    pub fn refresh_void_fraction(&mut self) {
        if let Some(geo) = self.geometry.as_ref() {
            let owned = self.owned();
            let comm = self.parallel.as_ref().map(|p| &p.comm);
            self.stats.volume = self.coupling.map_volume(geo, &self.particles, owned, &self.settings.coupling, comm);
        }
    }

    fn check_finite(&self) -> Result<()> {
        let p = &self.particles;
        let finite = |i: usize| p.pos[i].iter().chain(p.vel[i].iter()).chain(p.omega[i].iter()).all(|v| v.is_finite());
        let bad = (0..p.len()).into_par_iter().with_min_len(PAR_MIN).find_first(|&i| !finite(i));
        match bad {
            Some(i) => Err(self.non_finite(i)),
            None => Ok(()),
        }
    }

    fn non_finite(&self, i: usize) -> DemError {
        let p = &self.particles;
        DemError::Physics(format!(
            "particle {} has a non-finite position, velocity or spin at t = {} s (cell {}); \
             the DEM step ({:e} s) may be too large for these contacts",
            p.id[i], self.time, p.cell[i], self.dem_dt
        ))
    }

    /// Write the coupling fields of the last step (averaged over its sub-steps).
    pub fn exchange(&self, out: Exchange<'_>) -> Result<()> {
        let Some(geo) = self.geometry.as_ref() else {
            return Err(DemError::State("exchange called before the mesh was set".into()));
        };
        coupling::exchange::write_fields(&geo.mesh, &self.coupling.sums, &self.coupling.alpha, out)
    }

    /// Sum over the particles of the drag they received in the last step,
    /// averaged over its sub-steps [N]: what the fluid must lose.
    pub fn drag_on_particles(&self) -> Vec3 {
        if self.geometry.is_none() {
            return Vec3::zeros();
        }
        coupling::exchange::drag_on_particles(&self.fluid.cells, &self.coupling.sums)
    }

    /// Particles deposited: slower than `speed` [m/s] and touching a wall or
    /// another particle (at rest on a wall or held in a cluster). Costs a
    /// cell-list pass over all particles: call it once per CFD step at most.
    /// In a decomposed run, the scene's count, on every rank (which must all
    /// call it).
    pub fn deposited(&self, speed: f64) -> usize {
        let n = match self.geometry.as_ref() {
            Some(geo) => crate::diagnostics::deposits::count(&self.particles, geo, speed, self.owned()),
            None => 0,
        };
        match self.parallel.as_ref() {
            Some(par) => {
                let mut v = [n as f64];
                par.comm.sum(&mut v);
                v[0] as usize
            }
            None => n,
        }
    }
}
