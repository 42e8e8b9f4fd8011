//! Settings read from `constant/demProperties` (OpenFOAM dictionary syntax).
//!
//! OpenFOAM reads the file (its whole syntax: `#include`, `$var`, `#eval`,
//! merged sub-dictionaries ...) and hands the expanded tree over as JSON
//! ([`tree`]); serde builds the dictionaries of [`raw`] from it and this
//! module the [`Settings`]. Every sub-model is chosen by keyword and becomes
//! an enum variant with named coefficients. Unknown keywords, unknown model
//! names and physically impossible values are refused with the file, the
//! line, the keyword and what is allowed.

mod raw;
pub mod tree;

use crate::Vec3;
use crate::error::{DemError, Result};
pub use crate::monitor::MonitorProps;
use std::path::{Path, PathBuf};
pub use tree::Dict;

/// Mechanical properties of the (monodisperse) particles.
#[derive(Debug, Clone)]
pub struct ParticleProps {
    /// Diameter [m].
    pub diameter: f64,
    /// Density [kg/m^3].
    pub density: f64,
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio [-].
    pub poissons_ratio: f64,
}

impl ParticleProps {
    /// Radius [m].
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }
    /// Mass [kg].
    pub fn mass(&self) -> f64 {
        self.density * self.volume()
    }
    /// Volume [m^3].
    pub fn volume(&self) -> f64 {
        std::f64::consts::PI / 6.0 * self.diameter.powi(3)
    }
    /// Shear modulus G = E / (2 (1 + nu)) [Pa].
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poissons_ratio))
    }
    /// Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766) [s]
    /// (physics.md section 4).
    pub fn rayleigh_time(&self) -> f64 {
        std::f64::consts::PI * self.radius() * (self.density / self.shear_modulus()).sqrt()
            / (0.1631 * self.poissons_ratio + 0.8766)
    }
}

/// Wall material and which patches are walls.
#[derive(Debug, Clone)]
pub struct WallProps {
    /// Mesh patches the particles collide with (default: every patch of type `wall`).
    pub patches: Option<Vec<String>>,
    /// Extra walls from STL files (paths relative to the case) [m].
    pub stl: Vec<PathBuf>,
    /// Young's modulus of the wall [Pa] (glass by default).
    pub youngs_modulus: f64,
    /// Poisson's ratio of the wall [-].
    pub poissons_ratio: f64,
}

/// Which radius enters the constant cohesion force F_C = 1.5 pi gamma R_c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CohesionRadius {
    /// R_c = R* (the JKR pull-off force).
    Effective,
    /// R_c = r_i (the paper's writing).
    Particle,
}

/// Cohesion sub-model.
#[derive(Debug, Clone, PartialEq)]
pub enum CohesionModel {
    /// No cohesion.
    None,
    /// Constant force F_C = 1.5 pi gamma R_c while in contact (physics.md section 3).
    Constant {
        /// Work of cohesion between particles gamma_ice [J/m^2].
        energy: f64,
        /// Work of adhesion particle-wall gamma_wall [J/m^2].
        wall_energy: f64,
        /// Choice of R_c.
        radius: CohesionRadius,
    },
}

/// Normal contact sub-model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalModel {
    /// Hertz-Mindlin (stiffness from E and nu).
    Hertz,
    /// Linear spring-dashpot with set stiffnesses [N/m].
    Linear {
        /// Normal stiffness k_n [N/m].
        k_n: f64,
        /// Tangential stiffness k_t [N/m].
        k_t: f64,
    },
}

/// Lubrication sub-model for the normal restitution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lubrication {
    /// Constant restitution.
    None,
    /// Joseph et al. (2001): e from the impact Stokes number.
    Joseph {
        /// Dry restitution [-].
        dry_restitution: f64,
        /// Coefficient of ln(x_c/x_0)/St [-].
        coefficient: f64,
        /// x_c / x_0 [-].
        roughness_ratio: f64,
        /// Critical Stokes number [-].
        critical_stokes: f64,
        /// Restitution below it [-].
        low_restitution: f64,
    },
}

/// Cohesion and friction that follow a time-temperature log (physics.md
/// section 3): gamma(T) = a + b T, f(T) = a + b T, T linear in time.
#[derive(Debug, Clone, PartialEq)]
pub struct TemperatureProps {
    /// (time [s], temperature [C]) pairs, increasing in time.
    pub table: Vec<(f64, f64)>,
    /// gamma(T) = .0 + .1 T [J/m^2], or None to keep it constant.
    pub cohesion: Option<(f64, f64)>,
    /// f(T) = .0 + .1 T [-], or None to keep it constant.
    pub friction: Option<(f64, f64)>,
}

impl TemperatureProps {
    /// Temperature at time `t` (held constant outside the table).
    pub fn at(&self, t: f64) -> f64 {
        let tab = &self.table;
        if t <= tab[0].0 {
            return tab[0].1;
        }
        for w in tab.windows(2) {
            let ((t0, v0), (t1, v1)) = (w[0], w[1]);
            if t <= t1 {
                return if t1 > t0 { v0 + (v1 - v0) * (t - t0) / (t1 - t0) } else { v1 };
            }
        }
        tab[tab.len() - 1].1
    }
}

