//! The DEM world: state (particles, walls, contact history, coupling sums)
//! and the one `evolve` function that puts the stages of a step in order.

use crate::Vec3;
use crate::config::{FluidForces, Settings};
use crate::contact::{ContactGeometry, ContactLaw};
use crate::coupling::{self, ExchangeSums, VolumeBalance};
use crate::error::{DemError, Result};
use crate::fluid::{self, FluidAtParticle, FluidProps};
use crate::injection::Injector;
use crate::mesh::{FoamMesh, Location};
use crate::neighbour::{CellList, Periodicity};
use crate::particles::Particles;
use crate::walls::Walls;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Key of a contact's history: (id_i, id_j) for a pair with id_i < id_j, or
/// (id_i, WALL | triangle) for a wall contact.
pub type ContactKey = (u64, u64);

/// Marks wall partners in a [`ContactKey`].
pub const WALL: u64 = 1 << 63;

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
    /// Tangential spring of each active contact.
    pub history: HashMap<ContactKey, Vec3>,
    /// Next particle id.
    pub next_id: u64,
    /// Injector, if injection is on.
    pub injector: Option<Injector>,
    /// DEM step limit [s].
    pub dem_dt: f64,
    geometry: Option<Geometry>,
    laws: (ContactLaw, ContactLaw),
    gravity: Vec3,
    fluid_props: FluidProps,
    fluid: Vec<FluidAtParticle>,
    sums: ExchangeSums,
    solid: Vec<f64>,
    alpha: Vec<f64>,
    satellites: Vec<Vec3>,
    cell_list: CellList,
    pairs: Vec<(u32, u32)>,
    overlap_warned: bool,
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
        let dem_dt = settings.dem_time_step()?;
        let laws = ContactLaw::from_settings(&settings);
        Ok(World {
            case_dir: case_dir.to_path_buf(),
            particles: Particles::default(),
            time: 0.0,
            stats: Stats::default(),
            history: HashMap::new(),
            next_id: 0,
            injector: None,
            dem_dt,
            geometry: None,
            laws,
            gravity,
            fluid_props: FluidProps { rho: 1.0, mu: 1e-3, g: gravity },
            fluid: Vec::new(),
            sums: ExchangeSums::default(),
            solid: Vec::new(),
            alpha: Vec::new(),
            satellites: coupling::satellite_points(),
            cell_list: CellList::default(),
            pairs: Vec::new(),
            overlap_warned: false,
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
        let walls = Walls::from_mesh(&mesh, &names, r, &src)?;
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
        self.fluid = vec![FluidAtParticle { u: Vec3::zeros(), grad_p: Vec3::zeros(), curl_u: Vec3::zeros() }; n];
        self.alpha = vec![1.0; n];
        self.sums.reset(n);
        self.geometry = Some(Geometry { mesh, walls, per, outflow });
        Ok(())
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
        }
        self.fluid_props = FluidProps { rho, mu: rho * nu, g: self.gravity };
        Ok(())
    }

    /// Advance the particles from `self.time` by `dt` (one CFD step) in equal
    /// sub-steps no longer than the DEM step; the exchange sums cover them.
    pub fn evolve(&mut self, dt: f64) -> Result<()> {
        let Some(geo) = self.geometry.take() else {
            return Err(DemError::State("evolve called before the mesh was set".into()));
        };
        let result = self.evolve_with(&geo, dt);
        self.geometry = Some(geo);
        result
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

        if let Some(inj) = self.injector.as_mut() {
            let r = self.settings.particles.radius();
            let m = self.settings.particles.mass();
            let fluid = &self.fluid;
            let placed = inj.inject(self.time, dt, &mut self.particles, &geo.mesh, &geo.walls, &geo.per, (r, m), &|c| fluid[c].u, &mut self.next_id);
            self.stats.injected += placed as u64;
            if placed > 0 {
                // New particles get their forces before the first half kick.
                self.compute_forces(geo, h);
            }
        }

        for _ in 0..n_sub {
            self.kick(0.5 * h);
            self.drift(geo, h)?;
            self.compute_forces(geo, h);
            self.kick(0.5 * h);
            self.accumulate_exchange();
            self.time += h;
            self.check_finite()?;
        }

        // Void fraction from the end-of-step positions.
        self.map_volume(geo);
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
        self.stats.volume = coupling::void_fraction(&geo.mesh, &self.solid, self.settings.coupling.alpha_min, &mut self.alpha);
    }

    /// Recompute the void fraction from the particle positions (after a
    /// restart, so that an exchange before the next step is already right).
    pub fn refresh_void_fraction(&mut self) {
        if let Some(geo) = self.geometry.take() {
            self.map_volume(&geo);
            self.geometry = Some(geo);
        }
    }

    fn kick(&mut self, h: f64) {
        let p = &mut self.particles;
        for i in 0..p.len() {
            p.vel[i] += p.force[i] * (h / p.mass[i]);
            p.omega[i] += p.torque[i] * (h / (0.4 * p.mass[i] * p.radius[i] * p.radius[i]));
        }
    }

    /// Move, wrap across periodic planes, find the new cells and remove the
    /// particles that left through an outflow patch.
    fn drift(&mut self, geo: &Geometry, h: f64) -> Result<()> {
        let p = &mut self.particles;
        let mut remove = vec![false; p.len()];
        let mut any = false;
        for i in 0..p.len() {
            let v = p.vel[i];
            p.pos[i] += v * h;
            geo.per.wrap(&mut p.pos[i]);
            match geo.mesh.locate(&p.pos[i], p.cell[i]) {
                Location::Cell(c) => p.cell[i] = c,
                Location::Outside { face } => {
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
                    any = true;
                }
            }
        }
        if any {
            p.retain(&remove);
        }
        Ok(())
    }

    /// Gravity, fluid and contact forces at the current positions.
    fn compute_forces(&mut self, geo: &Geometry, h: f64) {
        let forces: FluidForces = self.settings.coupling.forces;
        let p = &mut self.particles;
        for i in 0..p.len() {
            let f = fluid::fluid_force(&forces, &self.fluid[p.cell[i]], &p.vel[i], p.radius[i], &self.fluid_props);
            let u = self.fluid[p.cell[i]].u;
            p.force[i] = self.gravity * p.mass[i] + f.pressure + (u - p.vel[i]) * f.beta + f.explicit;
            p.torque[i] = Vec3::zeros();
        }

        let mut new_history = HashMap::with_capacity(self.history.len() + 16);
        let mut max_ratio = self.stats.max_overlap_ratio;
        let cutoff = 2.0 * p.radius.iter().cloned().fold(0.0, f64::max);
        self.cell_list.pairs(&p.pos, cutoff, &geo.per, &mut self.pairs);
        let (pp, pw) = self.laws;
        for &(i, j) in &self.pairs {
            let (i, j) = (i as usize, j as usize);
            let d = geo.per.separation(&p.pos[i], &p.pos[j]);
            let dist = d.norm();
            let overlap = p.radius[i] + p.radius[j] - dist;
            if overlap <= 0.0 {
                continue;
            }
            // Coincident centres: any normal will do, and no 0/0.
            let n = if dist > 1e-12 * p.radius[i] { d / dist } else { Vec3::x() };
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let v_rel = (p.vel[i] + p.omega[i].cross(&(-n * ri))) - (p.vel[j] + p.omega[j].cross(&(n * rj)));
            let g = ContactGeometry {
                normal: n,
                overlap,
                v_rel,
                omega_rel: p.omega[i] - p.omega[j],
                r_eff: ri * rj / (ri + rj),
                m_eff: p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]),
                r_i: ri,
            };
            let key = if p.id[i] < p.id[j] { (p.id[i], p.id[j]) } else { (p.id[j], p.id[i]) };
            // The spring is stored as seen from the smaller id.
            let sign = if p.id[i] < p.id[j] { 1.0 } else { -1.0 };
            let mut xi = self.history.get(&key).map_or(Vec3::zeros(), |x| x * sign);
            let c = pp.force(&g, &mut xi, h);
            new_history.insert(key, xi * sign);
            p.force[i] += c.force;
            p.force[j] -= c.force;
            p.torque[i] += c.tangential_torque(&n, ri, overlap) + c.rolling;
            p.torque[j] += c.tangential_torque(&n, rj, overlap) - c.rolling;
            max_ratio = max_ratio.max(overlap / ri.min(rj));
        }

        let mut contacts_here: Vec<Vec3> = Vec::with_capacity(4);
        for i in 0..p.len() {
            let x = p.pos[i];
            let r = p.radius[i];
            contacts_here.clear();
            for &t in geo.walls.candidates(&x) {
                let tri = &geo.walls.triangles[t];
                let q = tri.closest_point(&x);
                let d = x - q;
                let dist = d.norm();
                let overlap = r - dist;
                if overlap <= 0.0 {
                    continue;
                }
                // Neighbouring triangles of one flat face, or the two faces at
                // an edge, share the closest point: count that contact once.
                if contacts_here.iter().any(|c| (c - q).norm() < 1e-9 * r) {
                    continue;
                }
                contacts_here.push(q);
                let n = if dist > 1e-12 * r { d / dist } else { tri.normal };
                let g = ContactGeometry {
                    normal: n,
                    overlap,
                    v_rel: p.vel[i] + p.omega[i].cross(&(-n * r)),
                    omega_rel: p.omega[i],
                    r_eff: r,
                    m_eff: p.mass[i],
                    r_i: r,
                };
                let key = (p.id[i], WALL | t as u64);
                let mut xi = self.history.get(&key).copied().unwrap_or_else(Vec3::zeros);
                let c = pw.force(&g, &mut xi, h);
                new_history.insert(key, xi);
                p.force[i] += c.force;
                p.torque[i] += c.tangential_torque(&n, r, overlap) + c.rolling;
                max_ratio = max_ratio.max(overlap / r);
            }
        }
        self.stats.contacts = new_history.len();
        self.stats.max_overlap_ratio = max_ratio;
        self.history = new_history;
    }

    fn accumulate_exchange(&mut self) {
        let forces = self.settings.coupling.forces;
        let p = &self.particles;
        for i in 0..p.len() {
            let c = p.cell[i];
            let f = fluid::fluid_force(&forces, &self.fluid[c], &p.vel[i], p.radius[i], &self.fluid_props);
            self.sums.beta[c] += f.beta;
            self.sums.beta_v[c] += p.vel[i] * f.beta;
            self.sums.explicit[c] += f.explicit;
        }
        self.sums.n_sub += 1;
    }

    fn check_finite(&self) -> Result<()> {
        let p = &self.particles;
        for i in 0..p.len() {
            let ok = p.pos[i].iter().chain(p.vel[i].iter()).chain(p.omega[i].iter()).all(|v| v.is_finite());
            if !ok {
                return Err(DemError::Physics(format!(
                    "particle {} has a non-finite position or velocity at t = {} s (cell {}); \
                     the DEM step ({:e} s) may be too large for these contacts",
                    p.id[i], self.time, p.cell[i], self.dem_dt
                )));
            }
        }
        Ok(())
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
}
