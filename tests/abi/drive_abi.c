/* drive_abi.c: drives rust-dem through its C ABI (rust-dem/include/rust_dem.h)
 * the way demPimpleFoam does, on a tiny case generated here, and checks the
 * contract of each call.
 *
 * Usage: drive_abi [scratch-dir]
 * The case goes into a new directory under scratch-dir (default $TMPDIR or
 * /tmp), removed on success and kept on failure. Prints "ok: ..." for each
 * passed check; on the first failed one prints "FAIL: ..." and exits 1.
 * It runs with floating-point traps on, as OpenFOAM does (FOAM_SIGFPE): the
 * library must give its own messages, never a SIGFPE. */

#define _GNU_SOURCE /* mkdtemp, nftw, feenableexcept */

#include <fenv.h>
#include <float.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "rust_dem.h"

/* ------------------------------------------------------------ reporting -- */

static char g_scratch[4096]; /* kept on failure for inspection */
static int g_note_scratch;   /* print its path on failure (no caller-owned base) */

static void check(int cond, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    printf(cond ? "ok: " : "FAIL: ");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    if (!cond) {
        if (g_note_scratch) printf("(scratch directory kept: %s)\n", g_scratch);
        exit(1);
    }
}

static const char *status_name(RdemStatus s) {
    switch (s) {
    case RdemOk: return "RdemOk";
    case RdemNullPointer: return "RdemNullPointer";
    case RdemInvalidInput: return "RdemInvalidInput";
    case RdemPhysicsError: return "RdemPhysicsError";
    case RdemIoError: return "RdemIoError";
    case RdemStateError: return "RdemStateError";
    case RdemInternalError: return "RdemInternalError";
    }
    return "(unknown status)";
}

/* A call that must succeed; on failure the library's message is shown. */
static void expect_ok(RdemStatus s, const char *what) {
    if (s != RdemOk) check(0, "%s returned %s: %s", what, status_name(s), rdem_last_error());
}

/* A call that must fail with status `want`. */
static void expect_status(RdemStatus got, RdemStatus want, const char *what) {
    check(got == want, "%s returns %s (got %s, message \"%s\")", what, status_name(want),
          status_name(got), rdem_last_error());
}

static double rel_diff(double a, double b) {
    double m = fmax(fabs(a), fabs(b));
    return m > 0.0 ? fabs(a - b) / m : 0.0;
}

/* ------------------------------------------------------------ files ------ */

static void make_dir(const char *path) {
    if (mkdir(path, 0755) != 0) check(0, "cannot create directory %s", path);
}

static void write_file(const char *path, const char *text) {
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) < 0 || fclose(f) != 0) check(0, "cannot write %s", path);
}

static int file_exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw) {
    (void)st; (void)flag; (void)ftw;
    return remove(path);
}

static const char *G_FILE =
    "FoamFile { version 2.0; format ascii; class uniformDimensionedVectorField;"
    " location \"constant\"; object g; }\n"
    "dimensions      [0 1 -2 0 0 0 0];\n"
    "value           (0 -9.81 0);\n";

/* demProperties of the test case; `density_key` lets the error test misspell it. */
static void write_dem_properties(const char *path, const char *density_key) {
    char text[2048];
    snprintf(text, sizeof text,
             "FoamFile { version 2.0; format ascii; class dictionary;"
             " location \"constant\"; object demProperties; }\n"
             "particles { diameter 4e-4; %s 916; youngsModulus 1e5; poissonsRatio 0.36; }\n"
             "contact { restitution 0.8; friction 0.1; }\n"
             "periodic (z);\n"
             "injection { patch xmin; rate 2e5; startTime 0; velocity (0.1 0 0); seed 1; }\n"
             "coupling { forces (drag pressureGradient); outletPatches (xmax); alphaMin 0.3; }\n",
             density_key);
    write_file(path, text);
}

/* Case directory `dir` with constant/g and, if `density_key`, constant/demProperties. */
static void make_case(const char *dir, const char *density_key) {
    char p[4200];
    make_dir(dir);
    snprintf(p, sizeof p, "%s/constant", dir); make_dir(p);
    snprintf(p, sizeof p, "%s/constant/g", dir); write_file(p, G_FILE);
    if (density_key) {
        snprintf(p, sizeof p, "%s/constant/demProperties", dir);
        write_dem_properties(p, density_key);
    }
}

/* ------------------------------------------------------------ mesh ------- */