/// Contact laws (one sub-model per contact mode).
#[derive(Debug, Clone)]
pub struct ContactProps {
    /// Normal sub-model.
    pub normal: NormalModel,
    /// How the normal contact is integrated (`normalIntegration`:
    /// explicit, the default, or subcycled).
    pub normal_integration: crate::contact::NormalIntegration,
    /// Normal coefficient of restitution e in (0, 1].
    pub restitution: f64,
    /// Tangential restitution (sets the tangential damping) in (0, 1].
    pub tangential_restitution: f64,
    /// Wall adhesion and friction ratio c_r (gamma_wall = c_r gamma, f_wall = c_r f).
    pub wall_ratio: f64,
    /// Lubrication sub-model.
    pub lubrication: Lubrication,
    /// Temperature dependence, if any.
    pub temperature: Option<TemperatureProps>,
    /// Particle-particle sliding friction coefficient [-].
    pub friction: f64,
    /// Particle-wall sliding friction coefficient [-].
    pub wall_friction: f64,
    /// Rolling resistance coefficient mu_r [-] (0 switches it off).
    pub rolling_friction: f64,
    /// Cohesion sub-model.
    pub cohesion: CohesionModel,
    /// Overlap, as a fraction of the radius, above which a warning is printed.
    pub overlap_warning: f64,
}

/// How the DEM step is set.
#[derive(Debug, Clone)]
pub struct TimeStepProps {
    /// DEM step as a fraction of the Rayleigh time (default 0.2).
    pub rayleigh_fraction: f64,
    /// A fixed DEM step [s]; must not exceed the stability limit.
    pub delta_t: Option<f64>,
}

/// How many particles an injector inserts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InjectionRate {
    /// Particles per second.
    Fixed(f64),
    /// The solids volume fraction phi of the incoming slurry: rate =
    /// phi / (1 - phi) Q / V_p, with Q the fluid flow rate through the patch.
    SolidsFraction(f64),
}

/// Velocity given to injected particles.
#[derive(Debug, Clone, PartialEq)]
pub enum InjectionVelocity {
    /// The fluid velocity of the cell the particle is placed in.
    Fluid,
    /// The mean flow velocity through the patch (flow rate / area), along its inward normal.
    MeanFlow,
    /// A fixed vector [m/s].
    Fixed(Vec3),
}

/// Injection of particles through a patch at a constant rate.
#[derive(Debug, Clone)]
pub struct InjectionProps {
    /// Patch the particles enter through (or empty when `region` is set).
    pub patch: String,
    /// Box the particles are inserted into instead of a patch: (lower, upper) [m].
    pub region: Option<(Vec3, Vec3)>,
    /// How many particles enter.
    pub rate: InjectionRate,
    /// Start and end of injection [s].
    pub start_time: f64,
    /// End of injection [s].
    pub end_time: f64,
    /// Initial velocity.
    pub velocity: InjectionVelocity,
    /// Random seed (positions are reproducible).
    pub seed: u64,
}

/// How the particle volume is put into the cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VoidFractionModel {
    /// The whole volume in the cell of the centre.
    Centre,
    /// The volume divided among the cells that satellite points inside the
    /// sphere fall in (equal volume per point).
    Divided,
}

/// Fluid forces switched on, one flag per force (a force off costs nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidForces {
    /// Schiller-Naumann drag.
    pub drag: bool,
    /// Pressure-gradient force (carries buoyancy).
    pub pressure_gradient: bool,
    /// Saffman-Mei lift (Sommerfeld); needs curl(U) from the solver.
    pub lift: bool,
    /// Di Felice's void-fraction correction of the drag, alpha^(-chi).
    pub di_felice: bool,
    /// Fluid velocity at the particle interpolated with the cell's
    /// least-squares gradient (else the cell value).
    pub interpolate: bool,
}

/// Coupling settings read by the DEM (the solver reads its own keys of the same dictionary).
#[derive(Debug, Clone)]
pub struct CouplingProps {
    /// Void fraction model.
    pub void_fraction: VoidFractionModel,
    /// Lower bound of the void fraction [-].
    pub alpha_min: f64,
    /// Diffusion sweeps smoothing the solids fraction (0: none).
    pub smoothing: usize,
    /// Forces.
    pub forces: FluidForces,
    /// Patches through which particles leave (and are removed).
    pub outlet_patches: Vec<String>,
    /// `selfInducedKernel <file>`: subtract the particle's own wake from
    /// the velocity it sees (coupling::self_induced), with the kernel in
    /// this file (relative to the case); None: off.
    pub self_induced_kernel: Option<PathBuf>,
}

/// What is written at write times.
#[derive(Debug, Clone)]
pub struct OutputProps {
    /// Write the particles as legacy VTK (`<time>/dem/particles.vtk`).
    pub vtk: bool,
    /// Name of the OpenFOAM Lagrangian cloud the particles are written as
    /// (`<time>/lagrangian/<name>/`, see [`crate::cloud`]); `None` when off.
    pub cloud: Option<String>,
    /// Write LIGGGHTS `dump custom` files of the particles this often [s]
    /// (`postProcessing/dem/dump/dump<step>.liggghts`, io::dump); `None`: off.
    pub dump_interval: Option<f64>,
}


impl OutputProps {
    /// The cloud name used when `cloudName` is not given.
    pub const DEFAULT_CLOUD_NAME: &'static str = "demCloud";

