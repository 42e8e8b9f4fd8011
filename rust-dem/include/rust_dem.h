/* rust_dem.h: C ABI of the rust-dem DEM library.
 *
 * Generated from rust-dem/src/ffi.rs by cbindgen (rust-dem/cbindgen.toml);
 * do not edit by hand: the test header_agreement checks it.
 *
 * Every fallible call returns an RdemStatus; on failure rdem_last_error()
 * gives the message on the calling thread. Arrays are flat double arrays,
 * 3 values per vector, in cell order. SI units. */

#ifndef RUST_DEM_H
#define RUST_DEM_H



#include <stddef.h>
#include <stdint.h>

// Version of this ABI; a caller built against another header refuses to run.
#define RDEM_ABI_VERSION 6

// Status of a call.
typedef enum RdemStatus {
  // Success.
  RdemOk = 0,
  // A required pointer was null.
  RdemNullPointer = 1,
  // Bad settings or input data; the message names the file and keyword.
  RdemInvalidInput = 2,
  // The simulation failed (non-finite values, unstable step, ...).
  RdemPhysicsError = 3,
  // Reading or writing a file failed.
  RdemIoError = 4,
  // Call made in the wrong order.
  RdemStateError = 5,
  // A bug in the library (a caught panic); the message says where.
  RdemInternalError = 6,
} RdemStatus;

// Opaque DEM world (a world in a coupled run, [`CoupledRun`]).
typedef struct RdemWorld RdemWorld;

// The fluid mesh in OpenFOAM's polyMesh layout. Labels are 32-bit as in
// Debian's OpenFOAM (WM_LABEL_SIZE=32).
typedef struct RdemMesh {
  // Point coordinates, 3 per point [m].
  const double *points;
  // Number of points.
  size_t n_points;
  // Offsets into `face_points`, n_faces + 1 entries.
  const int32_t *face_offsets;
  // Point labels of all faces, concatenated.
  const int32_t *face_points;
  // Number of faces (internal and boundary).
  size_t n_faces;
  // Owner cell of each face (n_faces entries).
  const int32_t *owner;
  // Neighbour cell of each internal face (n_internal_faces entries).
  const int32_t *neighbour;
  // Number of internal faces.
  size_t n_internal_faces;
  // Cell centres, 3 per cell [m].
  const double *cell_centres;
  // Cell volumes [m^3].
  const double *cell_volumes;
  // Number of cells.
  size_t n_cells;
} RdemMesh;

// One boundary patch.
typedef struct RdemPatch {
  // Patch name (NUL-terminated).
  const char *name;
  // OpenFOAM patch type, e.g. "wall", "patch", "empty" (NUL-terminated).
  const char *patch_type;
  // First face.
  size_t start;
  // Number of faces.
  size_t size;
} RdemPatch;

// Cell-centred fluid fields of one CFD step.
typedef struct RdemFluid {
  // Fluid velocity U, 3 per cell [m/s].
  const double *u;
  // grad(p) of the kinematic pressure without its hydrostatic part, 3 per cell [m/s^2].
  const double *grad_p;
  // curl(U), 3 per cell [1/s]; may be null when lift is off.
  const double *curl_u;
  // Number of cells.
  size_t n_cells;
  // Fluid density [kg/m^3].
  double rho;
  // Kinematic viscosity [m^2/s].
  double nu;
} RdemFluid;

// What the solver measured on the fluid at the end of a CFD step.
typedef struct RdemFlowSample {
  // Simulated time [s].
  double time;
  // Mean flow velocity: fluid flow rate / area of the monitor patch [m/s].
  double mean_velocity;
  // Fluid volumetric flow rate [m^3/s].
  double flow_rate;
  // Area-averaged pressure drop between the monitor's two patches [Pa].
  double pressure_drop;
} RdemFlowSample;

// What the plug monitor concluded from a sample.
typedef struct RdemMonitorReport {
  // 1 when constant/demProperties has a `monitor` dictionary.
  int32_t enabled;
  // 1 once the pipe is blocked.
  int32_t blocked;
  // 1 at the sample where blockage was first detected.
  int32_t newly_blocked;
  // 1 when the run should end now (blocked and `stopWhenBlocked`).
  int32_t stop;
  // Blockage time from the start of injection [s] (negative: not blocked).
  double blockage_time;
  // Mean velocity before injection [m/s] (0 until known).
  double reference_velocity;
  // Mean velocity averaged over the monitor's window [m/s].
  double smoothed_velocity;
  // Start of injection [s] (infinite without injection).
  double injection_start;
  // Particles deposited (slow and touching a wall or a particle).
  uint64_t deposited;
  // Wall-clock seconds between progress reports (from the settings).
  double progress_interval;
} RdemMonitorReport;