/* NX x NY x NZ hexahedra of 1 mm x 1 mm x 1.2 mm over [0,LX]x[0,LY]x[0,LZ]. */
enum { NX = 10, NY = 5, NZ = 1 };
#define LX 0.01
#define LY 0.005
#define LZ 0.0012
#define N_CELLS (NX * NY * NZ)
#define N_POINTS ((NX + 1) * (NY + 1) * (NZ + 1))
#define N_INTERNAL ((NX - 1) * NY * NZ + NX * (NY - 1) * NZ + NX * NY * (NZ - 1))
#define N_FACES (N_INTERNAL + 2 * (NY * NZ + NX * NZ + NX * NY))

typedef struct {
    double points[3 * N_POINTS];
    int32_t offsets[N_FACES + 1];
    int32_t face_points[4 * N_FACES];
    int32_t owner[N_FACES];
    int32_t neighbour[N_INTERNAL];
    double centres[3 * N_CELLS];
    double volumes[N_CELLS];
    size_t n_faces;
    RdemPatch patches[6];
} Mesh;

static int32_t pid(int i, int j, int k) { return (k * (NY + 1) + j) * (NX + 1) + i; }
static int32_t cid(int i, int j, int k) { return (k * NY + j) * NX + i; }

/* Points a-b-c-d counter-clockwise seen from outside the owner. */
static void add_face(Mesh *m, int32_t a, int32_t b, int32_t c, int32_t d, int32_t own, int32_t nei) {
    size_t f = m->n_faces++;
    int32_t *fp = &m->face_points[4 * f];
    fp[0] = a; fp[1] = b; fp[2] = c; fp[3] = d;
    m->offsets[f + 1] = (int32_t)(4 * (f + 1));
    m->owner[f] = own;
    if (nei >= 0) m->neighbour[f] = nei;
}

static void begin_patch(Mesh *m, int k, const char *name, const char *type) {
    m->patches[k] = (RdemPatch){ name, type, m->n_faces, 0 };
}
static void end_patch(Mesh *m, int k) { m->patches[k].size = m->n_faces - m->patches[k].start; }

static void build_mesh(Mesh *m) {
    const double h[3] = { LX / NX, LY / NY, LZ / NZ };
    memset(m, 0, sizeof *m);
    for (int k = 0; k <= NZ; k++)
        for (int j = 0; j <= NY; j++)
            for (int i = 0; i <= NX; i++) {
                double *p = &m->points[3 * pid(i, j, k)];
                p[0] = i * h[0]; p[1] = j * h[1]; p[2] = k * h[2];
            }
    /* Internal faces, ordered by owner then neighbour (upper-triangular). */
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                int32_t c = cid(i, j, k);
                if (i + 1 < NX) add_face(m, pid(i+1,j,k), pid(i+1,j+1,k), pid(i+1,j+1,k+1), pid(i+1,j,k+1), c, cid(i+1,j,k));
                if (j + 1 < NY) add_face(m, pid(i,j+1,k), pid(i,j+1,k+1), pid(i+1,j+1,k+1), pid(i+1,j+1,k), c, cid(i,j+1,k));
                if (k + 1 < NZ) add_face(m, pid(i,j,k+1), pid(i+1,j,k+1), pid(i+1,j+1,k+1), pid(i,j+1,k+1), c, cid(i,j,k+1));
            }
    /* Boundary faces, one patch after the other. */
    begin_patch(m, 0, "xmin", "patch");
    for (int k = 0; k < NZ; k++) for (int j = 0; j < NY; j++)
        add_face(m, pid(0,j,k), pid(0,j,k+1), pid(0,j+1,k+1), pid(0,j+1,k), cid(0,j,k), -1);
    end_patch(m, 0);
    begin_patch(m, 1, "xmax", "patch");
    for (int k = 0; k < NZ; k++) for (int j = 0; j < NY; j++)
        add_face(m, pid(NX,j,k), pid(NX,j+1,k), pid(NX,j+1,k+1), pid(NX,j,k+1), cid(NX-1,j,k), -1);
    end_patch(m, 1);
    begin_patch(m, 2, "ymin", "wall");
    for (int k = 0; k < NZ; k++) for (int i = 0; i < NX; i++)
        add_face(m, pid(i,0,k), pid(i+1,0,k), pid(i+1,0,k+1), pid(i,0,k+1), cid(i,0,k), -1);
    end_patch(m, 2);
    begin_patch(m, 3, "ymax", "wall");
    for (int k = 0; k < NZ; k++) for (int i = 0; i < NX; i++)
        add_face(m, pid(i,NY,k), pid(i,NY,k+1), pid(i+1,NY,k+1), pid(i+1,NY,k), cid(i,NY-1,k), -1);
    end_patch(m, 3);
    begin_patch(m, 4, "zmin", "empty");
    for (int j = 0; j < NY; j++) for (int i = 0; i < NX; i++)
        add_face(m, pid(i,j,0), pid(i,j+1,0), pid(i+1,j+1,0), pid(i+1,j,0), cid(i,j,0), -1);
    end_patch(m, 4);
    begin_patch(m, 5, "zmax", "empty");
    for (int j = 0; j < NY; j++) for (int i = 0; i < NX; i++)
        add_face(m, pid(i,j,NZ), pid(i+1,j,NZ), pid(i+1,j+1,NZ), pid(i,j+1,NZ), cid(i,j,NZ-1), -1);
    end_patch(m, 5);

    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                double *c = &m->centres[3 * cid(i, j, k)];
                c[0] = (i + 0.5) * h[0]; c[1] = (j + 0.5) * h[1]; c[2] = (k + 0.5) * h[2];
                m->volumes[cid(i, j, k)] = h[0] * h[1] * h[2];
            }
}