    /// `output { vtk on; cloud on; cloudName demCloud; dumpInterval 1e-3; }`;
    /// every entry is optional; VTK and the cloud are on by default, the
    /// LIGGGHTS dump off.
    fn from_raw(o: Option<raw::Output>, top: &Dict) -> Result<OutputProps> {
        let Some(o) = o else {
            return Ok(OutputProps { vtk: true, cloud: Some(Self::DEFAULT_CLOUD_NAME.into()), dump_interval: None });
        };
        let name = o.cloud_name.unwrap_or_else(|| Self::DEFAULT_CLOUD_NAME.into());
        if let Err(why) = crate::io::cloud::check_name(&name) {
            return Err(DemError::Input(format!(
                "{}: 'cloudName {}' is not a valid cloud name: {}. It becomes the folder \
                 <time>/lagrangian/<cloudName>, e.g. 'cloudName {};'",
                sub(top, "output").place_of("cloudName"),
                name,
                why,
                Self::DEFAULT_CLOUD_NAME
            )));
        }
        Ok(OutputProps {
            vtk: o.vtk.unwrap_or(true),
            cloud: o.cloud.unwrap_or(true).then_some(name),
            dump_interval: o.dump_interval.map(raw::Ranged::get),
        })
    }
}

/// All settings of one DEM world.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The file the settings came from (for messages).
    pub source: PathBuf,
    /// Particle properties.
    pub particles: ParticleProps,
    /// Wall properties.
    pub walls: WallProps,
    /// Contact laws.
    pub contact: ContactProps,
    /// DEM time step.
    pub time_step: TimeStepProps,
    /// Periodic axes (0 = x, 1 = y, 2 = z), bounds from the mesh.
    pub periodic: [bool; 3],
    /// Injection, if any.
    pub injection: Option<InjectionProps>,
    /// Coupling.
    pub coupling: CouplingProps,
    /// Output.
    pub output: OutputProps,
    /// Threads of the world's own pool (0: from RAYON_NUM_THREADS or the cores).
    pub threads: usize,
    /// `fluidViscosity` [Pa s], if given: the viscosity of the lubrication
    /// law where no fluid is given (`rust-dem run` without
    /// constant/transportProperties, `rust-dem impact` without it); a
    /// fluid's rho nu takes its place. See [`Settings::lubrication_viscosity`].
    pub fluid_viscosity: Option<f64>,
    /// File of particles present at the start (`x y z [radius]` per line,
    /// relative to the case folder), if any.
    pub initial_particles: Option<PathBuf>,
    /// Verlet skin [m]: neighbour lists hold pairs closer than the contact
    /// distance plus this, rebuilt when a particle has moved half of it.
    pub skin: f64,
    /// Fast particles get skins of their own (`neighbourList { adaptiveSkin
    /// on; }`, the default; `off`: every particle has the shared skin):
    /// broad_phase/skin.rs.
    pub adaptive_skin: bool,
    /// Plug monitor (mean velocity, deposits, blockage time), if set.
    pub monitor: Option<MonitorProps>,
}

/// The sub-dictionary `key` of `d` (for the place of a message; empty when absent).
fn sub(d: &Dict, key: &str) -> Dict {
    d.sub_dict(key).unwrap_or_else(|| d.clone())
}

fn input(place: String, what: &str) -> DemError {
    DemError::Input(format!("{place}: {what}"))
}

/// The `monitor` dictionary. The solver reads `pressurePatches` and
/// `calibration` itself; they are checked here so that `rust-dem check`
/// catches their mistakes too.
fn monitor_props(m: raw::Monitor, d: &Dict) -> Result<MonitorProps> {
    if let Some(w) = &m.pressure_patches {
        if w.len() != 2 {
            return Err(input(d.place_of("pressurePatches"), &format!("'pressurePatches' needs two patch names (upstream downstream), got {}", w.len())));
        }
    }
    let def = MonitorProps::default();
    Ok(MonitorProps {
        patch: m.patch.unwrap_or(def.patch),
        blocked_fraction: m.blocked_fraction.map_or(def.blocked_fraction, raw::Ranged::get),
        window: m.window.map_or(def.window, raw::Ranged::get),
        stop_when_blocked: m.stop_when_blocked.unwrap_or(def.stop_when_blocked),
        deposit_speed: m.deposit_speed.map_or(def.deposit_speed, raw::Ranged::get),
        progress_interval: m.progress_interval.map_or(def.progress_interval, raw::Ranged::get),
    })
}

