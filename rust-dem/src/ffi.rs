//! The C ABI (header `include/rust_dem.h`, generated from this file by
//! cbindgen and kept in agreement by a test).
//!
//! Conventions: an opaque handle with paired create/destroy; every fallible
//! call returns an [`RdemStatus`] and leaves a message readable with
//! [`rdem_last_error`] on the calling thread; null pointers are checked;
//! panics are caught here and never unwind into C or C++; bulk data travels as
//! flat `double` arrays with their lengths.

use crate::Vec3;
use crate::coupled_run::CoupledRun;
use crate::diagnostics::messages::{self, Level};
use crate::error::DemError;
use crate::geometry::mesh::{FoamMesh, Patch};
use crate::io;
use crate::monitor::FlowSample;
use crate::world::{Exchange, World};
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// Version of this ABI; a caller built against another header refuses to run.
pub const RDEM_ABI_VERSION: u32 = 6;

/// Status of a call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RdemStatus {
    /// Success.
    RdemOk = 0,
    /// A required pointer was null.
    RdemNullPointer = 1,
    /// Bad settings or input data; the message names the file and keyword.
    RdemInvalidInput = 2,
    /// The simulation failed (non-finite values, unstable step, ...).
    RdemPhysicsError = 3,
    /// Reading or writing a file failed.
    RdemIoError = 4,
    /// Call made in the wrong order.
    RdemStateError = 5,
    /// A bug in the library (a caught panic); the message says where.
    RdemInternalError = 6,
}

/// Opaque DEM world (a world in a coupled run, [`CoupledRun`]).
pub struct RdemWorld {
    run: CoupledRun,
}

/// Receiver of the library's messages: `level` 0 for a note, 1 for a
/// warning; `message` is NUL-terminated UTF-8, valid during the call only;
/// `user` is the pointer given to [`rdem_set_log_callback`]. It may be
/// called from any of the DEM's threads, one call at a time.
pub type RdemLogCallback = Option<unsafe extern "C" fn(level: i32, message: *const c_char, user: *mut c_void)>;

/// The fluid mesh in OpenFOAM's polyMesh layout. Labels are 32-bit as in
/// Debian's OpenFOAM (WM_LABEL_SIZE=32).
#[repr(C)]
pub struct RdemMesh {
    /// Point coordinates, 3 per point [m].
    pub points: *const f64,
    /// Number of points.
    pub n_points: usize,
    /// Offsets into `face_points`, n_faces + 1 entries.
    pub face_offsets: *const i32,
    /// Point labels of all faces, concatenated.
    pub face_points: *const i32,
    /// Number of faces (internal and boundary).
    pub n_faces: usize,
    /// Owner cell of each face (n_faces entries).
    pub owner: *const i32,
    /// Neighbour cell of each internal face (n_internal_faces entries).
    pub neighbour: *const i32,
    /// Number of internal faces.
    pub n_internal_faces: usize,
    /// Cell centres, 3 per cell [m].
    pub cell_centres: *const f64,
    /// Cell volumes [m^3].
    pub cell_volumes: *const f64,
    /// Number of cells.
    pub n_cells: usize,
}

/// One boundary patch.
#[repr(C)]
pub struct RdemPatch {
    /// Patch name (NUL-terminated).
    pub name: *const c_char,
    /// OpenFOAM patch type, e.g. "wall", "patch", "empty" (NUL-terminated).
    pub patch_type: *const c_char,
    /// First face.
    pub start: usize,
    /// Number of faces.
    pub size: usize,
}

/// Cell-centred fluid fields of one CFD step.
#[repr(C)]
pub struct RdemFluid {
    /// Fluid velocity U, 3 per cell [m/s].
    pub u: *const f64,
    /// grad(p) of the kinematic pressure without its hydrostatic part, 3 per cell [m/s^2].
    pub grad_p: *const f64,
    /// curl(U), 3 per cell [1/s]; may be null when lift is off.
    pub curl_u: *const f64,
    /// Number of cells.
    pub n_cells: usize,
    /// Fluid density [kg/m^3].
    pub rho: f64,
    /// Kinematic viscosity [m^2/s].
    pub nu: f64,
}