/* Checks the test's own mesh before trusting the library's answers on it:
 * normals (Newell) point out of the owner, owner < neighbour, and the face
 * area vectors of every cell sum to zero (closed cells). */
static void check_mesh(const Mesh *m) {
    double closure[3 * N_CELLS] = { 0 };
    int outward = 1, ordered = 1, closed = 1;
    for (size_t f = 0; f < m->n_faces; f++) {
        double area[3] = { 0, 0, 0 }, fc[3] = { 0, 0, 0 };
        for (int q = 0; q < 4; q++) {
            const double *a = &m->points[3 * m->face_points[4 * f + q]];
            const double *b = &m->points[3 * m->face_points[4 * f + (q + 1) % 4]];
            area[0] += 0.5 * (a[1] * b[2] - a[2] * b[1]);
            area[1] += 0.5 * (a[2] * b[0] - a[0] * b[2]);
            area[2] += 0.5 * (a[0] * b[1] - a[1] * b[0]);
            for (int d = 0; d < 3; d++) fc[d] += 0.25 * a[d];
        }
        const double *oc = &m->centres[3 * m->owner[f]];
        double dot = 0;
        for (int d = 0; d < 3; d++) {
            dot += area[d] * (fc[d] - oc[d]);
            closure[3 * m->owner[f] + d] += area[d];
            if (f < N_INTERNAL) closure[3 * m->neighbour[f] + d] -= area[d];
        }
        if (!(dot > 0)) outward = 0;
        if (f < N_INTERNAL && !(m->owner[f] < m->neighbour[f])) ordered = 0;
    }
    for (int i = 0; i < 3 * N_CELLS; i++)
        if (fabs(closure[i]) > 1e-18) closed = 0;
    check(m->n_faces == N_FACES && outward && ordered && closed,
          "mesh: %d cells, %zu faces (%d internal), normals out of owners, owner < neighbour, cells closed",
          N_CELLS, m->n_faces, N_INTERNAL);
}

/* ------------------------------------------------------------ coupling --- */

#define ALPHA_MIN 0.3
#define DIAMETER 4e-4
#define RATE 2e5
#define DT 5e-4
#define N_STEPS 6

typedef struct {
    double alpha[N_CELLS], ksl[N_CELLS], us[3 * N_CELLS], fexp[3 * N_CELLS];
} Fields;

static void exchange(const RdemWorld *w, Fields *x, const char *what) {
    RdemExchange ex = { x->alpha, x->ksl, x->us, x->fexp, N_CELLS };
    expect_ok(rdem_world_exchange(w, &ex), what);
}

/* Checks of one CFD step: particle bookkeeping, the void fraction and its
 * volume balance, and the drag fields the fluid receives. */