fn contact_props(c: raw::Contact, d: &Dict) -> Result<ContactProps> {
    let normal = match c.normal_model.unwrap_or(raw::Normal::Hertz) {
        raw::Normal::Hertz => NormalModel::Hertz,
        raw::Normal::Linear => {
            let k_n = c.normal_stiffness.ok_or_else(|| input(d.place(), "keyword 'normalStiffness' is missing (normalModel linear needs it) [N/m]"))?.get();
            let ratio = c.tangential_stiffness_ratio.map_or(2.0 / 7.0, raw::Ranged::get);
            NormalModel::Linear { k_n, k_t: ratio * k_n }
        }
    };
    let wall_ratio = c.wall_ratio.map_or(1.0, raw::Ranged::get);
    let friction = c.friction.get();
    let cohesion = match c.cohesion_model.unwrap_or(raw::Cohesion::None) {
        raw::Cohesion::None => CohesionModel::None,
        raw::Cohesion::Constant => {
            let energy = c.cohesion_energy.ok_or_else(|| input(d.place(), "keyword 'cohesionEnergy' is missing (cohesionModel constant needs it) [J/m2]"))?.get();
            CohesionModel::Constant {
                energy,
                wall_energy: c.wall_cohesion_energy.map_or(wall_ratio * energy, raw::Ranged::get),
                radius: match c.cohesion_radius.unwrap_or(raw::CohesionRadius::Particle) {
                    raw::CohesionRadius::Effective => CohesionRadius::Effective,
                    raw::CohesionRadius::Particle => CohesionRadius::Particle,
                },
            }
        }
    };
    let lubrication = match c.lubrication {
        None | Some(raw::Lubrication::None) => Lubrication::None,
        Some(raw::Lubrication::Joseph { dry_restitution, coefficient, roughness_ratio, critical_stokes, low_restitution }) => Lubrication::Joseph {
            dry_restitution: dry_restitution.map_or(0.8, raw::Ranged::get),
            coefficient: coefficient.map_or(1.8, raw::Ranged::get),
            roughness_ratio: roughness_ratio.map_or(1e-3, raw::Ranged::get),
            critical_stokes: critical_stokes.map_or(17.0, raw::Ranged::get),
            low_restitution: low_restitution.map_or(0.05, raw::Ranged::get),
        },
    };
    let temperature = match c.temperature {
        None => None,
        Some(t) => {
            if t.table.is_empty() || t.table.windows(2).any(|w| w[1].0 < w[0].0) {
                return Err(input(sub(d, "temperature").place_of("table"), "'table' must hold (time temperature) pairs in increasing time"));
            }
            let pair = |l: Option<raw::Linear>| l.map(|raw::Linear(a, b)| (a, b));
            Some(TemperatureProps { table: t.table, cohesion: pair(t.cohesion_energy), friction: pair(t.friction) })
        }
    };
    let restitution = c.restitution.get();
    Ok(ContactProps {
        normal,
        normal_integration: match c.normal_integration.unwrap_or(raw::NormalIntegration::Subcycled) {
            raw::NormalIntegration::Subcycled => crate::contact::NormalIntegration::Subcycled,
            raw::NormalIntegration::Explicit => crate::contact::NormalIntegration::Explicit,
        },
        restitution,
        tangential_restitution: c.tangential_restitution.map_or(restitution, raw::Ranged::get),
        wall_ratio,
        lubrication,
        temperature,
        friction,
        wall_friction: c.wall_friction.map_or(wall_ratio * friction, raw::Ranged::get),
        rolling_friction: c.rolling_friction.map_or(0.0, raw::Ranged::get),
        cohesion,
        overlap_warning: c.overlap_warning.map_or(0.5, raw::Ranged::get),
    })
}

fn injection_props(i: raw::Injection, d: &Dict) -> Result<InjectionProps> {
    let region = match i.region {
        Some([lo, hi]) if (0..3).all(|k| hi[k] > lo[k]) => Some((Vec3::from(lo), Vec3::from(hi))),
        Some(_) => return Err(input(d.place_of("region"), "'region' must be ((xmin ymin zmin) (xmax ymax zmax)) with max > min")),
        None => None,
    };
    if region.is_some() == i.patch.is_some() {
        return Err(input(d.place(), "give exactly one of 'patch' (inlet patch name) or 'region' (a box)"));
    }
    if region.is_some() && i.solids_fraction.is_some() {
        return Err(input(d.place(), "'solidsFraction' needs a 'patch' (the flow rate through it); use 'rate' with a region"));
    }
    if let Some(seed) = i.seed.filter(|&s| s < 0) {
        return Err(input(d.place_of("seed"), &format!("'seed {seed}' must be 0 or positive")));
    }
    let rate = match (i.rate, i.solids_fraction) {
        (Some(r), None) => InjectionRate::Fixed(r.get()),
        (None, Some(phi)) => InjectionRate::SolidsFraction(phi.get()),
        _ => return Err(input(d.place(), "give exactly one of 'rate' (particles per second) or 'solidsFraction' (volume fraction of the inflow)")),
    };
    Ok(InjectionProps {
        patch: i.patch.unwrap_or_default(),
        region,
        rate,
        start_time: i.start_time.unwrap_or(0.0),
        end_time: i.end_time.unwrap_or(f64::MAX),
        velocity: match i.velocity.unwrap_or(raw::Velocity::Fluid) {
            raw::Velocity::Fluid => InjectionVelocity::Fluid,
            raw::Velocity::MeanFlow => InjectionVelocity::MeanFlow,
            raw::Velocity::Fixed(v) => InjectionVelocity::Fixed(Vec3::from(v)),
        },
        seed: i.seed.unwrap_or(1) as u64,
    })
}

fn coupling_props(c: Option<raw::Coupling>) -> CouplingProps {
    let Some(c) = c else {
        return CouplingProps {
            void_fraction: VoidFractionModel::Divided,
            alpha_min: 0.3,
            smoothing: 0,
            forces: FluidForces { drag: true, pressure_gradient: true, lift: false, di_felice: false, interpolate: false },
            outlet_patches: vec![],
            self_induced_kernel: None,
        };
    };
    let forces = c.forces.unwrap_or_else(|| vec![raw::Force::Drag, raw::Force::PressureGradient]);
    CouplingProps {
        void_fraction: match c.void_fraction_model.unwrap_or(raw::VoidFraction::Divided) {
            raw::VoidFraction::Divided => VoidFractionModel::Divided,
            raw::VoidFraction::Centre => VoidFractionModel::Centre,
        },
        alpha_min: c.alpha_min.map_or(0.3, raw::Ranged::get),
        smoothing: c.smoothing.unwrap_or(0),
        forces: FluidForces {
            drag: forces.contains(&raw::Force::Drag),
            pressure_gradient: forces.contains(&raw::Force::PressureGradient),
            lift: forces.contains(&raw::Force::Lift),
            di_felice: c.drag_correction == Some(raw::DragCorrection::DiFelice),
            interpolate: c.fluid_velocity == Some(raw::FluidVelocity::Interpolated),
        },
        outlet_patches: c.outlet_patches.unwrap_or_default(),
        self_induced_kernel: c.self_induced_kernel.map(PathBuf::from),
    }
}