/// Coupling fields filled by [`rdem_world_exchange`] (arrays owned by the caller).
#[repr(C)]
pub struct RdemExchange {
    /// Void fraction, 1 per cell [-].
    pub voidfraction: *mut f64,
    /// Implicit momentum coefficient Ksl, 1 per cell [kg/(m^3 s)].
    pub ksl: *mut f64,
    /// Particle velocity average Us, 3 per cell [m/s].
    pub us: *mut f64,
    /// Explicit force on the particles per volume, 3 per cell [N/m^3]; the
    /// fluid receives minus this.
    pub f_explicit: *mut f64,
    /// Number of cells.
    pub n_cells: usize,
}

/// Figures of the last step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct RdemStats {
    /// DEM time [s].
    pub time: f64,
    /// Particles in the domain.
    pub n_particles: u64,
    /// Particles injected so far.
    pub n_injected: u64,
    /// Particles removed through outlets so far.
    pub n_removed: u64,
    /// Particles lost through walls so far (should be 0).
    pub n_lost: u64,
    /// Active contacts.
    pub n_contacts: u64,
    /// DEM sub-steps in the last CFD step.
    pub n_substeps: u64,
    /// DEM step limit [s].
    pub dem_dt: f64,
    /// Kinetic energy of the particles [J].
    pub kinetic_energy: f64,
    /// Largest overlap divided by the radius in the last step [-].
    pub max_overlap_ratio: f64,
    /// Total particle volume [m^3].
    pub particle_volume: f64,
    /// Particle volume found in the void-fraction field [m^3].
    pub field_volume: f64,
    /// Volume not placed because of the alphaMin bound [m^3].
    pub clipped_volume: f64,
    /// Wall time so far in neighbour-list builds [s].
    pub time_neighbour_list: f64,
    /// Wall time so far in contact, fluid and body forces [s].
    pub time_forces: f64,
    /// Wall time so far in the integration [s].
    pub time_integrate: f64,
    /// Wall time so far finding cells [s].
    pub time_locate: f64,
    /// Wall time so far in the void fraction and exchange sums [s].
    pub time_coupling: f64,
    /// Wall time so far in insertion [s].
    pub time_insertion: f64,
    /// Neighbour-list builds so far.
    pub n_builds: u64,
}

/// What the solver measured on the fluid at the end of a CFD step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct RdemFlowSample {
    /// Simulated time [s].
    pub time: f64,
    /// Mean flow velocity: fluid flow rate / area of the monitor patch [m/s].
    pub mean_velocity: f64,
    /// Fluid volumetric flow rate [m^3/s].
    pub flow_rate: f64,
    /// Area-averaged pressure drop between the monitor's two patches [Pa].
    pub pressure_drop: f64,
}

/// What the plug monitor concluded from a sample.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct RdemMonitorReport {
    /// 1 when constant/demProperties has a `monitor` dictionary.
    pub enabled: i32,
    /// 1 once the pipe is blocked.
    pub blocked: i32,
    /// 1 at the sample where blockage was first detected.
    pub newly_blocked: i32,
    /// 1 when the run should end now (blocked and `stopWhenBlocked`).
    pub stop: i32,
    /// Blockage time from the start of injection [s] (negative: not blocked).
    pub blockage_time: f64,
    /// Mean velocity before injection [m/s] (0 until known).
    pub reference_velocity: f64,
    /// Mean velocity averaged over the monitor's window [m/s].
    pub smoothed_velocity: f64,
    /// Start of injection [s] (infinite without injection).
    pub injection_start: f64,
    /// Particles deposited (slow and touching a wall or a particle).
    pub deposited: u64,
    /// Wall-clock seconds between progress reports (from the settings).
    pub progress_interval: f64,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(msg: &str) {
    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

fn status_of(e: &DemError) -> RdemStatus {
    match e {
        DemError::Input(_) => RdemStatus::RdemInvalidInput,
        DemError::Physics(_) => RdemStatus::RdemPhysicsError,
        DemError::Io(_) => RdemStatus::RdemIoError,
        DemError::State(_) => RdemStatus::RdemStateError,
        DemError::NullPointer(_) => RdemStatus::RdemNullPointer,
    }
}

/// Run `f`, turning errors and panics into a status and a message.
fn guard(f: impl FnOnce() -> Result<(), DemError>) -> RdemStatus {
    // The host's floating-point traps (OpenFOAM's FOAM_SIGFPE) off while
    // the library computes and formats its messages (fp_env.rs).
    let _fp = crate::fp_env::Masked::new();
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => {
            set_error("");
            RdemStatus::RdemOk
        }
        Ok(Err(e)) => {
            set_error(e.message());
            status_of(&e)
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_error(&format!("internal error in rust-dem (please report): {what}"));
            RdemStatus::RdemInternalError
        }
    }
}

