//! `constant/demProperties` as serde reads it: one struct per dictionary,
//! keywords as fields (camelCase), sub-model names as enums, range checks
//! in the field types. [`super::Settings`] is built from it.
//!
//! Defaults that depend on other keywords (`wallFriction` = `wallRatio`
//! times `friction`, ...) and checks across keywords are in `super`. The
//! fields are the keywords; their meaning and units are documented on the
//! public types of `super` they become.

use serde::Deserialize;
use serde::de::{self, Deserializer};
use std::marker::PhantomData;

/// A range of allowed values, with the message for a value outside it.
pub trait Bounds {
    /// Whether `v` is allowed.
    fn allows(v: f64) -> bool;
    /// What follows `'keyword value'` in the message when it is not.
    const REFUSAL: &'static str;
}

/// A scalar checked against `B` when it is read: the message names the
/// file, line, keyword, value and the allowed range.
#[derive(Debug, Clone, Copy)]
pub struct Ranged<B>(f64, PhantomData<B>);

impl<B> Ranged<B> {
    /// The value.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl<'de, B: Bounds> Deserialize<'de> for Ranged<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        if B::allows(v) { Ok(Ranged(v, PhantomData)) } else { Err(de::Error::custom(B::REFUSAL)) }
    }
}

macro_rules! bounds {
    ($($(#[$doc:meta])* $name:ident: |$v:ident| $allows:expr, $refusal:expr;)*) => {$(
        $(#[$doc])*
        #[derive(Debug, Clone, Copy)]
        pub enum $name {}
        impl Bounds for $name {
            fn allows($v: f64) -> bool {
                $allows
            }
            const REFUSAL: &'static str = $refusal;
        }
    )*};
}

bounds! {
    /// (0, inf).
    Positive: |v| v > 0.0, "must be positive";
    /// Poisson's ratio, (-1, 0.5).
    Poisson: |v| v > -1.0 && v < 0.5, "is outside the allowed range (-1, 0.5)";
    /// A restitution or fraction, [1e-6, 1].
    Unit: |v| (1e-6..=1.0).contains(&v), "is outside the allowed range [1e-6, 1]";
    /// [0, 1].
    ClosedUnit: |v| (0.0..=1.0).contains(&v), "is outside the allowed range [0, 1]";
    /// [0, inf) and finite.
    NonNegative: |v| (0.0..=f64::MAX).contains(&v), "is outside the allowed range [0, inf)";
    /// x_c / x_0 of lubrication, [1e-12, 1].
    Roughness: |v| (1e-12..=1.0).contains(&v), "is outside the allowed range [1e-12, 1]";
    /// Solids volume fraction of an inflow, [0, 0.6].
    SolidsFraction: |v| (0.0..=0.6).contains(&v), "is outside the allowed range [0, 0.6]";
    /// Lower bound of the void fraction, [0.01, 1].
    AlphaMin: |v| (0.01..=1.0).contains(&v), "is outside the allowed range [0.01, 1]";
    /// Fraction of the reference velocity that means blocked, (0, 1).
    BlockedFraction: |v| (1e-6..=0.999).contains(&v), "is outside the allowed range [1e-6, 0.999]";
    /// Relaxation of the inlet calibration, [1e-3, 1].
    Relaxation: |v| (1e-3..=1.0).contains(&v), "is outside the allowed range [0.001, 1]";
    /// A particle diameter [m], [1e-9, 1].
    Diameter: |v| (1e-9..=1.0).contains(&v), "is outside the allowed range [1e-9, 1] m";
    /// A solid's density [kg/m3], (0, 1e5] (osmium, the densest, has 22,590).
    Density: |v| v > 0.0 && v <= 1e5, "is outside the allowed range (0, 1e5] kg/m3 (the densest solid, osmium, has 22,590)";
    /// A Young's modulus [Pa], (0, 1e13] (diamond has about 1.1e12).
    Modulus: |v| v > 0.0 && v <= 1e13, "is outside the allowed range (0, 1e13] Pa (diamond has about 1.1e12)";
}

/// The top level of demProperties.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Top {
    /// The header (the converter leaves it out; accepted when present).
    #[serde(rename = "FoamFile")]
    #[expect(dead_code, reason = "accepted, not used")]
    pub foam_file: Option<de::IgnoredAny>,
    pub particles: Particles,
    pub walls: Option<Walls>,
    pub contact: Contact,
    pub time_step: Option<TimeStep>,
    pub periodic: Option<Vec<Axis>>,
    pub injection: Option<Injection>,
    pub coupling: Option<Coupling>,
    pub output: Option<Output>,
    pub threads: Option<i64>,
    pub fluid_viscosity: Option<Ranged<Positive>>,
    pub neighbour_list: Option<NeighbourList>,
    pub initial_particles: Option<String>,
    pub monitor: Option<Monitor>,
    /// Start the DEM empty at a time that has no DEM state although a
    /// coupled run wrote it (read by the solver).
    #[expect(dead_code, reason = "read by the solver")]
    pub start_empty: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Particles {
    pub diameter: Ranged<Diameter>,
    pub density: Ranged<Density>,
    pub youngs_modulus: Ranged<Modulus>,
    pub poissons_ratio: Ranged<Poisson>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Walls {
    pub patches: Option<Vec<String>>,
    pub stl: Option<Vec<String>>,
    pub youngs_modulus: Option<Ranged<Modulus>>,
    pub poissons_ratio: Option<Ranged<Poisson>>,
}

/// `normalModel`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Normal {
    Hertz,
    Linear,
}

/// `normalIntegration`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum NormalIntegration {
    Subcycled,
    Explicit,
}

/// `cohesionModel`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Cohesion {
    None,
    Constant,
}