impl Settings {
    /// The lubrication law's viscosity before a fluid is given [Pa s]:
    /// `fluidViscosity`, else water's 1e-3.
    pub fn lubrication_viscosity(&self) -> f64 {
        self.fluid_viscosity.unwrap_or(1e-3)
    }

    /// Read `constant/demProperties` of the case in `case_dir`.
    pub fn read_case(case_dir: &Path) -> Result<Settings> {
        Self::read_file(&case_dir.join("constant").join("demProperties"))
    }

    /// Settings from dictionary text (`source` names it in messages).
    pub fn parse(text: &str, source: &str) -> Result<Settings> {
        Self::from_tree(&Dict::parse(text, source)?)
    }

    /// Read a settings file (with OpenFOAM's reader, see [`tree`]).
    pub fn read_file(path: &Path) -> Result<Settings> {
        Self::from_tree(&Dict::read_file(path)?)
    }

    /// Settings from the JSON tree of the converter (as the solver passes it).
    pub fn from_json(text: &str) -> Result<Settings> {
        Self::from_tree(&Dict::from_json(text)?)
    }

    /// Build the settings from the expanded dictionary.
    pub fn from_tree(top: &Dict) -> Result<Settings> {
        let t: raw::Top = top.deserialize()?;
        let p = t.particles;
        let particles = ParticleProps {
            diameter: p.diameter.get(),
            density: p.density.get(),
            youngs_modulus: p.youngs_modulus.get(),
            poissons_ratio: p.poissons_ratio.get(),
        };
        let p_diameter = particles.diameter;
        let walls = match t.walls {
            Some(w) => WallProps {
                patches: w.patches,
                stl: w.stl.unwrap_or_default().into_iter().map(PathBuf::from).collect(),
                youngs_modulus: w.youngs_modulus.map_or(6.3e10, raw::Ranged::get),
                poissons_ratio: w.poissons_ratio.map_or(0.23, raw::Ranged::get),
            },
            None => WallProps { patches: None, stl: Vec::new(), youngs_modulus: 6.3e10, poissons_ratio: 0.23 },
        };
        let contact = contact_props(t.contact, &sub(top, "contact"))?;
        let time_step = TimeStepProps {
            rayleigh_fraction: t.time_step.as_ref().and_then(|s| s.rayleigh_fraction).map_or(0.2, raw::Ranged::get),
            delta_t: t.time_step.as_ref().and_then(|s| s.delta_t).map(raw::Ranged::get),
        };
        let mut periodic = [false; 3];
        for axis in t.periodic.unwrap_or_default() {
            periodic[axis as usize] = true;
        }
        let injection = t.injection.map(|i| injection_props(i, &sub(top, "injection"))).transpose()?;
        let threads = t.threads.unwrap_or(0);
        if threads < 0 {
            return Err(input(top.place_of("threads"), &format!("'threads {threads}' must be 0 (automatic) or positive")));
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as i64;
        if threads > MAX_THREADS_PER_CORE * cores {
            return Err(input(
                top.place_of("threads"),
                &format!("'threads {threads}' is more than {MAX_THREADS_PER_CORE} per core of this machine ({cores} cores); 0 uses one per core"),
            ));
        }
        let settings = Settings {
            source: PathBuf::from(top.file()),
            particles,
            walls,
            contact,
            time_step,
            periodic,
            injection,
            coupling: coupling_props(t.coupling),
            output: OutputProps::from_raw(t.output, top)?,
            threads: threads as usize,
            fluid_viscosity: t.fluid_viscosity.map(raw::Ranged::get),
            initial_particles: t.initial_particles.map(PathBuf::from),
            skin: t.neighbour_list.as_ref().and_then(|n| n.skin).map_or(DEFAULT_SKIN_DIAMETERS * p_diameter, raw::Ranged::get),
            adaptive_skin: t.neighbour_list.as_ref().and_then(|n| n.adaptive_skin).unwrap_or(true),
            monitor: t.monitor.map(|m| monitor_props(m, &sub(top, "monitor"))).transpose()?,
        };
        settings.check_cohesion_overlap()?;
        Ok(settings)
    }

    /// Refuse a cohesion the contact cannot hold: a resting contact settles
    /// where the elastic repulsion equals F_C = 1.5 pi gamma R_c (Hertz:
    /// 4/3 E* sqrt(R*) delta^(3/2) = F_C; linear: k_n delta = F_C). At an
    /// overlap of one radius or more the centre of one particle would sit on
    /// the surface of the other (or behind a wall), so the particles would
    /// pass through each other: refused, with the modulus or work of
    /// cohesion that would do. gamma is the largest the case can reach
    /// (temperature table included).
    fn check_cohesion_overlap(&self) -> Result<()> {
        let CohesionModel::Constant { energy, wall_energy, radius } = self.contact.cohesion else { return Ok(()) };
        let p = &self.particles;
        let r = p.radius();
        let mut gamma = energy;
        let mut gamma_wall = wall_energy;
        if let Some(t) = &self.contact.temperature {
            if let Some((a, b)) = t.cohesion {
                for &(_, temp) in &t.table {
                    gamma = gamma.max(a + b * temp);
                }
                gamma_wall = gamma_wall.max(self.contact.wall_ratio * (a + b * t.table[0].1));
            }
        }
        let one_p = (1.0 - p.poissons_ratio.powi(2)) / p.youngs_modulus;
        let one_w = (1.0 - self.walls.poissons_ratio.powi(2)) / self.walls.youngs_modulus;
        // (what, E*, R*, R_c, gamma) of a pair and of a wall contact.
        let r_c_pair = if radius == CohesionRadius::Effective { 0.5 * r } else { r };
        let contacts = [("pair", 1.0 / (2.0 * one_p), 0.5 * r, r_c_pair, gamma), ("particle-wall", 1.0 / (one_p + one_w), r, r, gamma_wall)];
        for (what, e_star, r_eff, r_c, g) in contacts {
            let f_c = 1.5 * std::f64::consts::PI * g * r_c;
            let delta = match self.contact.normal {
                NormalModel::Hertz => (f_c / (4.0 / 3.0 * e_star * r_eff.sqrt())).powf(2.0 / 3.0),
                NormalModel::Linear { k_n, .. } => f_c / k_n,
            };
            if delta >= r {
                // delta grows as gamma^(2/3) (Hertz) or gamma (linear).
                let ratio = delta / r;
                let g_max = match self.contact.normal {
                    NormalModel::Hertz => g / ratio.powf(1.5),
                    NormalModel::Linear { .. } => g / ratio,
                };
                let stiffer = match (self.contact.normal, what) {
                    (NormalModel::Hertz, "pair") => format!("youngsModulus >= {:.3e} Pa or ", p.youngs_modulus * ratio.powf(1.5)),
                    (NormalModel::Linear { k_n, .. }, _) => format!("normalStiffness >= {:.3e} N/m or ", k_n * ratio),
                    _ => String::new(),
                };
                return Err(DemError::Input(format!(
                    "{}, dictionary 'contact': a resting {what} contact balances the cohesion force 1.5 pi gamma R_c = {f_c:.3e} N \
                     (gamma {g} J/m2) only at an overlap of {ratio:.2} particle radii, so the particles would pass through \
                     {}; use {stiffer}a work of cohesion <= {g_max:.3e} J/m2 (cohesionEnergy{})",
                    self.source.display(),
                    if what == "pair" { "each other" } else { "the wall" },
                    if what == "pair" { "" } else { ", wallCohesionEnergy or wallRatio" }
                )));
            }
        }
        Ok(())
    }

    /// The DEM step [s]: the set `deltaT`, or the Rayleigh fraction of the
    /// Rayleigh time. A set step above the Rayleigh time is refused.
    pub fn dem_time_step(&self) -> Result<f64> {
        let tr = self.particles.rayleigh_time();
        match self.time_step.delta_t {
            Some(dt) if dt > tr => Err(DemError::Input(format!(
                "{}, dictionary 'timeStep': deltaT {:e} s is above the stability limit, the Rayleigh time \
                 {:e} s of these particles; use deltaT <= {:e} (20 % of it is the usual choice) or \
                 remove deltaT to use rayleighFraction",
                self.source.display(),
                dt,
                tr,
                tr
            ))),
            Some(dt) => Ok(dt),
            None => Ok(self.time_step.rayleigh_fraction * tr),
        }
    }
}

/// Default Verlet skin in particle diameters. Measured on the flagship's
/// plugging state at t = 4.5 s (17,500 particles, 2 DEM threads, 0.02 s):
/// the DEM calls took 12.2 s at half a diameter, 10.6 s at 0.3 and 9.7-10.2
/// s at 0.25, and 0.3 is as fast as 0.25 on the lattice deposits of
/// `bench/coupled` (docs/performance.md, "The candidate filter and the default skin").
const DEFAULT_SKIN_DIAMETERS: f64 = 0.3;

/// Most DEM threads per core of the machine (more only slows a run down,
/// and a typo such as 1e12 would never start).
const MAX_THREADS_PER_CORE: i64 = 8;

/// Read the gravitational acceleration from `constant/g` of an OpenFOAM case.
pub fn read_gravity(case_dir: &Path) -> Result<Vec3> {
    let d = Dict::read_file(&case_dir.join("constant").join("g"))?;
    Ok(Vec3::from(d.value::<[f64; 3]>("value")?))
}
#[cfg(test)]
mod tests {
    use super::*;