fn null(what: &str) -> DemError {
    DemError::NullPointer(format!("null pointer passed for {what}"))
}

/// # Safety
/// `p` must be null or a NUL-terminated string.
unsafe fn str_arg<'a>(p: *const c_char, what: &str) -> Result<&'a str, DemError> {
    if p.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_str().map_err(|_| DemError::Input(format!("{what} is not valid UTF-8")))
}

/// # Safety
/// `p` must be null or point to `n` readable values.
unsafe fn slice_arg<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], DemError> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null, and the caller guarantees n readable elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// `p` must be null or point to `n` writable values not aliased elsewhere.
unsafe fn slice_mut_arg<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], DemError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null, writable and unaliased by the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn labels(v: &[i32], what: &str) -> Result<Vec<usize>, DemError> {
    v.iter()
        .map(|&l| usize::try_from(l).map_err(|_| DemError::Input(format!("negative label {l} in {what}"))))
        .collect()
}

fn vectors(v: &[f64]) -> Vec<Vec3> {
    v.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect()
}

/// The ABI version of the loaded library ([`RDEM_ABI_VERSION`]).
#[unsafe(no_mangle)]
pub extern "C" fn rdem_abi_version() -> u32 {
    RDEM_ABI_VERSION
}

/// The message of the last failed call on this thread ("" after a success).
/// The pointer stays valid until the next call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn rdem_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Create a world for the OpenFOAM case in `case_dir`: reads
/// `constant/demProperties` and `constant/g` through OpenFOAM's reader (the
/// `demDictToJson` utility that ./Allwmake builds; an error names it when it
/// is missing). On success `*out` holds the handle, to be released with
/// [`rdem_world_destroy`].
///
/// # Safety
/// `case_dir` must be a NUL-terminated string and `out` a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_create(case_dir: *const c_char, out: *mut *mut RdemWorld) -> RdemStatus {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        // SAFETY: checked non-null; the caller passes a valid pointer.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: the caller passes a NUL-terminated string or null.
        let dir = unsafe { str_arg(case_dir, "case_dir") }?;
        let world = World::from_case(Path::new(dir))?;
        let handle = Box::new(RdemWorld { run: CoupledRun::new(world) });
        // SAFETY: checked non-null above.
        unsafe { *out = Box::into_raw(handle) };
        Ok(())
    })
}