static void check_step(int step, const Mesh *m, const RdemStats *s, const Fields *x) {
    const double pi = 3.14159265358979323846;
    double t_want = step * DT;
    check(s->n_particles > 0, "step %d: particles injected (%llu in the domain, %llu injected)", step,
          (unsigned long long)s->n_particles, (unsigned long long)s->n_injected);
    check(s->n_particles == s->n_injected - s->n_removed - s->n_lost && s->n_lost == 0,
          "step %d: particles = injected - removed - lost (%llu = %llu - %llu - %llu), none lost through walls",
          step, (unsigned long long)s->n_particles, (unsigned long long)s->n_injected,
          (unsigned long long)s->n_removed, (unsigned long long)s->n_lost);
    check(s->n_injected <= RATE * s->time + 1e-9, "step %d: no more injected than rate * t (%llu <= %g)",
          step, (unsigned long long)s->n_injected, RATE * s->time);
    check(rel_diff(s->time, t_want) < 1e-9, "step %d: DEM time %.15g = %d * dt", step, s->time, step);

    /* Void fraction bounded by [alphaMin, 1]. */
    double amin = 2, amax = -1, field = 0;
    for (int c = 0; c < N_CELLS; c++) {
        amin = fmin(amin, x->alpha[c]);
        amax = fmax(amax, x->alpha[c]);
        field += (1.0 - x->alpha[c]) * m->volumes[c];
    }
    check(amin >= ALPHA_MIN && amax <= 1.0, "step %d: voidfraction in [%g, 1] (min %.6f, max %.6f)", step,
          ALPHA_MIN, amin, amax);

    /* Volume balance: the field holds what the stats say, and that is all the
     * particle volume except what alphaMin clipped. */
    double v_expect = (double)s->n_particles * pi / 6.0 * DIAMETER * DIAMETER * DIAMETER;
    check(rel_diff(field, s->field_volume) <= 1e-12,
          "step %d: sum (1 - alpha) V = stats.field_volume (%.12e vs %.12e)", step, field, s->field_volume);
    check(rel_diff(s->field_volume, s->particle_volume - s->clipped_volume) <= 1e-9,
          "step %d: field_volume = particle_volume - clipped_volume (%.12e vs %.12e - %.3e)", step,
          s->field_volume, s->particle_volume, s->clipped_volume);
    check(rel_diff(s->particle_volume, v_expect) <= 1e-12,
          "step %d: particle_volume = n_particles * pi d^3 / 6 (%.12e vs %.12e)", step, s->particle_volume,
          v_expect);

    /* Drag: Ksl >= 0 and finite; where there is drag there is solid in the
     * cell (particles move 0.05 mm per step, far less than a cell, so a cell
     * a particle centre visited still holds part of it); where there is no
     * drag Us is zero; lift is off, so the explicit force is zero. */
    double ksl_sum = 0;
    int n_drag = 0, n_solid = 0, ksl_ok = 1, ksl_in_solid = 1, us_ok = 1, fexp_zero = 1;
    for (int c = 0; c < N_CELLS; c++) {
        const double *us = &x->us[3 * c], *fe = &x->fexp[3 * c];
        if (!(x->ksl[c] >= 0 && isfinite(x->ksl[c]))) ksl_ok = 0;
        ksl_sum += x->ksl[c];
        n_drag += x->ksl[c] > 0;
        n_solid += x->alpha[c] < 1;
        if (x->ksl[c] > 0 && !(x->alpha[c] < 1)) ksl_in_solid = 0;
        if (!(isfinite(us[0]) && isfinite(us[1]) && isfinite(us[2]))) us_ok = 0;
        if (x->ksl[c] == 0 && (us[0] != 0 || us[1] != 0 || us[2] != 0)) us_ok = 0;
        if (fe[0] != 0 || fe[1] != 0 || fe[2] != 0) fexp_zero = 0;
    }
    check(ksl_ok && ksl_sum > 0, "step %d: Ksl finite and >= 0 everywhere, sum Ksl = %.6e > 0", step, ksl_sum);
    check(ksl_in_solid, "step %d: Ksl > 0 only in cells with voidfraction < 1 (%d with drag, %d with solid)",
          step, n_drag, n_solid);
    check(us_ok, "step %d: Us finite, and zero in the cells without drag", step);
    check(fexp_zero, "step %d: explicit force zero everywhere (lift is off)", step);
}

/* ------------------------------------------------------------ log -------- */

/* What the log callback received. */
typedef struct {
    int notes, warnings;
    char last[1024];
} LogSeen;

static void on_log(int32_t level, const char *message, void *user) {
    LogSeen *seen = (LogSeen *)user;
    if (level == 1) seen->warnings++; else seen->notes++;
    snprintf(seen->last, sizeof seen->last, "%s", message);
}

/* ------------------------------------------------------------ main ------- */

