//! Settings read from `constant/demProperties` (OpenFOAM dictionary syntax).
//!
//! Every sub-model is chosen by keyword and becomes an enum variant with named
//! coefficients. Unknown keywords, unknown model names and physically
//! impossible values are refused with the file, the keyword and what is allowed.

use crate::Vec3;
use crate::dict::Dict;
use crate::error::{DemError, Result};
pub use crate::monitor::MonitorProps;
use std::path::{Path, PathBuf};

/// Top-level keywords of demProperties. `coupling` is shared with the solver.
const TOP_KEYS: &[&str] = &[
    "FoamFile", "particles", "walls", "contact", "timeStep", "periodic", "injection", "coupling",
    "output", "threads", "fluidViscosity", "neighbourList", "initialParticles", "monitor",
];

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
}

/// What is written at write times.
#[derive(Debug, Clone)]
pub struct OutputProps {
    /// Write the particles as legacy VTK (`<time>/dem/particles.vtk`).
    pub vtk: bool,
    /// Name of the OpenFOAM Lagrangian cloud the particles are written as
    /// (`<time>/lagrangian/<name>/`, see [`crate::cloud`]); `None` when off.
    pub cloud: Option<String>,
}

impl OutputProps {
    /// The cloud name used when `cloudName` is not given.
    pub const DEFAULT_CLOUD_NAME: &'static str = "demCloud";

    /// Read `output { vtk on; cloud on; cloudName demCloud; }`; every entry
    /// is optional and both outputs are on by default.
    fn from_dict(d: Option<&Dict>) -> Result<OutputProps> {
        let Some(d) = d else {
            return Ok(OutputProps { vtk: true, cloud: Some(Self::DEFAULT_CLOUD_NAME.into()) });
        };
        d.check_keys(&["vtk", "cloud", "cloudName"])?;
        let name = d.word_or("cloudName", Self::DEFAULT_CLOUD_NAME)?;
        if let Err(why) = crate::io::cloud::check_name(&name) {
            return Err(DemError::Input(format!(
                "{}, dictionary '{}': 'cloudName {}' is not a valid cloud name: {}. It becomes the folder \
                 <time>/lagrangian/<cloudName>, e.g. 'cloudName {};'",
                d.source(),
                d.scope(),
                name,
                why,
                Self::DEFAULT_CLOUD_NAME
            )));
        }
        Ok(OutputProps { vtk: d.switch_or("vtk", true)?, cloud: d.switch_or("cloud", true)?.then_some(name) })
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
    /// Dynamic viscosity of the fluid [Pa s] for lubrication in DEM-only runs
    /// (a coupled run takes it from the fluid).
    pub fluid_viscosity: f64,
    /// File of particles present at the start (`x y z [radius]` per line,
    /// relative to the case folder), if any.
    pub initial_particles: Option<PathBuf>,
    /// Verlet skin [m]: neighbour lists hold pairs closer than the contact
    /// distance plus this, rebuilt when a particle has moved half of it.
    pub skin: f64,
    /// Plug monitor (mean velocity, deposits, blockage time), if set.
    pub monitor: Option<MonitorProps>,
}

/// The `monitor` dictionary. The solver reads `pressurePatches` and
/// `calibration` itself; they are checked here so that `rust-dem check`
/// catches their mistakes too.
fn monitor_props(d: &Dict) -> Result<MonitorProps> {
    d.check_keys(&["patch", "pressurePatches", "blockedFraction", "window", "stopWhenBlocked", "depositSpeed", "progressInterval", "calibration"])?;
    let def = MonitorProps::default();
    if d.contains("pressurePatches") {
        let w = d.words("pressurePatches")?;
        if w.len() != 2 {
            return Err(DemError::Input(format!(
                "{}, dictionary 'monitor': 'pressurePatches' needs two patch names (upstream downstream), got {}",
                d.source(),
                w.len()
            )));
        }
    }
    if let Some(c) = d.sub_dict_opt("calibration") {
        c.check_keys(&["meanVelocity", "interval", "relaxation", "until"])?;
        positive(c, "meanVelocity", c.scalar("meanVelocity")?)?;
        positive(c, "interval", c.scalar_or("interval", 0.05)?)?;
        in_range(c, "relaxation", c.scalar_or("relaxation", 0.5)?, 1e-3, 1.0, "(0, 1]")?;
        if c.contains("until") {
            c.scalar("until")?;
        }
    }
    Ok(MonitorProps {
        patch: d.word_or("patch", &def.patch)?,
        blocked_fraction: in_range(d, "blockedFraction", d.scalar_or("blockedFraction", def.blocked_fraction)?, 1e-6, 0.999, "(0, 1)")?,
        window: positive(d, "window", d.scalar_or("window", def.window)?)?,
        stop_when_blocked: d.switch_or("stopWhenBlocked", def.stop_when_blocked)?,
        deposit_speed: positive(d, "depositSpeed", d.scalar_or("depositSpeed", def.deposit_speed)?)?,
        progress_interval: positive(d, "progressInterval", d.scalar_or("progressInterval", def.progress_interval)?)?,
    })
}

fn positive(d: &Dict, key: &str, v: f64) -> Result<f64> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(DemError::Input(format!(
            "{}, dictionary '{}': '{} {}' must be positive",
            d.source(),
            d.scope(),
            key,
            v
        )))
    }
}