/// Create a world for the OpenFOAM case in `case_dir` from settings the
/// caller has read: `settings_json` is `constant/demProperties` as
/// OpenFOAM's reader expanded it, in the JSON of the converter
/// `openfoam-solver/dictToJson` (each entry with its file and line, for the
/// messages), and `gravity` the 3 components of `constant/g` [m/s^2]. On
/// success `*out` holds the handle, to be released with
/// [`rdem_world_destroy`].
///
/// # Safety
/// `case_dir` and `settings_json` must be NUL-terminated strings, `gravity`
/// must point to 3 doubles and `out` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_create_from_settings(
    case_dir: *const c_char,
    settings_json: *const c_char,
    gravity: *const f64,
    out: *mut *mut RdemWorld,
) -> RdemStatus {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        // SAFETY: checked non-null; the caller passes a valid pointer.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: the caller passes NUL-terminated strings or null.
        let dir = unsafe { str_arg(case_dir, "case_dir") }?;
        // SAFETY: as above.
        let json = unsafe { str_arg(settings_json, "settings_json") }?;
        // SAFETY: null or 3 readable doubles by the caller's contract.
        let g = unsafe { slice_arg(gravity, 3, "gravity") }?;
        let settings = crate::config::Settings::from_json(json)?;
        let world = World::new(settings, Vec3::new(g[0], g[1], g[2]), Path::new(dir))?;
        let handle = Box::new(RdemWorld { run: CoupledRun::new(world) });
        // SAFETY: checked non-null above.
        unsafe { *out = Box::into_raw(handle) };
        Ok(())
    })
}

/// Release a world (null is ignored); the plug monitor, if any, writes its
/// summary first.
///
/// # Safety
/// `world` must come from [`rdem_world_create`] and not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_destroy(world: *mut RdemWorld) {
    if !world.is_null() {
        let _fp = crate::fp_env::Masked::new();
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: created by Box::into_raw in rdem_world_create, released once.
            let w = unsafe { Box::from_raw(world) };
            // The summary of the plug monitor as the run ends.
            if let Err(e) = w.run.write_summary() {
                messages::warning(&e.to_string());
            }
            drop(w)
        }));
    }
}

/// # Safety
/// `w` must be null or a live handle.
unsafe fn world_mut<'a>(w: *mut RdemWorld) -> Result<&'a mut RdemWorld, DemError> {
    // SAFETY: the caller passes a live handle or null.
    unsafe { w.as_mut() }.ok_or_else(|| null("world"))
}

/// Hand over the fluid mesh and its boundary patches. The DEM builds its cell
/// locator and its wall triangles (from the wall patches) from them.
///
/// # Safety
/// Every pointer in `mesh` must hold the counts it states; `patches` must hold
/// `n_patches` entries.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_set_mesh(
    world: *mut RdemWorld,
    mesh: *const RdemMesh,
    patches: *const RdemPatch,
    n_patches: usize,
) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        // SAFETY: contract of this function.
        let m = unsafe { mesh.as_ref() }.ok_or_else(|| null("mesh"))?;
        // SAFETY: counts from the caller's struct, as documented.
        let (points, offsets, owner, neighbour, centres, volumes) = unsafe {
            (
                slice_arg(m.points, 3 * m.n_points, "mesh.points")?,
                slice_arg(m.face_offsets, m.n_faces + 1, "mesh.face_offsets")?,
                slice_arg(m.owner, m.n_faces, "mesh.owner")?,
                slice_arg(m.neighbour, m.n_internal_faces, "mesh.neighbour")?,
                slice_arg(m.cell_centres, 3 * m.n_cells, "mesh.cell_centres")?,
                slice_arg(m.cell_volumes, m.n_cells, "mesh.cell_volumes")?,
            )
        };
        for (what, v) in [("mesh.points", points), ("mesh.cell_centres", centres), ("mesh.cell_volumes", volumes)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(DemError::Input(format!("{what}[{k}] is {}: the mesh must be finite", v[k])));
            }
        }
        if let Some(k) = volumes.iter().position(|&x| x <= 0.0) {
            return Err(DemError::Input(format!("mesh.cell_volumes[{k}] is {}: cell volumes must be positive", volumes[k])));
        }
        let offsets = labels(offsets, "mesh.face_offsets")?;
        let n_fp = offsets.last().copied().unwrap_or(0);
        // SAFETY: the offsets state how many face points there are.
        let face_points = labels(unsafe { slice_arg(m.face_points, n_fp, "mesh.face_points")? }, "mesh.face_points")?;
        // SAFETY: contract of this function.
        let ps = unsafe { slice_arg(patches, n_patches, "patches")? };
        let mut list = Vec::with_capacity(ps.len());
        for p in ps {
            list.push(Patch {
                // SAFETY: NUL-terminated strings by contract.
                name: unsafe { str_arg(p.name, "patch name") }?.to_string(),
                // SAFETY: as above.
                kind: unsafe { str_arg(p.patch_type, "patch type") }?.to_string(),
                start: p.start,
                size: p.size,
            });
        }
        let mesh = FoamMesh::new(
            vectors(points),
            offsets,
            face_points,
            labels(owner, "mesh.owner")?,
            labels(neighbour, "mesh.neighbour")?,
            list,
            vectors(centres),
            volumes.to_vec(),
        )?;
        w.run.world.set_mesh(mesh)
    })
}