    /// Through OpenFOAM's reader (the demDictToJson utility ./Allwmake builds).
    fn parse(text: &str) -> Result<Settings> {
        Settings::parse(text, "constant/demProperties")
    }

    const GOOD: &str = "particles { diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }
        contact { restitution 0.8; friction 0.1; }";

    #[test]
    fn rayleigh_time_of_the_papers_ice_is_about_106_us() {
        let s = parse(GOOD).unwrap();
        // physics.md section 4 quotes "about 106 us" for these properties.
        let tr = s.particles.rayleigh_time();
        assert!((tr - 106e-6).abs() < 1e-6, "T_R = {tr}");
        assert!((s.dem_time_step().unwrap() - 0.2 * tr).abs() < 1e-15);
    }

    #[test]
    fn step_above_the_stability_limit_is_refused_with_the_limit() {
        let e = parse(&format!("{GOOD} timeStep {{ deltaT 2e-4; }}")).unwrap().dem_time_step().unwrap_err();
        let m = e.to_string();
        assert!(m.contains("stability limit") && m.contains("1.06"), "{m}");
    }

    /// gamma = 1 J/m2 on E = 1e4 Pa: Hertz balances F_C = 9.4e-4 N only at
    /// delta = (F_C / (4/3 E* sqrt(R*)))^(2/3) = 5.3e-4 m = 2.6 r (pair): refused,
    /// naming both settings; on the paper's E = 1e5 Pa it is 0.57 r: accepted.
    #[test]
    fn cohesion_that_hertz_cannot_hold_is_refused() {
        let sticky = |e: &str| GOOD.replace("youngsModulus 1e5", e).replace("friction 0.1; }", "friction 0.1; cohesionModel constant; cohesionEnergy 1; }");
        let m = parse(&sticky("youngsModulus 1e4")).unwrap_err().to_string();
        assert!(m.contains("2.6") && m.contains("youngsModulus >=") && m.contains("cohesionEnergy"), "{m}");
        parse(&sticky("youngsModulus 1e5")).unwrap();
    }