fn in_range(d: &Dict, key: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<f64> {
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(DemError::Input(format!(
            "{}, dictionary '{}': '{} {}' is outside the allowed range {}",
            d.source(),
            d.scope(),
            key,
            v,
            what
        )))
    }
}

fn poisson(d: &Dict, key: &str, v: f64) -> Result<f64> {
    if v > -1.0 && v < 0.5 {
        Ok(v)
    } else {
        Err(DemError::Input(format!(
            "{}, dictionary '{}': '{} {}' is outside the allowed range (-1, 0.5)",
            d.source(),
            d.scope(),
            key,
            v
        )))
    }
}

impl Settings {
    /// Read `constant/demProperties` of the case in `case_dir`.
    pub fn read_case(case_dir: &Path) -> Result<Settings> {
        Self::read_file(&case_dir.join("constant").join("demProperties"))
    }

    /// Settings from dictionary text (`source` names it in messages).
    pub fn parse(text: &str, source: &str) -> Result<Settings> {
        let dict = Dict::parse(text, source)?;
        Self::from_dict(&dict, Path::new(source))
    }

    /// Read a settings file.
    pub fn read_file(path: &Path) -> Result<Settings> {
        let dict = Dict::read_file(path)?;
        Self::from_dict(&dict, path)
    }