/// 1 when the settings need curl(U) (lift on), else 0 (also for null).
///
/// # Safety
/// `world` must be null or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_needs_curl(world: *const RdemWorld) -> i32 {
    // SAFETY: the caller passes a live handle or null.
    match unsafe { world.as_ref() } {
        Some(w) => w.run.world.needs_curl() as i32,
        None => 0,
    }
}

/// Set the DEM time (start of the run or after a restart) [s].
///
/// # Safety
/// `world` must be a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_set_time(world: *mut RdemWorld, time: f64) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        w.run.set_time(time)
    })
}

/// Advance the particles by one CFD step `dt` [s] in the given fluid, in
/// sub-steps no longer than the DEM step. Appends a line to the time series.
///
/// # Safety
/// `fluid` must point to a valid struct whose arrays hold `n_cells` vectors.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_evolve(world: *mut RdemWorld, fluid: *const RdemFluid, dt: f64) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        // SAFETY: as above.
        let f = unsafe { fluid.as_ref() }.ok_or_else(|| null("fluid"))?;
        let n = 3 * f.n_cells;
        // SAFETY: the arrays hold n_cells vectors by contract; curl may be null.
        let (u, gp, curl) = unsafe {
            (
                slice_arg(f.u, n, "fluid.u")?,
                slice_arg(f.grad_p, n, "fluid.grad_p")?,
                if f.curl_u.is_null() { None } else { Some(slice_arg(f.curl_u, n, "fluid.curl_u")?) },
            )
        };
        w.run.step(u, gp, curl, f.rho, f.nu, dt)
    })
}

/// Hand the plug monitor the fluid figures of the step just finished; it
/// appends a line to `postProcessing/plugMonitor/<start>/plugMonitor.dat`
/// and fills `out`. Without a `monitor` dictionary `out.enabled` is 0 and
/// nothing is written.
///
/// # Safety
/// `sample` and `out` must be valid pointers.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_monitor(
    world: *mut RdemWorld,
    sample: *const RdemFlowSample,
    out: *mut RdemMonitorReport,
) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        // SAFETY: as above.
        let s = unsafe { sample.as_ref() }.ok_or_else(|| null("sample"))?;
        // SAFETY: as above.
        let o = unsafe { out.as_mut() }.ok_or_else(|| null("out"))?;
        *o = RdemMonitorReport::default();
        let sample = FlowSample { time: s.time, mean_velocity: s.mean_velocity, flow_rate: s.flow_rate, pressure_drop: s.pressure_drop };
        if let Some(r) = w.run.monitor(sample)? {
            *o = RdemMonitorReport {
                enabled: 1,
                blocked: r.blocked as i32,
                newly_blocked: r.newly_blocked as i32,
                stop: r.stop as i32,
                blockage_time: r.state.blockage_time,
                reference_velocity: r.state.reference_velocity,
                smoothed_velocity: r.state.smoothed_velocity,
                injection_start: r.state.injection_start,
                deposited: r.deposited as u64,
                progress_interval: r.progress_interval,
            };
        }
        Ok(())
    })
}