    #[test]
    fn misspelled_keyword_names_file_and_allowed_keys() {
        let e = parse(&GOOD.replace("density", "densty")).unwrap_err().to_string();
        assert!(e.contains("constant/demProperties") && e.contains("densty") && e.contains("density"), "{e}");
    }

    #[test]
    fn impossible_values_are_refused() {
        for (from, to, key) in [
            ("diameter 4e-4", "diameter -4e-4", "diameter"),
            ("restitution 0.8", "restitution 1.5", "restitution"),
            ("poissonsRatio 0.36", "poissonsRatio 0.5", "poissonsRatio"),
        ] {
            let e = parse(&GOOD.replace(from, to)).unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn temperature_table_interpolates_linearly_and_holds_at_the_ends() {
        let s = parse(&GOOD.replace(
            "friction 0.1; }",
            "friction 0.1; temperature { table ((0 -1.1) (100 -0.6)); cohesionEnergy (0.280 0.061); friction (0.574 -0.015); } }",
        ))
        .unwrap();
        let t = s.contact.temperature.as_ref().unwrap();
        assert_eq!(t.at(-5.0), -1.1);
        assert!((t.at(50.0) - (-0.85)).abs() < 1e-12);
        assert_eq!(t.at(200.0), -0.6);
        assert_eq!(t.cohesion, Some((0.280, 0.061)));
        assert_eq!(t.friction, Some((0.574, -0.015)));
        let e = parse(&GOOD.replace("friction 0.1; }", "friction 0.1; temperature { table ((10 1) (0 2)); } }")).unwrap_err();
        assert!(e.to_string().contains("increasing time"), "{e}");
    }

    #[test]
    fn injection_needs_exactly_one_place_and_one_rate() {
        let both = parse(&format!("{GOOD} injection {{ patch inlet; region ((0 0 0) (1 1 1)); rate 1; }}")).unwrap_err();
        assert!(both.to_string().contains("exactly one of 'patch'"), "{both}");
        let neither = parse(&format!("{GOOD} injection {{ patch inlet; }}")).unwrap_err();
        assert!(neither.to_string().contains("'rate'") && neither.to_string().contains("'solidsFraction'"), "{neither}");
    }

    #[test]
    fn output_writes_vtk_and_the_cloud_by_default_and_checks_the_cloud_name() {
        let s = parse(GOOD).unwrap();
        assert!(s.output.vtk);
        assert_eq!(s.output.cloud.as_deref(), Some("demCloud"));
        let s = parse(&format!("{GOOD} output {{ vtk off; cloudName ice; }}")).unwrap();
        assert!(!s.output.vtk);
        assert_eq!(s.output.cloud.as_deref(), Some("ice"));
        assert!(parse(&format!("{GOOD} output {{ cloud off; }}")).unwrap().output.cloud.is_none());

        let e = parse(&format!("{GOOD} output {{ cloudNme ice; }}")).unwrap_err().to_string();
        assert!(e.contains("constant/demProperties") && e.contains("did you mean 'cloudName'?"), "{e}");
        let e = parse(&format!("{GOOD} output {{ cloud maybe; }}")).unwrap_err().to_string();
        assert!(e.contains("cloud") && e.contains("maybe"), "{e}");
        let e = parse(&format!("{GOOD} output {{ cloudName \"a/b\"; }}")).unwrap_err().to_string();
        assert!(e.contains("dictionary 'output'") && e.contains("'cloudName a/b'") && e.contains("'/'"), "{e}");
    }

    /// The same settings written with OpenFOAM's syntax: `#include`, `$var`,
    /// `${var}`, `$:a.b`, `$..a.b`, `#eval`, a regular-expression keyword and a
    /// sub-dictionary given twice (OpenFOAM merges the two), `#inputMode
    /// protect` (a later timeStep is ignored); the variables are removed
    /// with `#remove`, since unknown keywords are refused.
    #[test]
    fn include_macros_eval_and_a_repeated_dictionary_give_the_flat_settings() {
        let case = std::env::temp_dir().join(format!("rust-dem-syntax-{}", std::process::id()));
        std::fs::create_dir_all(case.join("constant")).unwrap();
        std::fs::write(case.join("constant/material"), "rho 916;\nE 1e5;\n").unwrap();
        let flat = "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }\n\
            particles { diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36; }\n\
            timeStep { rayleighFraction 0.1; }\n\
            contact { restitution 0.8; friction 0.1; rollingFriction 0.002; wallFriction 0.05; wallRatio 0.1; tangentialRestitution 0.1; }\n";
        let rich = "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; } #include \"material\"\n\
            d 4e-4;\n\
            particles { diameter $d; density ${rho}; youngsModulus #eval{ 2*$E/2 }; poissonsRatio 0.36; }\n\
            timeStep { rayleighFraction #eval{ 1/10 }; }\n\
            contact { restitution 0.8; friction 0.1; }\n\
            contact { \"(rolling|wall)Friction\" 0.05; rollingFriction #eval{ 0.001*2 }; wallRatio $:timeStep.rayleighFraction; tangentialRestitution $..timeStep.rayleighFraction; }\n\
            #inputMode protect\n\
            timeStep { rayleighFraction 0.5; }\n\
            #remove (d rho E)\n";
        std::fs::write(case.join("constant/demProperties"), rich).unwrap();
        let from_rich = Settings::read_case(&case).unwrap();
        std::fs::write(case.join("constant/demProperties"), flat).unwrap();
        let from_flat = Settings::read_case(&case).unwrap();
        std::fs::remove_dir_all(&case).unwrap();
        assert_eq!(format!("{from_rich:?}"), format!("{from_flat:?}"));
        assert_eq!(from_rich.contact.rolling_friction, 0.002);
        assert_eq!(from_rich.contact.wall_friction, 0.05);
        assert_eq!(from_rich.particles.youngs_modulus, 1e5);
        assert_eq!((from_rich.time_step.rayleigh_fraction, from_rich.contact.wall_ratio, from_rich.contact.tangential_restitution), (0.1, 0.1, 0.1));
    }

    /// An entry read through `#include` is named with its own file and line.
    #[test]
    fn a_mistake_in_an_included_file_names_that_file_and_line() {
        let case = std::env::temp_dir().join(format!("rust-dem-include-{}", std::process::id()));
        std::fs::create_dir_all(case.join("constant")).unwrap();
        std::fs::write(case.join("constant/contact"), "// contact laws\nrestitution 0.8;\nfriction 0.1;\nnormalModel hertzz;\n").unwrap();
        let text = GOOD.replace("contact { restitution 0.8; friction 0.1; }", "contact\n{\n    #include \"contact\"\n}\n");
        std::fs::write(case.join("constant/demProperties"), format!("FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}\n{text}")).unwrap();
        let m = Settings::read_case(&case).unwrap_err().to_string();
        std::fs::remove_dir_all(&case).unwrap();
        assert!(m.contains("constant/contact line 4, dictionary 'contact'") && m.contains("'hertzz'") && m.contains("hertz, linear"), "{m}");
    }

    /// The JSON tree alone (no converter): what the solver hands over.
    #[test]
    fn settings_from_the_json_tree() {
        let entry = |k: &str, l: usize, v: &str| format!(r#"{{"keyword": "{k}", "file": "P", "line": {l}, "value": {v}}}"#);
        let dict = |k: &str, l: usize, e: &[String]| format!(r#"{{"keyword": "{k}", "file": "P", "line": {l}, "dict": [{}]}}"#, e.join(","));
        let particles = dict("particles", 1, &[entry("diameter", 2, "[4e-4]"), entry("density", 3, "[916]"), entry("youngsModulus", 4, "[1e5]"), entry("poissonsRatio", 5, "[0.36]")]);
        let contact = |rest: &str| dict("contact", 6, &[entry("restitution", 7, rest), entry("friction", 8, "[0.1]")]);
        let json = |rest: &str| format!(r#"{{"keyword": "", "file": "P", "line": 1, "dict": [{particles}, {}]}}"#, contact(rest));
        let s = Settings::from_json(&json("[0.8]")).unwrap();
        assert_eq!((s.contact.restitution, s.particles.diameter, s.source.to_str()), (0.8, 4e-4, Some("P")));
        let m = Settings::from_json(&json("[1.5]")).unwrap_err().to_string();
        assert_eq!(m, "P line 7, dictionary 'contact': 'restitution 1.5' is outside the allowed range [1e-6, 1]");
        assert!(Settings::from_json("{").unwrap_err().to_string().contains("JSON"));
    }

    /// A sub-model dictionary: its variant named by `model`, its coefficients
    /// with defaults, its unknown keywords and models refused.
    #[test]
    fn lubrication_is_picked_by_its_model_keyword() {
        let with = |l: &str| parse(&GOOD.replace("friction 0.1; }", &format!("friction 0.1; lubrication {{ {l} }} }}")));
        let s = with("model joseph; criticalStokes 10;").unwrap();
        assert_eq!(
            s.contact.lubrication,
            Lubrication::Joseph { dry_restitution: 0.8, coefficient: 1.8, roughness_ratio: 1e-3, critical_stokes: 10.0, low_restitution: 0.05 }
        );
        assert_eq!(with("model none;").unwrap().contact.lubrication, Lubrication::None);
        let m = with("model josef;").unwrap_err().to_string();
        assert!(m.contains("dictionary 'contact/lubrication': keyword 'model' has unknown value 'josef' (did you mean 'joseph'?); allowed values: none, joseph"), "{m}");
        let m = with("model joseph; criticalStoke 10;").unwrap_err().to_string();
        assert!(m.contains("unknown keyword 'criticalStoke' in dictionary 'contact/lubrication' (did you mean 'criticalStokes'?)"), "{m}");
        let m = with("model none; criticalStokes 10;").unwrap_err().to_string();
        assert!(m.contains("unknown keyword 'criticalStokes'") && m.contains("allowed keywords: model"), "{m}");
        let m = with("criticalStokes 10;").unwrap_err().to_string();
        assert!(m.contains("keyword 'model' is missing (one of: none, joseph)"), "{m}");
    }

    #[test]
    fn unknown_force_lists_the_valid_ones() {
        let e = parse(&format!("{GOOD} coupling {{ forces (drag lifft); }}")).unwrap_err().to_string();
        assert!(e.contains("lifft") && e.contains("pressureGradient"), "{e}");
    }
}