/// `cohesionRadius`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum CohesionRadius {
    Effective,
    Particle,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Contact {
    pub normal_model: Option<Normal>,
    pub normal_integration: Option<NormalIntegration>,
    pub normal_stiffness: Option<Ranged<Positive>>,
    pub tangential_stiffness_ratio: Option<Ranged<Positive>>,
    pub restitution: Ranged<Unit>,
    pub tangential_restitution: Option<Ranged<Unit>>,
    pub friction: Ranged<NonNegative>,
    pub wall_friction: Option<Ranged<NonNegative>>,
    pub rolling_friction: Option<Ranged<NonNegative>>,
    pub wall_ratio: Option<Ranged<ClosedUnit>>,
    pub cohesion_model: Option<Cohesion>,
    pub cohesion_energy: Option<Ranged<NonNegative>>,
    pub wall_cohesion_energy: Option<Ranged<NonNegative>>,
    pub cohesion_radius: Option<CohesionRadius>,
    pub lubrication: Option<Lubrication>,
    pub temperature: Option<Temperature>,
    pub overlap_warning: Option<Ranged<Positive>>,
}

/// `lubrication { model joseph; ... }`: the sub-model named by `model`.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Lubrication {
    None,
    #[serde(rename_all = "camelCase")]
    Joseph {
        dry_restitution: Option<Ranged<Unit>>,
        coefficient: Option<Ranged<Positive>>,
        roughness_ratio: Option<Ranged<Roughness>>,
        critical_stokes: Option<Ranged<Positive>>,
        low_restitution: Option<Ranged<Unit>>,
    },
}

/// `(a b)` of a + b T.
#[derive(Debug, Clone, Copy)]
pub struct Linear(pub f64, pub f64);

impl<'de> Deserialize<'de> for Linear {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Vec::<f64>::deserialize(d)?.as_slice() {
            [a, b] => Ok(Linear(*a, *b)),
            _ => Err(de::Error::custom("must be (a b) for a + b T")),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Temperature {
    pub table: Vec<(f64, f64)>,
    pub cohesion_energy: Option<Linear>,
    pub friction: Option<Linear>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TimeStep {
    pub rayleigh_fraction: Option<Ranged<Unit>>,
    #[serde(rename = "deltaT")]
    pub delta_t: Option<Ranged<Positive>>,
}

/// An axis of `periodic`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Axis {
    X,
    Y,
    Z,
}

/// `velocity fluid;`, `velocity meanFlow;` or `velocity (x y z);`.
#[derive(Debug, Clone, Copy)]
pub enum Velocity {
    Fluid,
    MeanFlow,
    Fixed([f64; 3]),
}

impl<'de> Deserialize<'de> for Velocity {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = Velocity;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("fluid, meanFlow or a vector (x y z)")
            }
            fn visit_str<E: de::Error>(self, w: &str) -> Result<Velocity, E> {
                match w {
                    "fluid" => Ok(Velocity::Fluid),
                    "meanFlow" => Ok(Velocity::MeanFlow),
                    _ => Err(E::custom(format!(
                        "has unknown value '{w}'{}; allowed values: fluid, meanFlow, or a vector (x y z)",
                        super::tree::did_you_mean(w, &["fluid", "meanFlow"])
                    ))),
                }
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut s: A) -> Result<Velocity, A::Error> {
                let mut v = [0.0; 3];
                for (k, c) in v.iter_mut().enumerate() {
                    *c = s.next_element()?.ok_or_else(|| de::Error::invalid_length(k, &self))?;
                }
                match s.next_element::<f64>()? {
                    None => Ok(Velocity::Fixed(v)),
                    Some(_) => Err(de::Error::custom("must be fluid, meanFlow or a vector (x y z)")),
                }
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Injection {
    pub patch: Option<String>,
    pub region: Option<[[f64; 3]; 2]>,
    pub rate: Option<Ranged<NonNegative>>,
    pub solids_fraction: Option<Ranged<SolidsFraction>>,
    pub start_time: Option<f64>,
    pub end_time: Option<f64>,
    pub velocity: Option<Velocity>,
    pub seed: Option<i64>,
}

/// `voidFractionModel`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum VoidFraction {
    Divided,
    Centre,
}

/// `dragCorrection`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum DragCorrection {
    None,
    DiFelice,
}

/// `fluidVelocity`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum FluidVelocity {
    Cell,
    Interpolated,
}