/// Fill the coupling fields of the last step.
///
/// # Safety
/// The arrays in `out` must hold `n_cells` scalars or vectors as documented.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_exchange(world: *const RdemWorld, out: *const RdemExchange) -> RdemStatus {
    guard(|| {
        // SAFETY: the caller passes a live handle.
        let w = unsafe { world.as_ref() }.ok_or_else(|| null("world"))?;
        // SAFETY: as above.
        let o = unsafe { out.as_ref() }.ok_or_else(|| null("out"))?;
        let n = o.n_cells;
        // SAFETY: caller-owned arrays of the documented sizes, not aliased.
        let ex = unsafe {
            Exchange {
                voidfraction: slice_mut_arg(o.voidfraction, n, "out.voidfraction")?,
                ksl: slice_mut_arg(o.ksl, n, "out.ksl")?,
                us: slice_mut_arg(o.us, 3 * n, "out.us")?,
                f_explicit: slice_mut_arg(o.f_explicit, 3 * n, "out.f_explicit")?,
            }
        };
        w.run.world.exchange(ex)
    })
}

/// Write the restart state and the particles into `dir` (the solver passes
/// `<case>/<time>/dem` at OpenFOAM's write times).
///
/// # Safety
/// `dir` must be a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_write(world: *const RdemWorld, dir: *const c_char) -> RdemStatus {
    guard(|| {
        // SAFETY: the caller passes a live handle.
        let w = unsafe { world.as_ref() }.ok_or_else(|| null("world"))?;
        // SAFETY: NUL-terminated by contract.
        let d = unsafe { str_arg(dir, "dir") }?;
        if d.trim().is_empty() {
            return Err(DemError::Input("rdem_world_write: the folder to write into is empty (it would be the current folder)".into()));
        }
        w.run.write(Path::new(d))
    })
}

/// A decomposed run's split of the mesh (`decomposePar`): for each of the
/// `n_cells` cells of the mesh given to [`rdem_world_set_mesh`], its
/// processor in `[0, n_procs)` and its cell label there. The cloud is then
/// also written per processor (`<case>/processorN/<time>/lagrangian`).
/// Call after [`rdem_world_set_mesh`].
///
/// # Safety
/// `processor` and `local_cell` must point to `n_cells` values each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_set_decomposition(
    world: *mut RdemWorld,
    n_procs: usize,
    processor: *const i32,
    local_cell: *const i32,
    n_cells: usize,
) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        let mesh_cells = w.run.world.mesh().map(|m| m.n_cells()).ok_or_else(|| {
            DemError::State("rdem_world_set_decomposition called before rdem_world_set_mesh".into())
        })?;
        if n_cells != mesh_cells {
            return Err(DemError::Input(format!("the decomposition has {n_cells} cells, the mesh {mesh_cells}")));
        }
        if n_procs == 0 {
            return Err(DemError::Input("the decomposition has no processor".into()));
        }
        // SAFETY: counts from the caller, as documented.
        let (proc, local) = unsafe {
            (slice_arg(processor, n_cells, "processor")?, slice_arg(local_cell, n_cells, "local_cell")?)
        };
        if let Some(c) = proc.iter().position(|&p| p < 0 || p as usize >= n_procs) {
            return Err(DemError::Input(format!("cell {c}: processor {} is not in [0, {n_procs})", proc[c])));
        }
        if let Some(c) = local.iter().position(|&l| l < 0) {
            return Err(DemError::Input(format!("cell {c}: its processor's cell label {} is negative", local[c])));
        }
        w.run.world.decomposition = Some(crate::io::cloud::Decomposition {
            processor: proc.iter().map(|&p| p as u32).collect(),
            local_cell: local.iter().map(|&l| l as u32).collect(),
            n_procs,
        });
        Ok(())
    })
}

/// Read the state written by [`rdem_world_write`] from `dir` (restart).
/// Call after [`rdem_world_set_mesh`].
///
/// # Safety
/// `dir` must be a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_read(world: *mut RdemWorld, dir: *const c_char) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        // SAFETY: NUL-terminated by contract.
        let d = unsafe { str_arg(dir, "dir") }?;
        io::read_state(&mut w.run.world, Path::new(d))
    })
}

