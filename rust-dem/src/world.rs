//! The DEM world: state (particles, walls, contact history, coupling sums)
//! and the one `evolve` function that puts the stages of a step in order.

use crate::Vec3;
use crate::config::Settings;
use crate::contact::ContactLaw;
use crate::coupling::{self, ExchangeSums, VolumeBalance};
use crate::error::{DemError, Result};
use crate::fluid::{FluidAtParticle, FluidProps};
use crate::guards::{Fastest, Guards};
use crate::forces::{self, ForceInputs, PairScratch};
use crate::injection::Injector;
use crate::mesh::{FoamMesh, Location};
use crate::neighbour::{NeighbourList, Periodicity};
use crate::particles::Particles;
use crate::walls::Walls;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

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

/// Overlap / radius at which a run stops (see `World::check_overlap_limit`).
const OVERLAP_LIMIT: f64 = 1.5;

/// Below this many particles a step runs on one thread.
const SMALL_SCENE: usize = 2000;

/// Smallest number of particles per parallel task in the cheap per-particle
/// loops (so that task overhead stays negligible).
const PAR_MIN: usize = 4096;

/// Wall time spent in each stage of the step [s], summed over the run.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimers {
    /// Neighbour-list builds (sorting, cell list, history transfer).
    pub neighbour_list: f64,
    /// Contact, fluid and body forces.
    pub forces: f64,
    /// Velocity and position updates.
    pub integrate: f64,
    /// Finding cells, removal at outlets.
    pub locate: f64,
    /// Void fraction and momentum exchange sums.
    pub coupling: f64,
    /// Insertion.
    pub insertion: f64,
}

/// The wall triangle (lowest index) the centre path `p0` -> `p1` of a
/// particle of radius `r` crosses, given its wall contacts at `p0` (`slots`,
/// when the neighbour list is current). A path up to the radius can only
/// cross a wall the particle overlaps by r - |p1 - p0| or more, one of its
/// contacts; a longer one (or no list) searches the wall bins. Rarely
/// called: kept out of line so that the drift loop stays small.
#[inline(never)]
fn wall_crossed(walls: &Walls, slots: Option<&[crate::neighbour::WallSlot]>, p0: &Vec3, p1: &Vec3, r: f64) -> Option<usize> {
    let d = (p1 - p0).norm();
    match slots {
        Some(slots) if d <= r => slots
            .iter()
            .filter(|s| s.overlap > 0.0 && s.overlap >= r - d)
            .map(|s| s.tri as usize)
            .filter(|&t| walls.triangles[t].crossed_by(p0, p1))
            .min(),
        _ => walls.crossing(p0, p1),
    }
}

/// Adds the time since `start` to `slot` and returns now.
#[inline]
fn lap(slot: &mut f64, start: std::time::Instant) -> std::time::Instant {
    let now = std::time::Instant::now();
    *slot += (now - start).as_secs_f64();
    now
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
    /// Statistics.
    pub stats: Stats,
    /// Neighbour list with the contact histories.
    pub contacts: NeighbourList,
    /// Time per stage.
    pub timers: StageTimers,
    /// Next particle id.
    pub next_id: u64,
    /// Injector, if injection is on.
    pub injector: Option<Injector>,
    /// DEM step limit [s].
    pub dem_dt: f64,
    /// Map the particle volume to the void fraction after each step (a
    /// DEM-only run with no consumer of the field switches it off).
    pub void_fraction_on: bool,
    /// Plug-monitor state (reference velocity, blockage), kept in the
    /// restart state.
    pub monitor_state: Option<crate::monitor::MonitorState>,
    /// Run-time checks of the step (contact time, displacement, tunnelling).
    pub guards: Guards,
    geometry: Option<Geometry>,
    laws: (ContactLaw, ContactLaw),
    gravity: Vec3,
    fluid_props: FluidProps,
    fluid: Vec<FluidAtParticle>,
    sums: ExchangeSums,
    solid: Vec<f64>,
    alpha: Vec<f64>,
    satellites: Vec<Vec3>,
    scratch: PairScratch,
    overlap_warned: bool,
    damping_warned: bool,
    overdamped_warned: bool,
    /// Largest gamma_n dt / m* of any contact so far (see
    /// `forces::ContactStats::contact_damping`; above 1 it is warned).
    pub max_contact_damping: f64,
    /// Largest overlap / radius of the latest force evaluation (1 before the
    /// first): a bound on every wall overlap at the positions before a drift.
    last_overlap_ratio: f64,
    pool: std::sync::Arc<rayon::ThreadPool>,
    /// A one-thread pool for small scenes, where waking more threads costs
    /// more than it saves.
    pool_small: std::sync::Arc<rayon::ThreadPool>,
}