int main(int argc, char **argv) {
    const char *base = argc > 1 ? argv[1] : getenv("TMPDIR");
    char cas[4200], nodem[4200], typo[4200], restart[4300], path[4400];
    snprintf(g_scratch, sizeof g_scratch, "%s/drive_abi.XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(g_scratch)) { printf("FAIL: cannot create a directory from %s\n", g_scratch); return 1; }
    g_note_scratch = argc <= 1; /* run.sh passes its own temporary directory and removes it */
    /* The traps OpenFOAM sets (sigFpe): invalid operation, division by zero, overflow. */
    feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);

    /* 1. The loaded library speaks the ABI this program was compiled against. */
    check(rdem_abi_version() == RDEM_ABI_VERSION, "rdem_abi_version() = %u = RDEM_ABI_VERSION %d",
          rdem_abi_version(), RDEM_ABI_VERSION);

    /* 2. A world on a generated case reads demProperties and g. */
    snprintf(cas, sizeof cas, "%s/case", g_scratch);
    make_case(cas, "density");
    RdemWorld *w = NULL;
    expect_ok(rdem_world_create(cas, &w), "rdem_world_create(case)");
    check(w != NULL, "rdem_world_create gives a handle");
    check(strcmp(rdem_last_error(), "") == 0, "rdem_last_error() is \"\" after a success");
    check(rdem_world_needs_curl(w) == 0 && rdem_world_needs_curl(NULL) == 0,
          "rdem_world_needs_curl is 0 without lift and for NULL");

    /* 3. The mesh, built and checked here, handed over with its patches. */
    static Mesh mesh;
    build_mesh(&mesh);
    check_mesh(&mesh);
    RdemMesh rm = { mesh.points, N_POINTS, mesh.offsets, mesh.face_points, mesh.n_faces, mesh.owner,
                    mesh.neighbour, N_INTERNAL, mesh.centres, mesh.volumes, N_CELLS };
    expect_ok(rdem_world_set_mesh(w, &rm, mesh.patches, 6), "rdem_world_set_mesh");
    check(1, "rdem_world_set_mesh accepts the mesh and its 6 patches");

    /* 4. CFD steps in a uniform fluid; after each, the exchange fields. */
    static double u[3 * N_CELLS], grad_p[3 * N_CELLS];
    for (int c = 0; c < N_CELLS; c++) u[3 * c] = 0.1;
    RdemFluid fluid = { u, grad_p, NULL, N_CELLS, 747.0, 1.6734e-6 };
    static Fields x;
    RdemStats s;
    for (int step = 1; step <= N_STEPS; step++) {
        expect_ok(rdem_world_evolve(w, &fluid, DT), "rdem_world_evolve");
        exchange(w, &x, "rdem_world_exchange");
        expect_ok(rdem_world_stats(w, &s), "rdem_world_stats");
        check_step(step, &mesh, &s, &x);
    }

    /* 5. Restart: write, read into a second world on the same case and mesh
     * (as demPimpleFoam does: create, set_mesh, read, set_time). read restores
     * time, particles, injector and totals; both worlds then take one more
     * identical step and must agree. */
    snprintf(restart, sizeof restart, "%s/%g/dem", cas, s.time);
    expect_ok(rdem_world_write(w, restart), "rdem_world_write");
    snprintf(path, sizeof path, "%s/state.json", restart);
    check(file_exists(path), "rdem_world_write wrote %s", path);
    snprintf(path, sizeof path, "%s/particles.vtk", restart);
    check(file_exists(path), "rdem_world_write wrote %s (vtk on by default)", path);

    RdemWorld *w2 = NULL;
    RdemStats s2;
    expect_ok(rdem_world_create(cas, &w2), "rdem_world_create(case) for the restart");
    expect_ok(rdem_world_set_mesh(w2, &rm, mesh.patches, 6), "rdem_world_set_mesh for the restart");
    expect_ok(rdem_world_read(w2, restart), "rdem_world_read");
    expect_ok(rdem_world_stats(w2, &s2), "rdem_world_stats after read");
    check(s2.n_particles == s.n_particles && s2.time == s.time,
          "restart: same n_particles (%llu vs %llu) and time (%.17g vs %.17g)",
          (unsigned long long)s2.n_particles, (unsigned long long)s.n_particles, s2.time, s.time);
    check(s2.n_injected == s.n_injected && s2.n_removed == s.n_removed && s2.n_lost == s.n_lost,
          "restart: same injected/removed/lost totals (%llu/%llu/%llu)", (unsigned long long)s2.n_injected,
          (unsigned long long)s2.n_removed, (unsigned long long)s2.n_lost);
    /* set_time names the restarted run's time series (postProcessing/dem/<t>). */
    expect_ok(rdem_world_set_time(w2, s.time), "rdem_world_set_time after read");

    static Fields x2;
    expect_ok(rdem_world_evolve(w, &fluid, DT), "rdem_world_evolve (first world, after write)");
    expect_ok(rdem_world_evolve(w2, &fluid, DT), "rdem_world_evolve (restarted world)");
    exchange(w, &x, "rdem_world_exchange (first world)");
    exchange(w2, &x2, "rdem_world_exchange (restarted world)");
    expect_ok(rdem_world_stats(w, &s), "rdem_world_stats (first world)");
    expect_ok(rdem_world_stats(w2, &s2), "rdem_world_stats (restarted world)");
    double dalpha = 0;
    for (int c = 0; c < N_CELLS; c++) dalpha = fmax(dalpha, fabs(x.alpha[c] - x2.alpha[c]));
    check(s2.n_particles == s.n_particles && s2.n_injected == s.n_injected && s2.time == s.time &&
              rel_diff(s2.kinetic_energy, s.kinetic_energy) <= 1e-12 && dalpha <= 1e-12,
          "restart: one more step gives the same particles (%llu), time, kinetic energy (%.12e vs %.12e)"
          " and voidfraction (max diff %.1e)",
          (unsigned long long)s2.n_particles, s2.kinetic_energy, s.kinetic_energy, dalpha);

    /* 6. Error paths. */
    /* 6a. A case without constant/demProperties: an error naming the file, no handle. */
    snprintf(nodem, sizeof nodem, "%s/nodem", g_scratch);
    make_case(nodem, NULL);
    RdemWorld *bad = (RdemWorld *)&mesh; /* any non-null value: must be reset */
    RdemStatus st = rdem_world_create(nodem, &bad);
    check(st != RdemOk && strstr(rdem_last_error(), "demProperties") && bad == NULL,
          "missing demProperties: %s, *out = NULL, message names demProperties (\"%s\")", status_name(st),
          rdem_last_error());

    /* 6b. A misspelled keyword: RdemInvalidInput naming the file, the typo and the keyword meant. */
    snprintf(typo, sizeof typo, "%s/typo", g_scratch);
    make_case(typo, "densty");
    snprintf(path, sizeof path, "%s/constant/demProperties", typo);
    bad = (RdemWorld *)&mesh;
    st = rdem_world_create(typo, &bad);
    expect_status(st, RdemInvalidInput, "demProperties with 'densty'");
    const char *msg = rdem_last_error();
    check(strstr(msg, path) && strstr(msg, "densty") && strstr(msg, "density") && bad == NULL,
          "misspelled keyword: message names %s, 'densty' and 'density' (\"%s\")", path, msg);

    /* 6c. Evolve before the mesh is set: a call out of order. */
    RdemWorld *w3 = NULL;
    expect_ok(rdem_world_create(cas, &w3), "rdem_world_create (third world)");
    expect_status(rdem_world_evolve(w3, &fluid, DT), RdemStateError, "rdem_world_evolve before set_mesh");
    rdem_world_destroy(w3);

    /* 6c'. Settings handed over as the JSON tree of OpenFOAM's reader (as the
       solver does): a world from a good tree; a value out of range named with
       the file and line the tree gives; null pointers refused. */
    {
        const char *json_fmt =
            "{\"keyword\": \"\", \"file\": \"C/demProperties\", \"line\": 1, \"dict\": ["
            "{\"keyword\": \"particles\", \"file\": \"C/demProperties\", \"line\": 2, \"dict\": ["
            "{\"keyword\": \"diameter\", \"file\": \"C/demProperties\", \"line\": 3, \"value\": [0.002]},"
            "{\"keyword\": \"density\", \"file\": \"C/demProperties\", \"line\": 4, \"value\": [2500]},"
            "{\"keyword\": \"youngsModulus\", \"file\": \"C/demProperties\", \"line\": 5, \"value\": [1e7]},"
            "{\"keyword\": \"poissonsRatio\", \"file\": \"C/demProperties\", \"line\": 6, \"value\": [0.3]}]},"
            "{\"keyword\": \"contact\", \"file\": \"C/demProperties\", \"line\": 8, \"dict\": ["
            "{\"keyword\": \"restitution\", \"file\": \"C/demProperties\", \"line\": 9, \"value\": [%s]},"
            "{\"keyword\": \"friction\", \"file\": \"C/demProperties\", \"line\": 10, \"value\": [0.3]}]}]}";
        char json[2048];
        const double g[3] = {0, 0, -9.81};
        RdemWorld *wj = NULL;
        snprintf(json, sizeof json, json_fmt, "0.9");
        expect_ok(rdem_world_create_from_settings(cas, json, g, &wj), "rdem_world_create_from_settings");
        RdemStats sj;
        expect_ok(rdem_world_stats(wj, &sj), "rdem_world_stats (world from settings)");
        check(wj != NULL && sj.n_particles == 0 && sj.dem_dt > 0,
              "a world from the JSON settings has a DEM step (%g s) and no particles", sj.dem_dt);
        rdem_world_destroy(wj);

        snprintf(json, sizeof json, json_fmt, "1.5");
        wj = (RdemWorld *)&mesh;
        expect_status(rdem_world_create_from_settings(cas, json, g, &wj), RdemInvalidInput,
                      "JSON settings with restitution 1.5");
        check(wj == NULL && strstr(rdem_last_error(), "C/demProperties line 9") &&
                  strstr(rdem_last_error(), "restitution 1.5") && strstr(rdem_last_error(), "[1e-6, 1]"),
              "restitution 1.5 is named with its file, line and range (\"%s\")", rdem_last_error());
        expect_status(rdem_world_create_from_settings(cas, NULL, g, &wj), RdemNullPointer, "null settings_json");
        expect_status(rdem_world_create_from_settings(cas, json, NULL, &wj), RdemNullPointer, "null gravity");
        expect_status(rdem_world_create_from_settings(cas, "{", g, &wj), RdemInvalidInput, "settings that are not JSON");
    }

    /* 6d. A negative CFD step is refused and leaves the world as it was. */
    RdemStats before, after;
    expect_ok(rdem_world_stats(w, &before), "rdem_world_stats");
    st = rdem_world_evolve(w, &fluid, -DT);
    check(st != RdemOk && rdem_last_error()[0] != '\0', "rdem_world_evolve(dt < 0) fails: %s (\"%s\")",
          status_name(st), rdem_last_error());
    expect_ok(rdem_world_stats(w, &after), "rdem_world_stats");
    check(after.time == before.time && after.n_particles == before.n_particles,
          "rdem_world_evolve(dt < 0) changes neither time nor particles");

    /* 6e. Destroying NULL is a no-op (returns, nothing else to observe). */
    rdem_world_destroy(NULL);
    check(1, "rdem_world_destroy(NULL) is a no-op");

    /* 6f. Null pointers are reported as such, not dereferenced. */
    expect_status(rdem_world_evolve(NULL, &fluid, DT), RdemNullPointer, "rdem_world_evolve(world = NULL)");
    expect_status(rdem_world_stats(w, NULL), RdemNullPointer, "rdem_world_stats(out = NULL)");

    /* 7. Messages reach the host's log callback (the solver prints them with
     * OpenFOAM's Info/Warning): a particle file whose two particles overlap
     * by 1 % of the radius gives a note when the mesh is set. */
    char logcase[4300];
    snprintf(logcase, sizeof logcase, "%s/logcase", g_scratch);
    make_case(logcase, "density");
    snprintf(path, sizeof path, "%s/constant/demProperties", logcase);
    FILE *f = fopen(path, "a");
    check(f != NULL, "append to %s", path);
    fputs("initialParticles \"constant/pair\";\n", f);
    fclose(f);
    snprintf(path, sizeof path, "%s/constant/pair", logcase);
    write_file(path, "0.005 0.0025 0.0006\n0.005398 0.0025 0.0006\n");
    LogSeen seen = { 0, 0, "" };
    expect_ok(rdem_set_log_callback(on_log, &seen), "rdem_set_log_callback");
    RdemWorld *w4 = NULL;
    expect_ok(rdem_world_create(logcase, &w4), "rdem_world_create(logcase)");
    expect_ok(rdem_world_set_mesh(w4, &rm, mesh.patches, 6), "rdem_world_set_mesh(logcase)");
    check(seen.notes == 1 && seen.warnings == 0 && strstr(seen.last, "largest initial overlap 1.00 %"),
          "the note on the initial overlap reaches the callback (%d notes, %d warnings, last \"%s\")", seen.notes,
          seen.warnings, seen.last);
    expect_ok(rdem_set_log_callback(NULL, NULL), "rdem_set_log_callback(NULL): back to standard error");
    rdem_world_destroy(w4);
    check(seen.notes == 1, "after the callback is reset nothing more reaches it (%d notes)", seen.notes);

    /* 7b. Floating-point traps are on (as in OpenFOAM): settings and particle
     * files whose numbers overflow or are not finite end in the library's own
     * message, not in SIGFPE (the trap fired in the DEM's threads or while
     * the message was formatted), and the host's traps are back afterwards. */
    {
        struct { const char *name, *particles, *file, *words; } faults[] = {
            { "density 1e300", "diameter 4e-4; density 1e300; youngsModulus 1e5; poissonsRatio 0.36;", NULL, "density" },
            { "youngsModulus 1e300", "diameter 4e-4; density 916; youngsModulus 1e300; poissonsRatio 0.36;", NULL, "youngsModulus" },
            { "nan in the particle file", NULL, "0.005 0.0025 0.0006\nnan 0.0025 0.0006\n", "line 2" },
            { "coincident particles", NULL, "0.005 0.0025 0.0006\n0.005 0.0025 0.0006\n", "lines 1 and 2" },
        };
        for (size_t k = 0; k < sizeof faults / sizeof faults[0]; ++k) {
            char fc[4300], fp[4400], text[2048];
            snprintf(fc, sizeof fc, "%s/fault%zu", g_scratch, k);
            make_case(fc, "density");
            snprintf(fp, sizeof fp, "%s/constant/demProperties", fc);
            snprintf(text, sizeof text,
                     "FoamFile { version 2.0; format ascii; class dictionary; location \"constant\"; object demProperties; }\n"
                     "particles { %s }\ncontact { restitution 0.8; friction 0.1; }\nperiodic (z);\n"
                     "coupling { forces (drag pressureGradient); outletPatches (xmax); alphaMin 0.3; }\n%s",
                     faults[k].particles ? faults[k].particles
                                         : "diameter 4e-4; density 916; youngsModulus 1e5; poissonsRatio 0.36;",
                     faults[k].file ? "initialParticles \"constant/particles\";\n" : "");
            write_file(fp, text);
            if (faults[k].file) {
                snprintf(fp, sizeof fp, "%s/constant/particles", fc);
                write_file(fp, faults[k].file);
            }
            RdemWorld *wf = NULL;
            RdemStatus sf = rdem_world_create(fc, &wf);
            if (sf == RdemOk) sf = rdem_world_set_mesh(wf, &rm, mesh.patches, 6);
            if (sf == RdemOk) sf = rdem_world_evolve(wf, &fluid, DT);
            check(sf != RdemOk && strstr(rdem_last_error(), faults[k].words) != NULL,
                  "traps on, %s: the library's message naming '%s', no SIGFPE (%s: \"%s\")", faults[k].name,
                  faults[k].words, status_name(sf), rdem_last_error());
            rdem_world_destroy(wf);
            int traps = fegetexcept();
            check((traps & (FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW)) == (FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW),
                  "traps on, %s: the host's traps are restored after the call (0x%x)", faults[k].name, traps);
        }
    }

    /* 7c. Contradictions through the ABI are refused with what is wrong: a
     * NaN cell centre, an empty folder to write into, a non-finite fluid
     * velocity (the fluid's failure, not the DEM step's). */
    {
        RdemWorld *wb = NULL;
        expect_ok(rdem_world_create(cas, &wb), "rdem_world_create (contradictions)");
        double saved = mesh.centres[7];
        mesh.centres[7] = NAN;
        expect_status(rdem_world_set_mesh(wb, &rm, mesh.patches, 6), RdemInvalidInput, "set_mesh with a NaN cell centre");
        check(strstr(rdem_last_error(), "mesh.cell_centres[7]") != NULL, "the NaN cell centre is named (\"%s\")", rdem_last_error());
        mesh.centres[7] = saved;
        expect_ok(rdem_world_set_mesh(wb, &rm, mesh.patches, 6), "set_mesh after the fix");
        expect_status(rdem_world_write(wb, ""), RdemInvalidInput, "rdem_world_write(\"\")");
        double saved_u = u[3 * 4];
        u[3 * 4] = NAN;
        st = rdem_world_evolve(wb, &fluid, DT);
        check(st == RdemPhysicsError && strstr(rdem_last_error(), "not finite in cell 4") && strstr(rdem_last_error(), "fluid"),
              "a NaN fluid velocity is named as the fluid's, with its cell (%s: \"%s\")", status_name(st), rdem_last_error());
        u[3 * 4] = saved_u;
        rdem_world_destroy(wb);
    }

    /* 8. Release everything; remove the scratch directory. */
    rdem_world_destroy(w2);
    rdem_world_destroy(w);
    check(nftw(g_scratch, remove_entry, 16, FTW_DEPTH | FTW_PHYS) == 0, "scratch directory removed");
    printf("drive_abi: all checks passed\n");
    return 0;
}