/// Decompose the DEM with the mesh over the ranks of the host's MPI
/// (MPI_COMM_WORLD, which OpenFOAM's Pstream uses): `processor[c]` is the
/// processor of cell c of the world's (undecomposed) mesh, `n_procs` the
/// number of ranks. Each rank then owns the particles in its cells and
/// every call that steps, counts, reads or writes the scene must be made on
/// every rank (docs/parallel.md). Call after [`rdem_world_set_mesh`] and
/// before [`rdem_world_read`].
///
/// # Safety
/// `processor` must point to `n_cells` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_decompose(world: *mut RdemWorld, n_procs: usize, processor: *const i32, n_cells: usize) -> RdemStatus {
    guard(|| {
        // SAFETY: contract of this function.
        let w = unsafe { world_mut(world) }?;
        // SAFETY: count from the caller, as documented.
        let proc = unsafe { slice_arg(processor, n_cells, "processor") }?;
        if let Some(c) = proc.iter().position(|&p| p < 0 || p as usize >= n_procs) {
            return Err(DemError::Input(format!("cell {c}: processor {} is not in [0, {n_procs})", proc[c])));
        }
        let comm = crate::parallel::Comm::host_world()?;
        if comm.size() != n_procs {
            return Err(DemError::Input(format!("the decomposition has {n_procs} processors, the MPI run {} ranks", comm.size())));
        }
        w.run.world.decompose_cells(comm, proc.iter().map(|&p| p as u32).collect())
    })
}

/// Figures of the last step (of the whole scene in a decomposed DEM, on
/// every rank, which must all call it).
///
/// # Safety
/// `out` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_world_stats(world: *const RdemWorld, out: *mut RdemStats) -> RdemStatus {
    guard(|| {
        // SAFETY: the caller passes a live handle.
        let w = unsafe { world.as_ref() }.ok_or_else(|| null("world"))?;
        // SAFETY: as above.
        let o = unsafe { out.as_mut() }.ok_or_else(|| null("out"))?;
        let wd = &w.run.world;
        let s = wd.figures();
        *o = RdemStats {
            time: wd.time,
            n_particles: s.particles,
            n_injected: s.injected,
            n_removed: s.removed,
            n_lost: s.lost,
            n_contacts: s.contacts,
            n_substeps: s.substeps as u64,
            dem_dt: wd.dem_dt,
            kinetic_energy: s.kinetic_energy,
            max_overlap_ratio: s.max_overlap_ratio,
            particle_volume: s.volume.particles,
            field_volume: s.volume.field,
            clipped_volume: s.volume.clipped,
            time_neighbour_list: wd.timers.neighbour_list,
            time_forces: wd.timers.forces,
            time_integrate: wd.timers.integrate,
            time_locate: wd.timers.locate,
            time_coupling: wd.timers.coupling,
            time_insertion: wd.timers.insertion,
            n_builds: wd.contacts.builds,
        };
        Ok(())
    })
}

/// Send the library's messages (warnings and notes, see
/// `diagnostics::messages`) to `callback` with `user`, for every world of the
/// process; a null callback sends them to standard error again (the
/// default). The solver passes one that prints with OpenFOAM's `Info` and
/// `Warning`.
///
/// # Safety
/// `callback` must be safe to call with `user` from any thread until it is
/// replaced or the library unloaded.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rdem_set_log_callback(callback: RdemLogCallback, user: *mut c_void) -> RdemStatus {
    /// The host's pointer, passed back untouched.
    struct User(*mut c_void);
    // SAFETY: the pointer is only handed back to the host's callback, whose
    // contract says it may be called from any thread.
    unsafe impl Send for User {}
    // SAFETY: as above; the library never dereferences it.
    unsafe impl Sync for User {}
    guard(|| {
        match callback {
            None => messages::set_sink(None),
            Some(cb) => {
                let user = User(user);
                messages::set_sink(Some(Box::new(move |level: Level, msg: &str| {
                    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
                    let u = &user;
                    // SAFETY: contract of rdem_set_log_callback; the string
                    // lives until the call returns.
                    unsafe { cb(level as i32, c.as_ptr(), u.0) };
                })));
            }
        }
        Ok(())
    })
}