/// Mesh-derived state, available once the mesh is set.
struct Geometry {
    mesh: FoamMesh,
    walls: Walls,
    per: Periodicity,
    /// Patch index -> particles leave through it (outlet or inlet patch).
    outflow: Vec<bool>,
}

/// Fields returned to the fluid for one CFD step.
pub struct Exchange<'a> {
    /// Void fraction per cell [-].
    pub voidfraction: &'a mut [f64],
    /// Implicit momentum coefficient Ksl [kg/(m^3 s)].
    pub ksl: &'a mut [f64],
    /// Particle velocity average Us [m/s] (3 per cell).
    pub us: &'a mut [f64],
    /// Explicit force on the particles per volume [N/m^3] (3 per cell);
    /// the fluid receives minus this.
    pub f_explicit: &'a mut [f64],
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
        let threads = match settings.threads {
            0 => std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.parse().ok()).unwrap_or(0),
            n => n,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("rust-dem-{k}"))
            .build()
            .map_err(|e| DemError::Input(format!("cannot start {threads} DEM threads: {e}")))?;
        Ok(World {
            case_dir: case_dir.to_path_buf(),
            particles: Particles::default(),
            time: 0.0,
            stats: Stats::default(),
            contacts: NeighbourList::default(),
            timers: StageTimers::default(),
            next_id: 0,
            injector: None,
            dem_dt,
            void_fraction_on: true,
            monitor_state: None,
            guards: Guards::default(),
            geometry: None,
            laws,
            gravity,
            fluid_props: FluidProps { rho: 1.0, mu: 1e-3, g: gravity },
            fluid: Vec::new(),
            sums: ExchangeSums::default(),
            solid: Vec::new(),
            alpha: Vec::new(),
            satellites: coupling::satellite_points(),
            scratch: PairScratch::default(),
            overlap_warned: false,
            damping_warned: false,
            overdamped_warned: false,
            max_contact_damping: 0.0,
            last_overlap_ratio: 1.0,
            pool: std::sync::Arc::new(pool),
            pool_small: std::sync::Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .thread_name(|_| "rust-dem-s".into())
                    .build()
                    .map_err(|e| DemError::Input(format!("cannot start a DEM thread: {e}")))?,
            ),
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
        let mut triangles = crate::walls::patch_triangles(&mesh, &names, &src)?;
        for file in &self.settings.walls.stl {
            triangles.extend(crate::walls::read_stl(&self.case_dir.join(file))?);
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
        let n = mesh.n_cells();
        self.fluid = vec![FluidAtParticle { u: Vec3::zeros(), grad_p: Vec3::zeros(), curl_u: Vec3::zeros(), alpha: 1.0, grad_u: nalgebra::Matrix3::zeros() }; n];
        self.alpha = vec![1.0; n];
        self.sums.reset(n);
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

    /// Add the particles listed in `path`: one per line, `x y z` or
    /// `x y z radius` [m], `#` comments. Particles overlapping a wall are
    /// refused with their line number.
    pub fn load_particles(&mut self, path: &Path) -> Result<usize> {
        let text = std::fs::read_to_string(path).map_err(|e| DemError::Io(format!("{}: {e}", path.display())))?;
        let rho = self.settings.particles.density;
        let mut n = 0;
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
            let r = if v.len() == 4 { v[3] } else { self.settings.particles.radius() };
            let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            self.add_particle_sized(Vec3::new(v[0], v[1], v[2]), Vec3::zeros(), r, m)
                .map_err(|e| DemError::Input(format!("{} line {}: {e}", path.display(), k + 1)))?;
            lines.push(k + 1);
            n += 1;
        }
        // Overlaps: a settled bed has small ones; one above overlapWarning
        // of the radius means a bad file and is refused.
        let (worst, where_) = self.worst_overlap(self.particles.len() - n);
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
            eprintln!("rust-dem: {}: {n} particles, largest initial overlap {:.2} % of the radius", path.display(), 100.0 * worst);
        }
        Ok(n)
    }

    /// Largest overlap / radius among the particles from index `first` on,
    /// with each other or the walls; and where (indices relative to `first`;
    /// None for a wall).
    fn worst_overlap(&self, first: usize) -> (f64, (usize, Option<usize>)) {
        match self.geometry.as_ref() {
            Some(geo) => self.worst_overlap_in(geo, first),
            None => (0.0, (0, None)),
        }
    }

    /// [`Self::worst_overlap`] with the geometry given (during a step).
    fn worst_overlap_in(&self, geo: &Geometry, first: usize) -> (f64, (usize, Option<usize>)) {
        let p = &self.particles;
        let pos = &p.pos[first..];
        let mut worst = (0.0, (0, None));
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let mut pairs = Vec::new();
        crate::neighbour::CellList::default().pairs(pos, 2.0 * r_max, &geo.per, &mut pairs);
        for (a, b) in pairs {
            let (a, b) = (a as usize, b as usize);
            let (ra, rb) = (p.radius[first + a], p.radius[first + b]);
            let ov = (ra + rb - geo.per.separation(&pos[a], &pos[b]).norm()) / ra.min(rb);
            if ov > worst.0 {
                worst = (ov, (a, Some(b)));
            }
        }
        for (a, x) in pos.iter().enumerate() {
            let r = p.radius[first + a];
            for &t in geo.walls.candidates(x) {
                let ov = (r - (x - geo.walls.triangles[t].closest_point(x)).norm()) / r;
                if ov > worst.0 {
                    worst = (ov, (a, None));
                }
            }
        }
        worst
    }

    /// The mesh (after `set_mesh`).
    pub fn mesh(&self) -> Option<&FoamMesh> {
        self.geometry.as_ref().map(|g| &g.mesh)
    }

    /// True when the solver must pass curl(U) (lift is on).
    pub fn needs_curl(&self) -> bool {
        self.settings.coupling.forces.lift
    }

    /// Set the fluid fields of the coming step. `u`, `grad_p`: 3 values per
    /// cell; `curl_u`: 3 per cell or None when lift is off; rho [kg/m^3],
    /// nu [m^2/s] kinematic viscosity.
    pub fn set_fluid(&mut self, u: &[f64], grad_p: &[f64], curl_u: Option<&[f64]>, rho: f64, nu: f64) -> Result<()> {
        let n = self.fluid.len();
        if self.geometry.is_none() {
            return Err(DemError::State("set_fluid called before the mesh was set".into()));
        }
        if u.len() != 3 * n || grad_p.len() != 3 * n || curl_u.is_some_and(|c| c.len() != 3 * n) {
            return Err(DemError::Input(format!("fluid fields must have 3 x {n} values (one vector per cell)")));
        }
        if !(rho > 0.0 && rho.is_finite() && nu > 0.0 && nu.is_finite()) {
            return Err(DemError::Input(format!("fluid density {rho} and viscosity {nu} must be positive")));
        }
        if self.needs_curl() && curl_u.is_none() {
            return Err(DemError::Input("lift is on: curl(U) must be passed".into()));
        }
        for c in 0..n {
            let f = &mut self.fluid[c];
            f.u = Vec3::new(u[3 * c], u[3 * c + 1], u[3 * c + 2]);
            f.grad_p = Vec3::new(grad_p[3 * c], grad_p[3 * c + 1], grad_p[3 * c + 2]);
            if let Some(w) = curl_u {
                f.curl_u = Vec3::new(w[3 * c], w[3 * c + 1], w[3 * c + 2]);
            }
            f.alpha = self.alpha[c];
        }
        if self.settings.coupling.forces.interpolate {
            self.velocity_gradients();
        }
        self.fluid_props = FluidProps { rho, mu: rho * nu, g: self.gravity };
        self.laws.0.viscosity = rho * nu;
        self.laws.1.viscosity = rho * nu;
        Ok(())
    }

    /// Least-squares gradient of the fluid velocity in every cell from its
    /// face neighbours (weights 1/|d|^2): exact for a linear field. A
    /// direction without neighbours (through a one-cell slab) gets no gradient.
    fn velocity_gradients(&mut self) {
        let Some(geo) = self.geometry.as_ref() else { return };
        let m = &geo.mesh;
        let grads: Vec<nalgebra::Matrix3<f64>> = (0..m.n_cells())
            .map(|c| {
                let mut g = nalgebra::Matrix3::<f64>::zeros();
                let mut b = nalgebra::Matrix3::<f64>::zeros();
                for &f in m.cell_faces(c) {
                    if f >= m.n_internal_faces() {
                        continue;
                    }
                    let o = if m.owner[f] == c { m.neighbour[f] } else { m.owner[f] };
                    let d = m.cell_centres[o] - m.cell_centres[c];
                    let w = 1.0 / d.norm_squared();
                    g += d * d.transpose() * w;
                    b += d * (self.fluid[o].u - self.fluid[c].u).transpose() * w;
                }
                // Regularise the directions without neighbours.
                let reg = 1e-12 * g.trace().max(1e-300);
                match (g + nalgebra::Matrix3::identity() * reg).try_inverse() {
                    Some(inv) => (inv * b).transpose(),
                    None => nalgebra::Matrix3::zeros(),
                }
            })
            .collect();
        for (f, gu) in self.fluid.iter_mut().zip(grads) {
            f.grad_u = gu;
        }
    }

    /// Advance the particles from `self.time` by `dt` (one CFD step) in equal
    /// sub-steps no longer than the DEM step; the exchange sums cover them.
    pub fn evolve(&mut self, dt: f64) -> Result<()> {
        let Some(geo) = self.geometry.take() else {
            return Err(DemError::State("evolve called before the mesh was set".into()));
        };
        // The whole step runs inside the world's pool: its parallel loops
        // then need no hop between threads.
        let pool = if self.particles.len() < SMALL_SCENE { self.pool_small.clone() } else { self.pool.clone() };
        let result = pool.install(|| self.evolve_with(&geo, dt));
        self.geometry = Some(geo);
        result
    }

    /// An overlap of 1.5 radii puts the centres of two equal particles less
    /// than half a radius apart: the contact law no longer keeps them apart
    /// (at 2 radii they coincide and pass through each other) and the result
    /// means nothing. Stop, naming the pair. (Between 0.5 and 1.5 radii the
    /// run goes on after the overlapWarning message: a hard cohesive impact
    /// passes through one radius and comes back.)
    fn check_overlap_limit(&self, geo: &Geometry) -> Result<()> {
        if self.last_overlap_ratio < OVERLAP_LIMIT {
            return Ok(());
        }
        let (worst, (a, b)) = self.worst_overlap_in(geo, 0);
        let p = &self.particles;
        let who = match b {
            Some(b) if worst >= OVERLAP_LIMIT => format!("particles {} and {} overlap", p.id[a], p.id[b]),
            _ => "two particles overlapped".to_string(),
        };
        Err(DemError::Physics(format!(
            "{who} by {:.2} radii at t = {} s: the contacts cannot hold them apart. The forces on them (cohesion, \
             drag, the weight above) are too large for the stiffness: raise youngsModulus or lower cohesionEnergy \
             (a resting pair overlaps delta = (F_C / (4/3 E* sqrt(R*)))^(2/3); a cluster pulls deeper)",
            self.last_overlap_ratio,
            self.time
        )))
    }

    fn evolve_with(&mut self, geo: &Geometry, dt: f64) -> Result<()> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(DemError::Input(format!("CFD time step {dt} must be positive")));
        }
        let n_sub = ((dt / self.dem_dt) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let h = dt / n_sub as f64;
        self.sums.reset(geo.mesh.n_cells());
        self.stats.max_overlap_ratio = 0.0;
        self.stats.substeps = n_sub;
        self.apply_temperature();

        if let Some(inj) = self.injector.as_mut() {
            let r = self.settings.particles.radius();
            let m = self.settings.particles.mass();
            let fluid = &self.fluid;
            // Indices change when particles are added: keep the contact
            // histories by id first.
            let u = |c: usize| fluid[c].u;
            let rate = inj.rate(&geo.mesh, &u, self.settings.particles.volume());
            if inj.due(self.time, dt, rate) {
                self.contacts.invalidate(&self.particles);
            }
            let t0 = std::time::Instant::now();
            let placed = inj.inject(self.time, dt, &mut self.particles, &geo.mesh, &geo.walls, &geo.per, (r, m), &u, rate, &mut self.next_id);
            lap(&mut self.timers.insertion, t0);
            self.stats.injected += placed as u64;
            if placed > 0 {
                // New particles get their forces before the first half kick.
                self.compute_forces(geo, 0.0);
            }
        }

        // The speed above which a particle's contacts would be resolved by too
        // few steps, or it would move more than a radius per step (for the
        // smallest particle, whose contacts are the shortest).
        let (r_min, m_min) = self.particles.radius.iter().zip(&self.particles.mass).fold((f64::MAX, f64::MAX), |a, (&r, &m)| if r < a.0 { (r, m) } else { a });
        let watch = if self.particles.is_empty() {
            f64::INFINITY
        } else {
            self.guards.check_linear(h, &self.laws.0.normal, &self.laws.1.normal, r_min, m_min)?;
            Guards::watch_speed(h, &self.laws.0.normal, &self.laws.1.normal, r_min, m_min)
        };

        let exchange = self.settings.coupling.forces.drag || self.settings.coupling.forces.lift;
        // Velocity Verlet with the two half kicks between sub-steps fused
        // into one pass with the drift: memory is read once per sub-step.
        for s in 0..n_sub {
            let t0 = std::time::Instant::now();
            self.kick_drift(geo, if s == 0 { 0.5 * h } else { h }, h, watch)?;
            lap(&mut self.timers.integrate, t0);
            if exchange {
                // With fluid forces, cells follow the particles every sub-step
                // (the drag and its reaction belong to the cell a particle is in).
                let t0 = std::time::Instant::now();
                self.update_cells(geo);
                lap(&mut self.timers.locate, t0);
            }
            self.compute_forces(geo, h);
            self.check_overlap_limit(geo)?;
            if exchange {
                // The velocities the drag of this sub-step was computed with.
                let t0 = std::time::Instant::now();
                self.accumulate_exchange();
                lap(&mut self.timers.coupling, t0);
            }
            self.time += h;
        }
        let t0 = std::time::Instant::now();
        self.kick(0.5 * h);
        self.check_finite()?;
        lap(&mut self.timers.integrate, t0);
        // Without fluid forces cells are needed only once per CFD step (for
        // the void fraction and removal at outlets).
        let t0 = std::time::Instant::now();
        self.locate(geo);
        let t0 = lap(&mut self.timers.locate, t0);

        // Void fraction from the end-of-step positions.
        if self.void_fraction_on {
            self.map_volume(geo);
            lap(&mut self.timers.coupling, t0);
        }
        if self.stats.max_overlap_ratio > self.settings.contact.overlap_warning && !self.overlap_warned {
            eprintln!(
                "rust-dem: warning: overlap of {:.0} % of the radius at t = {} s (overlapWarning {:.0} %); \
                 the particles may be too soft for the forces on them",
                100.0 * self.stats.max_overlap_ratio,
                self.time,
                100.0 * self.settings.contact.overlap_warning
            );
            self.overlap_warned = true;
        }
        Ok(())
    }

    fn map_volume(&mut self, geo: &Geometry) {
        coupling::solid_volume(&geo.mesh, &self.particles, self.settings.coupling.void_fraction, &geo.per, &self.satellites, &mut self.solid);
        coupling::smooth_solid(&geo.mesh, &mut self.solid, self.settings.coupling.smoothing);
        self.stats.volume = coupling::void_fraction(&geo.mesh, &mut self.solid, self.settings.coupling.alpha_min, &mut self.alpha);
    }

    /// Recompute the void fraction from the particle positions (after a
    /// restart, so that an exchange before the next step is already right).
    pub fn refresh_void_fraction(&mut self) {
        if let Some(geo) = self.geometry.take() {
            self.map_volume(&geo);
            self.geometry = Some(geo);
        }
    }

    /// Cohesion and friction at the temperature of the current time
    /// (physics.md section 3); wall adhesion stays at c_r gamma(T_0).
    fn apply_temperature(&mut self) {
        let Some(tp) = &self.settings.contact.temperature else { return };
        let temp = tp.at(self.time);
        let c_r = self.settings.contact.wall_ratio;
        if let Some((a, b)) = tp.cohesion {
            self.laws.0.cohesion_energy = (a + b * temp).max(0.0);
            self.laws.1.cohesion_energy = (c_r * (a + b * tp.table[0].1)).max(0.0);
        }
        if let Some((a, b)) = tp.friction {
            self.laws.0.friction = (a + b * temp).max(0.0);
            self.laws.1.friction = (c_r * (a + b * temp)).max(0.0);
        }
    }

    /// Velocity half step v += h/2 F/m, omega += h/2 T/I.
    fn kick(&mut self, h: f64) {
        let p = &mut self.particles;
        let (force, torque, mass, radius) = (&p.force, &p.torque, &p.mass, &p.radius);
        p.vel.par_iter_mut().zip(p.omega.par_iter_mut()).enumerate().with_min_len(PAR_MIN).for_each(|(i, (v, w))| {
            let hm = h / mass[i];
            *v += force[i] * hm;
            *w += torque[i] * (hm / (0.4 * radius[i] * radius[i]));
        });
    }

    /// One pass: kick v += k F/m, omega += k T/I, then drift x += h v and wrap
    /// across periodic planes; a wrapped particle gets the wall candidates of
    /// its new side; a non-finite state is an error naming the particle; a
    /// particle whose centre passed through a wall triangle (tunnelled) is
    /// reported, removed and counted as lost; a particle faster than `watch`
    /// [m/s] has its speed checked against the step ([`Guards::check_step`]).
    fn kick_drift(&mut self, geo: &Geometry, k: f64, h: f64, watch: f64) -> Result<()> {
        let p = &mut self.particles;
        let (force, torque, mass, radius) = (&p.force, &p.torque, &p.mass, &p.radius);
        let watch2 = watch * watch;
        // Wall contacts of the last force evaluation, at the positions before
        // this drift (when the list is current).
        let slots = (self.contacts.valid && self.contacts.walls.len() == p.len()).then_some(&self.contacts.walls);
        // A path shorter than r (1 - deepest) cannot reach a wall: no wall
        // overlaps more than the deepest contact of the last evaluation.
        // In speeds: v^2 < clear_k r^2.
        let clear_k = ((1.0 - self.last_overlap_ratio).max(0.0) / h).powi(2);
        // (index, wrapped, finite, wall crossed, fast) of the particles that need attention.
        let flagged: Vec<(usize, bool, bool, Option<usize>, bool)> = p
            .pos
            .par_iter_mut()
            .zip(p.vel.par_iter_mut())
            .zip(p.omega.par_iter_mut())
            .enumerate()
            .with_min_len(PAR_MIN)
            .filter_map(|(i, ((x, v), w))| {
                let km = k / mass[i];
                *v += force[i] * km;
                *w += torque[i] * (km / (0.4 * radius[i] * radius[i]));
                let start = *x;
                *x += *v * h;
                // The centre can only cross a wall within its path d = |v| h,
                // i.e. one it overlaps by r - d or more: most particles are
                // cleared by this one comparison.
                let (r, v2) = (radius[i], v.norm_squared());
                let crossed = if v2 < clear_k * r * r { None } else { wall_crossed(&geo.walls, slots.map(|s| &s[i][..]), &start, x, r) };
                let before = *x;
                geo.per.wrap(x);
                let wrapped = *x != before;
                let finite = x.iter().chain(v.iter()).chain(w.iter()).all(|c| c.is_finite());
                let fast = v2 > watch2;
                (wrapped || !finite || crossed.is_some() || fast).then_some((i, wrapped, finite, crossed, fast))
            })
            .collect();
        if let Some(&(i, ..)) = flagged.iter().find(|f| !f.2) {
            return Err(self.non_finite(i));
        }
        // The fastest of the fast ones (the lowest index among equals).
        let fastest = flagged.iter().filter(|f| f.4).map(|f| f.0).fold(None, |best: Option<usize>, i| match best {
            Some(b) if p.vel[b].norm_squared() >= p.vel[i].norm_squared() => Some(b),
            _ => Some(i),
        });
        let fastest = fastest.map(|i| Fastest { id: p.id[i], speed: p.vel[i].norm(), radius: p.radius[i], mass: p.mass[i] });
        if !flagged.is_empty() && !geo.walls.triangles.is_empty() {
            let skin = self.settings.skin;
            for &(i, _, _, _, _) in flagged.iter().filter(|f| f.1) {
                let x = p.pos[i];
                self.contacts.add_wall_candidates(i, &x, p.radius[i] + skin, &geo.walls);
            }
        }
        if flagged.iter().any(|f| f.3.is_some()) {
            let mut remove = vec![false; p.len()];
            for &(i, _, _, t, _) in flagged.iter().filter(|f| f.3.is_some()) {
                let t = t.unwrap_or_default();
                eprintln!(
                    "rust-dem: warning: particle {} passed through a wall in one DEM step at t = {} s (wall triangle {t} \
                     near {:?}; speed {:.3e} m/s, step {h:.3e} s, radius {:.3e} m); removed and counted as lost. \
                     The DEM step is too large for this speed or the contact too soft for the force on it.",
                    p.id[i],
                    self.time + h,
                    geo.walls.triangles[t].a.as_slice(),
                    p.vel[i].norm(),
                    p.radius[i]
                );
                remove[i] = true;
                self.stats.lost += 1;
                self.guards.crossings += 1;
            }
            self.contacts.invalidate(p);
            p.retain(&remove);
        }
        if let Some(fast) = fastest {
            let tr = self.settings.particles.rayleigh_time();
            self.guards.check_step(&fast, h, &self.laws.0.normal, &self.laws.1.normal, tr, self.time + h)?;
        }
        Ok(())
    }

    /// Follow the particles into their new cells; one outside the mesh keeps
    /// its last cell until [`Self::locate`] removes it at the end of the step
    /// (removal changes the indices, which would force a list rebuild).
    fn update_cells(&mut self, geo: &Geometry) {
        let p = &mut self.particles;
        p.pos.par_iter().zip(p.cell.par_iter_mut()).with_min_len(PAR_MIN).for_each(|(x, c)| {
            if let Location::Cell(nc) = geo.mesh.walk(*c, x) {
                *c = nc;
            }
        });
    }

    /// Find the particles' cells and remove those that left through an
    /// outflow patch (or, reported, through anything else).
    fn locate(&mut self, geo: &Geometry) {
        let p = &mut self.particles;
        let exits: Vec<(usize, usize)> = p
            .pos
            .par_iter()
            .zip(p.cell.par_iter_mut())
            .enumerate()
            .filter_map(|(i, (x, c))| match geo.mesh.locate(x, *c) {
                Location::Cell(nc) => {
                    *c = nc;
                    None
                }
                Location::Outside { face } => Some((i, face)),
            })
            .collect();
        if exits.is_empty() {
            return;
        }
        let mut remove = vec![false; p.len()];
        for &(i, face) in &exits {
            let patch = geo.mesh.patch_of_face(face);
            if patch.is_some_and(|k| geo.outflow[k]) {
                self.stats.removed += 1;
            } else {
                let name = patch.map(|k| geo.mesh.patches[k].name.as_str()).unwrap_or("?");
                eprintln!(
                    "rust-dem: warning: particle {} left the mesh through patch '{}' at t = {} s \
                     (x = {:?}); removed. The DEM step may be too large for its speed.",
                    p.id[i], name, self.time, p.pos[i].as_slice()
                );
                self.stats.lost += 1;
            }
            remove[i] = true;
        }
        self.contacts.invalidate(p);
        p.retain(&remove);
    }

    /// Gravity, fluid and contact forces at the current positions; the
    /// neighbour list is rebuilt first when particles moved far enough.
    fn compute_forces(&mut self, geo: &Geometry, h: f64) {
        let skin = self.settings.skin;
        let t0 = std::time::Instant::now();
        if self.contacts.needs_rebuild(&self.particles.pos, skin, &geo.per) {
            self.contacts.rebuild(&mut self.particles, &geo.walls, skin, &geo.per);
        }
        let t0 = lap(&mut self.timers.neighbour_list, t0);
        let inp = ForceInputs {
            centres: &geo.mesh.cell_centres,
            pp: &self.laws.0,
            pw: &self.laws.1,
            walls: &geo.walls,
            per: &geo.per,
            gravity: self.gravity,
            forces: self.settings.coupling.forces,
            fluid: &self.fluid,
            fluid_props: &self.fluid_props,
            dt: h,
        };
        let (p, list, scratch) = (&mut self.particles, &mut self.contacts, &mut self.scratch);
        let st = forces::evaluate(p, list, scratch, &inp);
        lap(&mut self.timers.forces, t0);
        self.stats.contacts = st.contacts;
        self.stats.max_overlap_ratio = self.stats.max_overlap_ratio.max(st.max_overlap_ratio);
        self.stats.damping_limited += st.damping_limited as u64;
        if h > 0.0 {
            self.max_contact_damping = self.max_contact_damping.max(st.contact_damping);
        }
        if st.contact_damping > 1.0 && !self.overdamped_warned && h > 0.0 {
            self.overdamped_warned = true;
            eprintln!(
                "rust-dem: warning: at t = {} s a contact's normal damping is gamma_n dt / m* = {:.2}: the damping \
                 time is shorter than the DEM step, the explicit step overshoots it, and such contacts do not rebound \
                 with the set restitution (a head-on pair of the paper's ice set to e_n 0.05 rebounds at 0.033 at \
                 0.2 m/s and at 0.28 at 2 m/s at the default step). Measure it with 'rust-dem impact CASE --speed V'; timeStep deltaT <= {:.3e} s \
                 resolves this contact. Printed once.",
                self.time,
                st.contact_damping,
                h / st.contact_damping
            );
        }
        if st.damping_limited > 0 && !self.damping_warned {
            self.damping_warned = true;
            eprintln!(
                "rust-dem: warning: at t = {} s the normal damping of {} contacts was scaled down to keep the explicit \
                 step stable: a particle's contacts sum to gamma_n dt / m = {:.2} (limit {}), as in piles of strongly \
                 damped contacts (low restitution, lubrication). Those contacts rebound more than the set restitution; \
                 timeStep deltaT <= {:.3e} s would need no limit at this state. Counted (contact-steps) in column dampingLimited of postProcessing/dem/<start>/dem.dat. Printed once.",
                self.time,
                st.damping_limited,
                st.damping_number,
                forces::DAMPING_LIMIT,
                h * forces::DAMPING_LIMIT / st.damping_number
            );
        }
        self.last_overlap_ratio = st.max_overlap_ratio;
    }

    /// Add what the particles gave the fluid at the last force evaluation
    /// (its velocities and cells are the current ones) to the cell sums.
    fn accumulate_exchange(&mut self) {
        let p = &self.particles;
        let ex = &self.scratch.exchange;
        debug_assert_eq!(ex.len(), p.len());
        for ((&c, v), &(beta, explicit)) in p.cell.iter().zip(&p.vel).zip(ex) {
            self.sums.beta[c] += beta;
            self.sums.beta_v[c] += v * beta;
            // The drag the particle felt, beta (u_p - v), differs from the
            // implicit part beta (U_cell - v) by beta (u_p - U_cell): that is
            // in the explicit part, so the fluid loses exactly what the
            // particle gains.
            self.sums.explicit[c] += explicit;
        }
        self.sums.n_sub += 1;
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
        let n = geo.mesh.n_cells();
        if out.voidfraction.len() != n || out.ksl.len() != n || out.us.len() != 3 * n || out.f_explicit.len() != 3 * n {
            return Err(DemError::Input(format!("exchange arrays must hold {n} scalars / {n} vectors")));
        }
        let ns = self.sums.n_sub.max(1) as f64;
        for c in 0..n {
            let vol = geo.mesh.cell_volumes[c];
            out.voidfraction[c] = self.alpha[c];
            let beta = self.sums.beta[c];
            out.ksl[c] = beta / (ns * vol);
            // Us = sum(beta v) / sum(beta): the velocity that makes
            // Ksl (U - Us) the drag the particles felt. Zero where no particles.
            let us = if beta > 0.0 { self.sums.beta_v[c] / beta } else { Vec3::zeros() };
            let fe = self.sums.explicit[c] / (ns * vol);
            for k in 0..3 {
                out.us[3 * c + k] = us[k];
                out.f_explicit[3 * c + k] = fe[k];
            }
        }
        Ok(())
    }

    /// Sum over the particles of the drag they received in the last step,
    /// averaged over its sub-steps [N]: what the fluid must lose.
    pub fn drag_on_particles(&self) -> Vec3 {
        let Some(geo) = self.geometry.as_ref() else { return Vec3::zeros() };
        let ns = self.sums.n_sub.max(1) as f64;
        (0..geo.mesh.n_cells())
            .map(|c| (self.fluid[c].u * self.sums.beta[c] - self.sums.beta_v[c]) / ns)
            .sum()
    }

    /// Particles deposited: slower than `speed` [m/s] and touching a wall or
    /// another particle (at rest on a wall or held in a cluster). Costs a
    /// cell-list pass over all particles: call it once per CFD step at most.
    pub fn deposited(&self, speed: f64) -> usize {
        let p = &self.particles;
        let n = p.len();
        let Some(geo) = self.geometry.as_ref() else { return 0 };
        let s2 = speed * speed;
        let slow: Vec<bool> = (0..n).map(|i| p.vel[i].norm_squared() < s2).collect();
        if !slow.iter().any(|&s| s) {
            return 0;
        }
        let mut touching: Vec<bool> = (0..n)
            .map(|i| {
                slow[i]
                    && geo.walls.candidates(&p.pos[i]).iter().any(|&k| (p.pos[i] - geo.walls.triangles[k].closest_point(&p.pos[i])).norm() < p.radius[i])
            })
            .collect();
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let mut pairs = Vec::new();
        crate::neighbour::CellList::default().pairs(&p.pos, 2.0 * r_max, &geo.per, &mut pairs);
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            if (slow[i] || slow[j]) && geo.per.separation(&p.pos[i], &p.pos[j]).norm() < p.radius[i] + p.radius[j] {
                touching[i] = true;
                touching[j] = true;
            }
        }
        (0..n).filter(|&i| touching[i] && slow[i]).count()
    }
}