    /// Build the settings from a parsed dictionary.
    pub fn from_dict(top: &Dict, path: &Path) -> Result<Settings> {
        top.check_keys(TOP_KEYS)?;

        let d = top.sub_dict("particles")?;
        d.check_keys(&["diameter", "density", "youngsModulus", "poissonsRatio"])?;
        let particles = ParticleProps {
            diameter: positive(d, "diameter", d.scalar("diameter")?)?,
            density: positive(d, "density", d.scalar("density")?)?,
            youngs_modulus: positive(d, "youngsModulus", d.scalar("youngsModulus")?)?,
            poissons_ratio: poisson(d, "poissonsRatio", d.scalar("poissonsRatio")?)?,
        };

        let walls = match top.sub_dict_opt("walls") {
            Some(d) => {
                d.check_keys(&["patches", "stl", "youngsModulus", "poissonsRatio"])?;
                let stl = match d.tokens("stl") {
                    Ok([crate::dict::Token::List(items)]) => items
                        .iter()
                        .map(|t| match t {
                            crate::dict::Token::Str(s) | crate::dict::Token::Word(s) => Ok(PathBuf::from(s)),
                            _ => Err(DemError::Input(format!("{}, dictionary 'walls': 'stl' must list file names, e.g. stl (\"plate.stl\");", d.source()))),
                        })
                        .collect::<Result<Vec<_>>>()?,
                    Ok(_) => return Err(DemError::Input(format!("{}, dictionary 'walls': 'stl' must list file names, e.g. stl (\"plate.stl\");", d.source()))),
                    Err(_) => Vec::new(),
                };
                WallProps {
                    stl,
                    patches: if d.contains("patches") { Some(d.words("patches")?) } else { None },
                    youngs_modulus: positive(d, "youngsModulus", d.scalar_or("youngsModulus", 6.3e10)?)?,
                    poissons_ratio: poisson(d, "poissonsRatio", d.scalar_or("poissonsRatio", 0.23)?)?,
                }
            }
            None => WallProps { patches: None, stl: Vec::new(), youngs_modulus: 6.3e10, poissons_ratio: 0.23 },
        };

        let d = top.sub_dict("contact")?;
        d.check_keys(&[
            "normalModel", "normalStiffness", "tangentialStiffnessRatio", "restitution",
            "tangentialRestitution", "friction", "wallFriction", "rollingFriction", "wallRatio",
            "cohesionModel", "cohesionEnergy", "wallCohesionEnergy", "cohesionRadius",
            "lubrication", "temperature", "overlapWarning",
        ])?;
        let normal = match d.selection_or("normalModel", &["hertz", "linear"], "hertz")?.as_str() {
            "linear" => {
                let k_n = positive(d, "normalStiffness", d.scalar("normalStiffness")?)?;
                let ratio = positive(d, "tangentialStiffnessRatio", d.scalar_or("tangentialStiffnessRatio", 2.0 / 7.0)?)?;
                NormalModel::Linear { k_n, k_t: ratio * k_n }
            }
            _ => NormalModel::Hertz,
        };
        let wall_ratio = in_range(d, "wallRatio", d.scalar_or("wallRatio", 1.0)?, 0.0, 1.0, "[0, 1]")?;
        let friction = d.scalar("friction")?;
        let cohesion = match d.selection_or("cohesionModel", &["none", "constant"], "none")?.as_str() {
            "constant" => {
                let energy = d.scalar("cohesionEnergy")?;
                in_range(d, "cohesionEnergy", energy, 0.0, f64::MAX, "[0, inf)")?;
                let wall_energy = d.scalar_or("wallCohesionEnergy", wall_ratio * energy)?;
                in_range(d, "wallCohesionEnergy", wall_energy, 0.0, f64::MAX, "[0, inf)")?;
                let radius =
                    match d.selection_or("cohesionRadius", &["effective", "particle"], "particle")?.as_str() {
                        "effective" => CohesionRadius::Effective,
                        _ => CohesionRadius::Particle,
                    };
                CohesionModel::Constant { energy, wall_energy, radius }
            }
            _ => CohesionModel::None,
        };
        let lubrication = match d.sub_dict_opt("lubrication") {
            None => Lubrication::None,
            Some(l) => {
                l.check_keys(&["model", "dryRestitution", "coefficient", "roughnessRatio", "criticalStokes", "lowRestitution"])?;
                match l.selection("model", &["none", "joseph"])?.as_str() {
                    "joseph" => Lubrication::Joseph {
                        dry_restitution: in_range(l, "dryRestitution", l.scalar_or("dryRestitution", 0.8)?, 1e-6, 1.0, "(0, 1]")?,
                        coefficient: positive(l, "coefficient", l.scalar_or("coefficient", 1.8)?)?,
                        roughness_ratio: in_range(l, "roughnessRatio", l.scalar_or("roughnessRatio", 1e-3)?, 1e-12, 1.0, "(0, 1]")?,
                        critical_stokes: positive(l, "criticalStokes", l.scalar_or("criticalStokes", 17.0)?)?,
                        low_restitution: in_range(l, "lowRestitution", l.scalar_or("lowRestitution", 0.05)?, 1e-6, 1.0, "(0, 1]")?,
                    },
                    _ => Lubrication::None,
                }
            }
        };
        let temperature = match d.sub_dict_opt("temperature") {
            None => None,
            Some(t) => {
                t.check_keys(&["table", "cohesionEnergy", "friction"])?;
                let table = t.scalar_pairs("table")?;
                if table.is_empty() || table.windows(2).any(|w| w[1].0 < w[0].0) {
                    return Err(DemError::Input(format!(
                        "{}, dictionary 'contact/temperature': 'table' must hold (time temperature) pairs in increasing time",
                        t.source()
                    )));
                }
                let pair = |key: &str| -> Result<Option<(f64, f64)>> {
                    if !t.contains(key) {
                        return Ok(None);
                    }
                    let v = t.scalar_pairs(key).ok().filter(|v| v.len() == 1);
                    match v {
                        Some(v) => Ok(Some(v[0])),
                        None => {
                            let tok = t.tokens(key)?;
                            match tok {
                                [crate::dict::Token::List(l)] if l.len() == 2 => match (&l[0], &l[1]) {
                                    (crate::dict::Token::Number(a), crate::dict::Token::Number(b)) => Ok(Some((*a, *b))),
                                    _ => Err(DemError::Input(format!("{}, dictionary 'contact/temperature': '{key}' must be (a b) for a + b T", t.source()))),
                                },
                                _ => Err(DemError::Input(format!("{}, dictionary 'contact/temperature': '{key}' must be (a b) for a + b T", t.source()))),
                            }
                        }
                    }
                };
                Some(TemperatureProps { table, cohesion: pair("cohesionEnergy")?, friction: pair("friction")? })
            }
        };
        let restitution = in_range(d, "restitution", d.scalar("restitution")?, 1e-6, 1.0, "(0, 1]")?;
        let contact = ContactProps {
            normal,
            restitution,
            tangential_restitution: in_range(d, "tangentialRestitution", d.scalar_or("tangentialRestitution", restitution)?, 1e-6, 1.0, "(0, 1]")?,
            wall_ratio,
            lubrication,
            temperature,
            friction: in_range(d, "friction", friction, 0.0, f64::MAX, "[0, inf)")?,
            wall_friction: in_range(d, "wallFriction", d.scalar_or("wallFriction", wall_ratio * friction)?, 0.0, f64::MAX, "[0, inf)")?,
            rolling_friction: in_range(d, "rollingFriction", d.scalar_or("rollingFriction", 0.0)?, 0.0, f64::MAX, "[0, inf)")?,
            cohesion,
            overlap_warning: positive(d, "overlapWarning", d.scalar_or("overlapWarning", 0.5)?)?,
        };

        let time_step = match top.sub_dict_opt("timeStep") {
            Some(d) => {
                d.check_keys(&["rayleighFraction", "deltaT"])?;
                TimeStepProps {
                    rayleigh_fraction: in_range(d, "rayleighFraction", d.scalar_or("rayleighFraction", 0.2)?, 1e-6, 1.0, "(0, 1]")?,
                    delta_t: if d.contains("deltaT") { Some(positive(d, "deltaT", d.scalar("deltaT")?)?) } else { None },
                }
            }
            None => TimeStepProps { rayleigh_fraction: 0.2, delta_t: None },
        };

        let mut periodic = [false; 3];
        if top.contains("periodic") {
            for w in top.words("periodic")? {
                match w.as_str() {
                    "x" => periodic[0] = true,
                    "y" => periodic[1] = true,
                    "z" => periodic[2] = true,
                    other => {
                        return Err(DemError::Input(format!(
                            "{}: keyword 'periodic' has unknown axis '{}'; allowed values: x, y, z",
                            top.source(),
                            other
                        )));
                    }
                }
            }
        }

        let injection = match top.sub_dict_opt("injection") {
            Some(d) => {
                d.check_keys(&["patch", "region", "rate", "solidsFraction", "startTime", "endTime", "velocity", "seed"])?;
                let region = match d.tokens("region") {
                    Ok([crate::dict::Token::List(c)]) => match c.as_slice() {
                        [crate::dict::Token::List(a), crate::dict::Token::List(b)] if a.len() == 3 && b.len() == 3 => {
                            let num = |t: &crate::dict::Token| if let crate::dict::Token::Number(x) = t { Some(*x) } else { None };
                            let v = |l: &[crate::dict::Token]| -> Option<Vec3> { Some(Vec3::new(num(&l[0])?, num(&l[1])?, num(&l[2])?)) };
                            match (v(a), v(b)) {
                                (Some(lo), Some(hi)) if (0..3).all(|k| hi[k] > lo[k]) => Some((lo, hi)),
                                _ => None,
                            }
                        }
                        _ => None,
                    }
                    .map(Some)
                    .ok_or_else(|| DemError::Input(format!("{}, dictionary 'injection': 'region' must be ((xmin ymin zmin) (xmax ymax zmax)) with max > min", d.source())))?,
                    Ok(_) => return Err(DemError::Input(format!("{}, dictionary 'injection': 'region' must be ((xmin ymin zmin) (xmax ymax zmax))", d.source()))),
                    Err(_) => None,
                };
                if region.is_some() == d.contains("patch") {
                    return Err(DemError::Input(format!("{}, dictionary 'injection': give exactly one of 'patch' (inlet patch name) or 'region' (a box)", d.source())));
                }
                if region.is_some() && d.contains("solidsFraction") {
                    return Err(DemError::Input(format!("{}, dictionary 'injection': 'solidsFraction' needs a 'patch' (the flow rate through it); use 'rate' with a region", d.source())));
                }
                let velocity = match d.tokens("velocity") {
                    Ok(_) if d.word("velocity").is_ok() => match d.selection("velocity", &["fluid", "meanFlow"])?.as_str() {
                        "meanFlow" => InjectionVelocity::MeanFlow,
                        _ => InjectionVelocity::Fluid,
                    },
                    Ok(_) => InjectionVelocity::Fixed(Vec3::from(d.vector("velocity")?)),
                    Err(_) => InjectionVelocity::Fluid,
                };
                Some(InjectionProps {
                    patch: if region.is_some() { String::new() } else { d.word("patch")? },
                    region,
                    rate: match (d.contains("rate"), d.contains("solidsFraction")) {
                        (true, false) => InjectionRate::Fixed(in_range(d, "rate", d.scalar("rate")?, 0.0, f64::MAX, "[0, inf)")?),
                        (false, true) => InjectionRate::SolidsFraction(in_range(d, "solidsFraction", d.scalar("solidsFraction")?, 0.0, 0.6, "[0, 0.6]")?),
                        _ => {
                            return Err(DemError::Input(format!(
                                "{}, dictionary 'injection': give exactly one of 'rate' (particles per second) or 'solidsFraction' (volume fraction of the inflow)",
                                d.source()
                            )));
                        }
                    },
                    start_time: d.scalar_or("startTime", 0.0)?,
                    end_time: d.scalar_or("endTime", f64::MAX)?,
                    velocity,
                    seed: d.label_or("seed", 1)?.unsigned_abs(),
                })
            }
            None => None,
        };

        let coupling = match top.sub_dict_opt("coupling") {
            Some(d) => {
                // Keys read by the solver (demPimpleFoam) are accepted here too.
                d.check_keys(&[
                    "voidFractionModel", "alphaMin", "smoothing", "forces", "dragCorrection", "fluidVelocity", "outletPatches", "ddtVoidfraction",
                    "laminarSwitch", "library", "voidFractionTimeAveraging", "faceConductance",
                ])?;
                let mut forces = FluidForces {
                    drag: false,
                    pressure_gradient: false,
                    lift: false,
                    di_felice: d.selection_or("dragCorrection", &["none", "diFelice"], "none")? == "diFelice",
                    interpolate: d.selection_or("fluidVelocity", &["cell", "interpolated"], "cell")? == "interpolated",
                };
                let allowed = ["drag", "pressureGradient", "lift"];
                let names = if d.contains("forces") {
                    d.words("forces")?
                } else {
                    vec!["drag".into(), "pressureGradient".into()]
                };
                for w in names {
                    match w.as_str() {
                        "drag" => forces.drag = true,
                        "pressureGradient" => forces.pressure_gradient = true,
                        "lift" => forces.lift = true,
                        other => {
                            return Err(DemError::Input(format!(
                                "{}, dictionary 'coupling': keyword 'forces' has unknown force '{}'; allowed values: {}",
                                d.source(),
                                other,
                                allowed.join(", ")
                            )));
                        }
                    }
                }
                CouplingProps {
                    void_fraction: match d.selection_or("voidFractionModel", &["divided", "centre"], "divided")?.as_str() {
                        "centre" => VoidFractionModel::Centre,
                        _ => VoidFractionModel::Divided,
                    },
                    alpha_min: in_range(d, "alphaMin", d.scalar_or("alphaMin", 0.3)?, 0.01, 1.0, "[0.01, 1]")?,
                    smoothing: d.label_or("smoothing", 0)?.clamp(0, 1000) as usize,
                    forces,
                    outlet_patches: if d.contains("outletPatches") { d.words("outletPatches")? } else { vec![] },
                }
            }
            None => CouplingProps {
                void_fraction: VoidFractionModel::Divided,
                alpha_min: 0.3,
                smoothing: 0,
                forces: FluidForces { drag: true, pressure_gradient: true, lift: false, di_felice: false, interpolate: false },
                outlet_patches: vec![],
            },
        };

        let output = OutputProps::from_dict(top.sub_dict_opt("output"))?;
        let threads = top.label_or("threads", 0)?;
        if threads < 0 {
            return Err(DemError::Input(format!("{}: 'threads {}' must be 0 (automatic) or positive", top.source(), threads)));
        }

        let skin = match top.sub_dict_opt("neighbourList") {
            Some(n) => {
                n.check_keys(&["skin"])?;
                positive(n, "skin", n.scalar_or("skin", 0.5 * particles.diameter)?)?
            }
            None => 0.5 * particles.diameter,
        };
        let monitor = match top.sub_dict_opt("monitor") {
            Some(d) => Some(monitor_props(d)?),
            None => None,
        };
        let settings = Settings {
            source: path.to_path_buf(),
            particles,
            walls,
            contact,
            time_step,
            periodic,
            injection,
            coupling,
            output,
            threads: threads as usize,
            fluid_viscosity: top.scalar_or("fluidViscosity", 1e-3)?,
            initial_particles: match top.tokens("initialParticles") {
                Ok([crate::dict::Token::Str(f)]) => Some(PathBuf::from(f)),
                Ok(_) => Some(PathBuf::from(top.word("initialParticles")?)),
                Err(_) => None,
            },
            skin,
            monitor,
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

/// Read the gravitational acceleration from `constant/g` of an OpenFOAM case.
pub fn read_gravity(case_dir: &Path) -> Result<Vec3> {
    let path = case_dir.join("constant").join("g");
    let d = Dict::read_file(&path)?;
    Ok(Vec3::from(d.vector("value")?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Settings> {
        let d = Dict::parse(text, "constant/demProperties")?;
        Settings::from_dict(&d, Path::new("constant/demProperties"))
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
        let e = parse(&format!("{GOOD} output {{ cloudName a/b; }}")).unwrap_err().to_string();
        assert!(e.contains("dictionary 'output'") && e.contains("'cloudName a/b'") && e.contains("'/'"), "{e}");
    }

    #[test]
    fn unknown_force_lists_the_valid_ones() {
        let e = parse(&format!("{GOOD} coupling {{ forces (drag lifft); }}")).unwrap_err().to_string();
        assert!(e.contains("lifft") && e.contains("pressureGradient"), "{e}");
    }
}