// Coupling fields filled by [`rdem_world_exchange`] (arrays owned by the caller).
typedef struct RdemExchange {
  // Void fraction, 1 per cell [-].
  double *voidfraction;
  // Implicit momentum coefficient Ksl, 1 per cell [kg/(m^3 s)].
  double *ksl;
  // Particle velocity average Us, 3 per cell [m/s].
  double *us;
  // Explicit force on the particles per volume, 3 per cell [N/m^3]; the
  // fluid receives minus this.
  double *f_explicit;
  // Number of cells.
  size_t n_cells;
} RdemExchange;

// Figures of the last step.
typedef struct RdemStats {
  // DEM time [s].
  double time;
  // Particles in the domain.
  uint64_t n_particles;
  // Particles injected so far.
  uint64_t n_injected;
  // Particles removed through outlets so far.
  uint64_t n_removed;
  // Particles lost through walls so far (should be 0).
  uint64_t n_lost;
  // Active contacts.
  uint64_t n_contacts;
  // DEM sub-steps in the last CFD step.
  uint64_t n_substeps;
  // DEM step limit [s].
  double dem_dt;
  // Kinetic energy of the particles [J].
  double kinetic_energy;
  // Largest overlap divided by the radius in the last step [-].
  double max_overlap_ratio;
  // Total particle volume [m^3].
  double particle_volume;
  // Particle volume found in the void-fraction field [m^3].
  double field_volume;
  // Volume not placed because of the alphaMin bound [m^3].
  double clipped_volume;
  // Wall time so far in neighbour-list builds [s].
  double time_neighbour_list;
  // Wall time so far in contact, fluid and body forces [s].
  double time_forces;
  // Wall time so far in the integration [s].
  double time_integrate;
  // Wall time so far finding cells [s].
  double time_locate;
  // Wall time so far in the void fraction and exchange sums [s].
  double time_coupling;
  // Wall time so far in insertion [s].
  double time_insertion;
  // Neighbour-list builds so far.
  uint64_t n_builds;
} RdemStats;

// Receiver of the library's messages: `level` 0 for a note, 1 for a
// warning; `message` is NUL-terminated UTF-8, valid during the call only;
// `user` is the pointer given to [`rdem_set_log_callback`]. It may be
// called from any of the DEM's threads, one call at a time.
typedef void (*RdemLogCallback)(int32_t level, const char *message, void *user);