/// One of `forces`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Force {
    Drag,
    PressureGradient,
    Lift,
}

/// `faceConductance` (read by the solver).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum FaceConductance {
    Linear,
    Harmonic,
}

/// `laminarSwitch` (read by the solver, which checks the patch).
#[derive(Debug, Deserialize)]
#[expect(dead_code, reason = "read by the solver; checked here")]
pub struct LaminarSwitch {
    #[serde(rename = "Re")]
    pub re: f64,
    pub patch: String,
    pub diameter: Ranged<Positive>,
}

/// `coupling`, shared with the solver: its keywords are checked here too,
/// so that `rust-dem check` and the solver refuse the same mistakes.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Coupling {
    pub void_fraction_model: Option<VoidFraction>,
    pub alpha_min: Option<Ranged<AlphaMin>>,
    pub smoothing: Option<usize>,
    pub forces: Option<Vec<Force>>,
    pub drag_correction: Option<DragCorrection>,
    pub fluid_velocity: Option<FluidVelocity>,
    pub outlet_patches: Option<Vec<String>>,
    pub self_induced_kernel: Option<String>,
    // Read by the solver; checked here.
    #[expect(dead_code, reason = "read by the solver")]
    pub ddt_voidfraction: Option<bool>,
    #[expect(dead_code, reason = "read by the solver")]
    pub laminar_switch: Option<LaminarSwitch>,
    #[expect(dead_code, reason = "read by the solver")]
    pub library: Option<String>,
    #[expect(dead_code, reason = "read by the solver")]
    pub void_fraction_time_averaging: Option<Ranged<NonNegative>>,
    #[expect(dead_code, reason = "read by the solver")]
    pub face_conductance: Option<FaceConductance>,
    #[expect(dead_code, reason = "read by the solver")]
    pub concurrent_dem: Option<bool>,
    #[expect(dead_code, reason = "read by the solver")]
    pub parallel_dem: Option<ParallelDem>,
}

/// `parallelDem`: where the DEM of a decomposed run (mpirun -np N
/// demPimpleFoam -parallel) lives (read by the solver; docs/parallel.md).
#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum ParallelDem {
    /// Decomposed with the mesh: each rank steps the particles in its cells.
    Decomposed,
    /// Whole on the master, the fluid gathered there each step.
    Master,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Output {
    pub vtk: Option<bool>,
    pub cloud: Option<bool>,
    pub cloud_name: Option<String>,
    pub dump_interval: Option<Ranged<Positive>>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct NeighbourList {
    pub skin: Option<Ranged<Positive>>,
    pub adaptive_skin: Option<bool>,
}

/// `monitor/calibration` (read by the solver; checked here).
#[derive(Debug, Deserialize)]
#[expect(dead_code, reason = "read by the solver; checked here")]
#[serde(rename_all = "camelCase")]
pub struct Calibration {
    pub mean_velocity: Ranged<Positive>,
    pub interval: Option<Ranged<Positive>>,
    pub relaxation: Option<Ranged<Relaxation>>,
    pub until: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Monitor {
    pub patch: Option<String>,
    pub pressure_patches: Option<Vec<String>>,
    pub blocked_fraction: Option<Ranged<BlockedFraction>>,
    pub window: Option<Ranged<Positive>>,
    pub stop_when_blocked: Option<bool>,
    pub deposit_speed: Option<Ranged<Positive>>,
    pub progress_interval: Option<Ranged<Positive>>,
    #[expect(dead_code, reason = "read by the solver")]
    pub calibration: Option<Calibration>,
}