#ifdef __cplusplus
extern "C" {
#endif // __cplusplus

// The ABI version of the loaded library ([`RDEM_ABI_VERSION`]).
uint32_t rdem_abi_version(void);

// The message of the last failed call on this thread ("" after a success).
// The pointer stays valid until the next call on this thread.
const char *rdem_last_error(void);

// Create a world for the OpenFOAM case in `case_dir`: reads
// `constant/demProperties` and `constant/g` through OpenFOAM's reader (the
// `demDictToJson` utility that ./Allwmake builds; an error names it when it
// is missing). On success `*out` holds the handle, to be released with
// [`rdem_world_destroy`].
//
// # Safety
// `case_dir` must be a NUL-terminated string and `out` a valid pointer.
enum RdemStatus rdem_world_create(const char *case_dir, struct RdemWorld **out);

// Create a world for the OpenFOAM case in `case_dir` from settings the
// caller has read: `settings_json` is `constant/demProperties` as
// OpenFOAM's reader expanded it, in the JSON of the converter
// `openfoam-solver/dictToJson` (each entry with its file and line, for the
// messages), and `gravity` the 3 components of `constant/g` [m/s^2]. On
// success `*out` holds the handle, to be released with
// [`rdem_world_destroy`].
//
// # Safety
// `case_dir` and `settings_json` must be NUL-terminated strings, `gravity`
// must point to 3 doubles and `out` must be a valid pointer.
enum RdemStatus rdem_world_create_from_settings(const char *case_dir,
                                                const char *settings_json,
                                                const double *gravity,
                                                struct RdemWorld **out);

// Release a world (null is ignored); the plug monitor, if any, writes its
// summary first.
//
// # Safety
// `world` must come from [`rdem_world_create`] and not be used afterwards.
void rdem_world_destroy(struct RdemWorld *world);

// Hand over the fluid mesh and its boundary patches. The DEM builds its cell
// locator and its wall triangles (from the wall patches) from them.
//
// # Safety
// Every pointer in `mesh` must hold the counts it states; `patches` must hold
// `n_patches` entries.
enum RdemStatus rdem_world_set_mesh(struct RdemWorld *world,
                                    const struct RdemMesh *mesh,
                                    const struct RdemPatch *patches,
                                    size_t n_patches);

// 1 when the settings need curl(U) (lift on), else 0 (also for null).
//
// # Safety
// `world` must be null or a live handle.
int32_t rdem_world_needs_curl(const struct RdemWorld *world);

// Set the DEM time (start of the run or after a restart) [s].
//
// # Safety
// `world` must be a live handle.
enum RdemStatus rdem_world_set_time(struct RdemWorld *world, double time);

// Advance the particles by one CFD step `dt` [s] in the given fluid, in
// sub-steps no longer than the DEM step. Appends a line to the time series.
//
// # Safety
// `fluid` must point to a valid struct whose arrays hold `n_cells` vectors.
enum RdemStatus rdem_world_evolve(struct RdemWorld *world,
                                  const struct RdemFluid *fluid,
                                  double dt);

// Hand the plug monitor the fluid figures of the step just finished; it
// appends a line to `postProcessing/plugMonitor/<start>/plugMonitor.dat`
// and fills `out`. Without a `monitor` dictionary `out.enabled` is 0 and
// nothing is written.
//
// # Safety
// `sample` and `out` must be valid pointers.
enum RdemStatus rdem_world_monitor(struct RdemWorld *world,
                                   const struct RdemFlowSample *sample,
                                   struct RdemMonitorReport *out);

// Fill the coupling fields of the last step.
//
// # Safety
// The arrays in `out` must hold `n_cells` scalars or vectors as documented.
enum RdemStatus rdem_world_exchange(const struct RdemWorld *world, const struct RdemExchange *out);

// Write the restart state and the particles into `dir` (the solver passes
// `<case>/<time>/dem` at OpenFOAM's write times).
//
// # Safety
// `dir` must be a NUL-terminated string.
enum RdemStatus rdem_world_write(const struct RdemWorld *world, const char *dir);

// A decomposed run's split of the mesh (`decomposePar`): for each of the
// `n_cells` cells of the mesh given to [`rdem_world_set_mesh`], its
// processor in `[0, n_procs)` and its cell label there. The cloud is then
// also written per processor (`<case>/processorN/<time>/lagrangian`).
// Call after [`rdem_world_set_mesh`].
//
// # Safety
// `processor` and `local_cell` must point to `n_cells` values each.
enum RdemStatus rdem_world_set_decomposition(struct RdemWorld *world,
                                             size_t n_procs,
                                             const int32_t *processor,
                                             const int32_t *local_cell,
                                             size_t n_cells);

// Read the state written by [`rdem_world_write`] from `dir` (restart).
// Call after [`rdem_world_set_mesh`].
//
// # Safety
// `dir` must be a NUL-terminated string.
enum RdemStatus rdem_world_read(struct RdemWorld *world, const char *dir);

// Decompose the DEM with the mesh over the ranks of the host's MPI
// (MPI_COMM_WORLD, which OpenFOAM's Pstream uses): `processor[c]` is the
// processor of cell c of the world's (undecomposed) mesh, `n_procs` the
// number of ranks. Each rank then owns the particles in its cells and
// every call that steps, counts, reads or writes the scene must be made on
// every rank (docs/parallel.md). Call after [`rdem_world_set_mesh`] and
// before [`rdem_world_read`].
//
// # Safety
// `processor` must point to `n_cells` values.
enum RdemStatus rdem_world_decompose(struct RdemWorld *world,
                                     size_t n_procs,
                                     const int32_t *processor,
                                     size_t n_cells);

// Figures of the last step (of the whole scene in a decomposed DEM, on
// every rank, which must all call it).
//
// # Safety
// `out` must be a valid pointer.
enum RdemStatus rdem_world_stats(const struct RdemWorld *world, struct RdemStats *out);

// Send the library's messages (warnings and notes, see
// `diagnostics::messages`) to `callback` with `user`, for every world of the
// process; a null callback sends them to standard error again (the
// default). The solver passes one that prints with OpenFOAM's `Info` and
// `Warning`.
//
// # Safety
// `callback` must be safe to call with `user` from any thread until it is
// replaced or the library unloaded.
enum RdemStatus rdem_set_log_callback(RdemLogCallback callback, void *user);

#ifdef __cplusplus
}  // extern "C"
#endif  // __cplusplus

#endif  /* RUST_DEM_H */
