//! `rust-dem`: the command line of the DEM library.
//!
//!     rust-dem check CASE     validate CASE/constant/demProperties (and constant/g;
//!                             with constant/polyMesh, the patches it names)
//!     rust-dem run CASE [--end T] [--step DT] [--write W] [--threads N]
//!                             DEM-only run on the case's mesh (constant/polyMesh),
//!                             in a quiescent fluid (constant/transportProperties)
//!     rust-dem mesh CASE      summary of the mesh as the DEM reads it
//!     rust-dem impact CASE [--speed V] [--pair] [--phase F]
//!                             one normal impact with the case's particle, wall
//!                             and contact settings and its DEM step, without
//!                             fluid forces (lubrication, if on, with the
//!                             viscosity of constant/transportProperties, else
//!                             fluidViscosity):
//!                             prints the restitution, contact time, overlap
//!                             and cost as one JSON line (the unit scene of the
//!                             speed-accuracy trade study); --phase: where in
//!                             a DEM step the contact starts (default 0.37)
//!     rust-dem version        print the library and ABI versions
//!
//! `run` takes its times from system/controlDict (startTime, endTime, deltaT
//! as the outer step, writeInterval) unless given on the command line, writes
//! `<time>/dem/{state.json,particles.vtk}` and `postProcessing/dem/<start>/dem.dat`,
//! and restarts from `<startTime>/dem/state.json` when it exists.
//! Under `mpirun -np N` it decomposes the scene over the N processes into the
//! `n (nx ny nz)` equal boxes of system/decomposeParDict (parallel.rs); rank
//! 0 writes the same files as a serial run, which any number of processes
//! restarts from.
//!
//! Every case file is read with OpenFOAM's own reader, through the
//! `demDictToJson` utility that `./Allwmake` builds (see `config::tree`).

use rust_dem::config::{Dict, Settings};
use rust_dem::error::{DemError, Result};
use rust_dem::io::{self, TimeSeries};
use rust_dem::World;
use rust_dem::geometry::polymesh;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `println!` that ends the program quietly when standard output is gone
/// (`rust-dem mesh . | head -1`) instead of panicking, with the status a
/// Unix tool killed by SIGPIPE has.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(141);
        }
    }};
}

fn usage() -> ExitCode {
    eprintln!(
        "usage: rust-dem check CASE\n       rust-dem run CASE [--end T] [--step DT] [--write W] [--threads N]\n       rust-dem mesh CASE\n       rust-dem impact CASE [--speed V] [--pair] [--phase F]\n       rust-dem version"
    );
    ExitCode::from(2)
}

/// OpenFOAM-like name of a time: shortest decimal of t rounded to 1e-12.
fn time_name(t: f64) -> String {
    format!("{}", (t * 1e12).round() / 1e12 + 0.0)
}

struct RunOptions {
    end: Option<f64>,
    step: Option<f64>,
    write: Option<f64>,
    threads: Option<usize>,
}

fn parse_run_options(args: &[String]) -> std::result::Result<RunOptions, String> {
    let mut o = RunOptions { end: None, step: None, write: None, threads: None };
    let mut i = 0;
    while i < args.len() {
        let val = args.get(i + 1).ok_or_else(|| format!("option {} needs a value", args[i]))?;
        let num = || val.parse::<f64>().ok().filter(|v| v.is_finite() && *v > 0.0).ok_or_else(|| format!("option {}: '{val}' is not a positive number", args[i]));
        match args[i].as_str() {
            "--end" => o.end = Some(num()?),
            "--step" => o.step = Some(num()?),
            "--write" => o.write = Some(num()?),
            "--threads" => o.threads = Some(val.parse().map_err(|_| format!("option --threads: '{val}' is not a count"))?),
            other => return Err(format!("unknown option '{other}'; allowed: --end, --step, --write, --threads")),
        }
        i += 2;
    }
    Ok(o)
}

/// The number of processes `mpirun` started this one among (Open MPI, MPICH
/// and PMIx say it in the environment), when more than one.
fn mpi_world_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"]
        .iter()
        .filter_map(|k| std::env::var(k).ok()?.trim().parse::<usize>().ok())
        .find(|&n| n > 1)
}

/// The split of a decomposed DEM-only run over `ranks` processes, from
/// the case's system/decomposeParDict: `n (nx ny nz)` equal boxes of the
/// mesh's bounding box (methods simple and hierarchical; docs/parallel.md).
fn decomposition_of(case: &Path, ranks: usize) -> Result<[usize; 3]> {
    let path = case.join("system").join("decomposeParDict");
    let d = Dict::read_file(&path).map_err(|e| {
        DemError::Input(format!(
            "{e}\n(a DEM-only run under mpirun takes its split from system/decomposeParDict: \
             numberOfSubdomains {ranks}; method simple; coeffs {{ n (nx ny nz); }})"
        ))
    })?;
    let n_sub: usize = d.value("numberOfSubdomains")?;
    if n_sub != ranks {
        return Err(DemError::Input(format!(
            "{}: numberOfSubdomains {n_sub}, but mpirun started {ranks} processes: make them agree",
            d.place_of("numberOfSubdomains")
        )));
    }
    let method: String = d.value("method")?;
    if method != "simple" && method != "hierarchical" {
        return Err(DemError::Input(format!(
            "{}: method '{method}': the DEM-only runner cuts the domain into equal boxes; \
             allowed: simple, hierarchical (with n (nx ny nz) in coeffs or {method}Coeffs)",
            d.place_of("method")
        )));
    }
    let own = format!("{method}Coeffs");
    let Some(coeffs) = d.sub_dict("coeffs").or_else(|| d.sub_dict(&own)) else {
        return Err(DemError::Input(format!("{}: method {method} needs a dictionary 'coeffs' (or '{own}') with n (nx ny nz)", d.place())));
    };
    let n: Vec<usize> = coeffs.value("n")?;
    if n.len() != 3 || n.contains(&0) || n.iter().product::<usize>() != ranks {
        return Err(DemError::Input(format!(
            "{}: n {n:?} must be three positive counts whose product is numberOfSubdomains {ranks}",
            coeffs.place_of("n")
        )));
    }
    Ok([n[0], n[1], n[2]])
}

fn run(case: &Path, opts: RunOptions) -> Result<()> {
    // Under mpirun the scene is decomposed over the processes (parallel.rs).
    let ranks = mpi_world_size();
    #[cfg(not(feature = "mpi"))]
    if let Some(n) = ranks {
        return Err(DemError::Input(format!(
            "started by mpirun as one of {n} processes, but this rust-dem was built without MPI \
             (cargo's --no-default-features); build it with the default features, or run it as one process"
        )));
    }
    #[cfg(feature = "mpi")]
    let universe = match ranks {
        Some(_) => Some(rust_dem::parallel::Universe::start()?),
        None => None,
    };
    let mut settings = rust_dem::config::Settings::read_case(case)?;
    if let Some(n) = opts.threads {
        settings.threads = n;
    }
    let gravity = rust_dem::config::read_gravity(case)?;
    let mut world = World::new(settings, gravity, case)?;
    world.set_mesh(polymesh::read_case_mesh(case)?)?;
    // Nothing reads the void fraction in a DEM-only run.
    world.void_fraction_on = false;

    // Quiescent fluid: density and viscosity from transportProperties.
    // Without it (no fluid forces) only the lubrication law needs a
    // viscosity: fluidViscosity's, carried as a fluid of unit density.
    let n_cells = world.mesh().map_or(0, |m| m.n_cells());
    let forces = world.settings.coupling.forces;
    let (rho, nu) = match fluid_of(case)? {
        Some(f) => f,
        None if forces.drag || forces.pressure_gradient || forces.lift => {
            return Err(DemError::Input(format!(
                "{}: not found\n(fluid forces are on in 'coupling/forces': the DEM-only run needs rho and nu there, or set 'forces ();')",
                case.join("constant").join("transportProperties").display()
            )));
        }
        None => {
            note_lubrication_viscosity("rust-dem run", &world.settings);
            (1.0, world.settings.lubrication_viscosity())
        }
    };
    let zeros = vec![0.0; 3 * n_cells];
    world.set_fluid(&zeros, &zeros, world.needs_curl().then_some(&zeros[..]), rho, nu)?;

    let control = match Dict::read_file(&case.join("system").join("controlDict")) {
        Ok(d) => Some(d),
        Err(e) => {
            eprintln!("rust-dem run: warning: {e}; using the command-line times");
            None
        }
    };
    let get = |k: &str| control.as_ref().and_then(|d| d.value_opt::<f64>(k).ok().flatten());
    let start = get("startTime").unwrap_or(0.0);
    let end = opts.end.or_else(|| get("endTime")).ok_or_else(|| DemError::Input("no end time: give --end T or set endTime in system/controlDict".into()))?;
    let step = opts.step.or_else(|| get("deltaT")).unwrap_or(50.0 * world.dem_dt);
    let write = opts.write.or_else(|| get("writeInterval")).unwrap_or(end - start);

    // Decomposed before a restart's state is read: each rank then takes its
    // part of it (as the writing run had it, on as many ranks).
    #[cfg(feature = "mpi")]
    if let Some(u) = &universe {
        let comm = u.world();
        let n = decomposition_of(case, comm.size())?;
        world.decompose(comm, n)?;
    }
    let start_name = time_name(start);
    let restart = case.join(&start_name).join("dem");
    if restart.join("state.json").exists() {
        // The state keeps the exact time it was written at, so that the run
        // continues as if it had not stopped.
        io::read_state(&mut world, &restart)?;
        eprintln!("rust-dem run: restarting from {}", restart.display());
    } else {
        world.time = start;
    }
    let decomposed = world.parallel.as_ref().map(|p| (p.comm.rank(), p.comm.size()));
    let master = decomposed.is_none_or(|(r, _)| r == 0);
    let mut series = if master { Some(TimeSeries::open(case, &start_name)?) } else { None };
    let total = world.figures().particles;
    if let Some((_, size)) = decomposed {
        let n = match world.parallel.as_ref().map(|p| &p.split) {
            Some(rust_dem::parallel::Split::Boxes(d)) => d.n,
            _ => [1; 3],
        };
        if master {
            eprintln!("rust-dem run: the DEM decomposed over {size} processes, {n:?} equal boxes of the mesh's bounding box (system/decomposeParDict)");
        }
    }
    if master {
        eprintln!(
        "rust-dem run: {} from t = {start} to {end} s, step {step} s ({} DEM sub-steps of at most {:e} s), writing every {write} s; {} particles",
        case.display(),
        (step / world.dem_dt).ceil(),
        world.dem_dt,
        total
    );
    }

    let clock = Instant::now();
    let mut last_report = 0.0;
    let mut particle_steps = 0.0f64;
    let mut next_write = start + write;
    let mut figures = world.figures();
    let mut steps = || -> Result<()> {
        while world.time < end - 1e-9 * step {
            let dt = step.min(end - world.time);
            world.evolve(dt)?;
            figures = world.figures();
            particle_steps += figures.particles as f64 * world.stats.substeps as f64;
            if let Some(s) = series.as_mut() {
                s.append_figures(&figures)?;
            }
            if world.time >= next_write - 1e-9 * step || world.time >= end - 1e-9 * step {
                let dir: PathBuf = case.join(time_name(world.time)).join("dem");
                io::write_state(&world, &dir)?;
                next_write += write;
            }
            let wall = clock.elapsed().as_secs_f64();
            if master && wall - last_report >= 2.0 {
                last_report = wall;
                eprintln!(
                    "  t = {:.6} of {end} s, particles {}, contacts {}, max overlap/r {:.3}, {:.2} M particle-steps/s",
                    world.time,
                    figures.particles,
                    figures.contacts,
                    figures.max_overlap_ratio,
                    particle_steps / wall / 1e6
                );
            }
        }
        Ok(())
    };
    if let Err(e) = steps() {
        // One rank's error would leave the others waiting for it forever.
        if let (Some(par), Some((rank, size))) = (world.parallel.as_ref(), decomposed) {
            eprintln!("rust-dem run: error on process {rank} of {size}: {e}");
            par.comm.abort(1);
        }
        return Err(e);
    }
    let wall = clock.elapsed().as_secs_f64();
    if let Some(par) = world.parallel.as_ref() {
        // The decomposition's own figures, summed over the processes.
        let mut v = [par.migrated as f64, par.forward_words as f64, (world.particles.len() - par.owned) as f64];
        par.comm.sum(&mut v);
        let (redistributions, forwards) = (par.redistributions, par.forwards.max(1));
        if master {
            say!(
                "rust-dem run: decomposed: {} migrations, {redistributions} redistributions, {:.0} ghosts at the end, {:.1} KiB of ghost updates per sub-step (all processes)",
                v[0],
                v[2],
                v[1] * 8.0 / 1024.0 / forwards as f64
            );
        }
    }
    if !master {
        return Ok(());
    }
    say!(
        "rust-dem run: done, t = {} s, {} particles, {:.3} s wall, {:.3e} particle-steps, {:.3} M particle-steps/s, {} neighbour-list builds",
        world.time,
        figures.particles,
        wall,
        particle_steps,
        particle_steps / wall.max(1e-9) / 1e6,
        world.contacts.builds
    );
    let t = world.timers;
    let total = (t.neighbour_list + t.forces + t.integrate + t.locate + t.coupling + t.insertion).max(1e-12);
    say!(
        "rust-dem run: stages: neighbour list {:.1} %, forces {:.1} %, integrate {:.1} %, locate {:.1} %, coupling {:.1} %, insertion {:.1} % of {:.3} s",
        100.0 * t.neighbour_list / total,
        100.0 * t.forces / total,
        100.0 * t.integrate / total,
        100.0 * t.locate / total,
        100.0 * t.coupling / total,
        100.0 * t.insertion / total,
        total
    );
    Ok(())
}

/// One normal impact at `speed` on a glass floor (or, with `pair`, of two
/// particles head-on at that relative speed) with the settings of `case`,
/// no gravity and no fluid. The impact is over when the particles separate;
/// a particle still in contact and at rest after 100 Hertz contact times is
/// captured (cohesion) and its restitution is 0.
/// rho [kg/m^3] and nu [m^2/s] of constant/transportProperties, or None
/// when the case has no such file.
fn fluid_of(case: &Path) -> Result<Option<(f64, f64)>> {
    let transport = case.join("constant").join("transportProperties");
    if !transport.exists() {
        return Ok(None);
    }
    let d = Dict::read_file(&transport)?;
    Ok(Some((d.value::<f64>("rho")?, d.value::<f64>("nu")?)))
}

/// Say which viscosity the lubrication law uses where no fluid is given.
fn note_lubrication_viscosity(tool: &str, s: &Settings) {
    if s.contact.lubrication == rust_dem::config::Lubrication::None {
        return;
    }
    match s.fluid_viscosity {
        Some(mu) => eprintln!("{tool}: lubrication with fluidViscosity {mu} Pa s (no constant/transportProperties)"),
        None => eprintln!(
            "{tool}: note: lubrication with water's viscosity 1e-3 Pa s: the case has neither constant/transportProperties \
             nor fluidViscosity in constant/demProperties"
        ),
    }
}

fn impact(case: &Path, speed: f64, pair: bool, phase: f64) -> Result<()> {
    use rust_dem::Vec3;
    use rust_dem::geometry::mesh::FoamMesh;
    let mut s = rust_dem::config::Settings::read_case(case)?;
    // The lubrication law sees the case's fluid, as in a coupled run; the
    // impact itself has no fluid forces.
    let fluid = fluid_of(case)?;
    if fluid.is_none() {
        note_lubrication_viscosity("rust-dem impact", &s);
    }
    s.injection = None;
    s.initial_particles = None;
    s.monitor = None;
    s.periodic = [false; 3];
    s.threads = 1;
    s.output.vtk = false;
    s.coupling.forces.drag = false;
    s.coupling.forces.pressure_gradient = false;
    s.coupling.forces.lift = false;
    s.walls.patches = None;
    s.walls.stl.clear();
    s.coupling.outlet_patches.clear();
    let r = s.particles.radius();
    let l = 40.0 * r;
    let mesh = FoamMesh::block(Vec3::zeros(), Vec3::repeat(l), [1, 1, 1], ["empty", "empty", "empty", "empty", "wall", "empty"]);
    let mut w = World::new(s, Vec3::zeros(), case)?;
    w.set_mesh(mesh)?;
    w.void_fraction_on = false;
    let (rho, nu) = fluid.unwrap_or((1.0, w.settings.lubrication_viscosity()));
    let zeros = [0.0; 3];
    w.set_fluid(&zeros, &zeros, None, rho, nu)?;
    let lubrication_viscosity = (w.settings.contact.lubrication != rust_dem::config::Lubrication::None).then_some(rho * nu);
    let dt = w.dem_dt;
    // Start (2 + phase) steps of travel away: the contact starts that
    // fraction of a step after a step boundary (0.37 unless asked).
    let gap0 = (2.0 + phase) * speed * dt;
    // The floor sits on the boundary between the two triangles of its face
    // only at x = y: aim away from it.
    let (x, y) = (0.3 * l, 0.7 * l);
    let (a, b) = if pair {
        let z = 0.5 * l;
        let a = w.add_particle(Vec3::new(x - r - 0.5 * gap0, y, z), Vec3::x() * (0.5 * speed))?;
        let b = w.add_particle(Vec3::new(x + r + 0.5 * gap0, y, z), -Vec3::x() * (0.5 * speed))?;
        (a, Some(b))
    } else {
        (w.add_particle(Vec3::new(x, y, r + gap0), -Vec3::z() * speed)?, None)
    };
    let idx = |w: &World, id: u64| w.particles.id.iter().position(|&i| i == id).expect("particle");
    let gap = |w: &World| match b {
        Some(b) => (w.particles.pos[idx(w, b)] - w.particles.pos[idx(w, a)]).norm() - 2.0 * r,
        None => w.particles.pos[idx(w, a)].z - r,
    };
    let normal_speed = |w: &World| match b {
        Some(b) => (w.particles.vel[idx(w, b)] - w.particles.vel[idx(w, a)]).x,
        None => w.particles.vel[idx(w, a)].z,
    };
    // Hertz contact time at this speed (pair or wall), for the time limit.
    let p = &w.settings.particles;
    let e_p = p.youngs_modulus / (1.0 - p.poissons_ratio.powi(2));
    let (m_eff, r_eff, e_star) = if pair {
        (0.5 * p.mass(), 0.5 * r, 0.5 * e_p)
    } else {
        let e_w = w.settings.walls.youngs_modulus / (1.0 - w.settings.walls.poissons_ratio.powi(2));
        (p.mass(), r, 1.0 / (1.0 / e_p + 1.0 / e_w))
    };
    let t_hertz = 2.8683 * (m_eff * m_eff / (r_eff * e_star * e_star * speed)).powf(0.2);

    let clock = Instant::now();
    let (mut t, mut t0, mut t1) = (0.0, None::<f64>, None::<f64>);
    let (mut g_prev, mut max_overlap, mut steps) = (gap(&w), 0.0f64, 0u64);
    let mut captured = false;
    while t1.is_none() {
        w.evolve(dt)?;
        steps += 1;
        let g = gap(&w);
        max_overlap = max_overlap.max(-g);
        if t0.is_none() && g < 0.0 {
            t0 = Some(t + dt * g_prev / (g_prev - g));
        } else if t0.is_some() && g >= 0.0 {
            t1 = Some(t + dt * g_prev / (g_prev - g));
        }
        g_prev = g;
        t += dt;
        if t0.is_some_and(|t0| t - t0 > 100.0 * t_hertz) {
            captured = true;
            break;
        }
        if t0.is_none() && t > 1000.0 * t_hertz + 10.0 * gap0 / speed {
            return Err(DemError::State(format!("no contact after {t} s: the particle never reached its target")));
        }
    }
    if !captured {
        // A sub-cycled contact that ended inside the step hands the rest of
        // its rebound to the next kick: read the speed in free flight.
        w.evolve(dt)?;
        steps += 1;
    }
    let wall = clock.elapsed().as_secs_f64();
    let e = if captured { 0.0 } else { normal_speed(&w).abs() / speed };
    let json = serde_json::json!({
        "scene": if pair { "pair" } else { "wall" },
        "speed": speed,
        "youngsModulus": w.settings.particles.youngs_modulus,
        "demStep": dt,
        "rayleighTime": w.settings.particles.rayleigh_time(),
        "hertzContactTime": t_hertz,
        "stepsPerContact": t_hertz / dt,
        "restitutionSet": w.settings.contact.restitution,
        "lubricationViscosity": lubrication_viscosity,
        "restitution": e,
        "captured": captured,
        "contactTime": match (t0, t1) { (Some(a), Some(b)) => b - a, _ => f64::NAN },
        "maxOverlapRatio": max_overlap / r,
        "steps": steps,
        "stepsPerSimulatedSecond": 1.0 / dt,
        "wall": wall,
    });
    say!("{json}");
    Ok(())
}

/// The world of `case` as the solver would make it: the settings, gravity
/// and, when the case has a mesh, the patches the settings name (wall,
/// injection, outlet and laminar-switch patches).
fn check(case: &Path) -> Result<World> {
    let dict = Dict::read_file(&case.join("constant").join("demProperties"))?;
    let settings = Settings::from_tree(&dict)?;
    let gravity = rust_dem::config::read_gravity(case)?;
    let mut world = World::new(settings, gravity, case)?;
    if !case.join("constant").join("polyMesh").join("owner").is_file() {
        return Ok(world);
    }
    let mesh = polymesh::read_case_mesh(case)?;
    let names: Vec<String> = mesh.patches.iter().map(|p| p.name.clone()).collect();
    // The solver reads laminarSwitch itself and refuses a patch not in the mesh.
    if let Some(switch) = dict.sub_dict("coupling").and_then(|c| c.sub_dict("laminarSwitch")) {
        let patch: String = switch.value("patch")?;
        if !names.contains(&patch) {
            return Err(DemError::Input(format!(
                "{}: laminarSwitch: patch '{patch}' is not in the mesh; the mesh has patches {}",
                switch.place_of("patch"),
                names.join(", ")
            )));
        }
    }
    world.set_mesh(mesh)?;
    Ok(world)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("version") => {
            say!("rust-dem {} (C ABI {})", env!("CARGO_PKG_VERSION"), rust_dem::ffi::RDEM_ABI_VERSION);
            ExitCode::SUCCESS
        }
        Some("check") if args.len() == 2 => match check(Path::new(&args[1])) {
            Ok(w) => {
                let p = &w.settings.particles;
                say!(
                    "{}: OK. Particles d = {:e} m, Rayleigh time {:e} s, DEM step {:e} s.",
                    w.settings.source.display(),
                    p.diameter,
                    p.rayleigh_time(),
                    w.dem_dt
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("rust-dem check: {e}");
                ExitCode::FAILURE
            }
        },
        Some("mesh") if args.len() == 2 => match polymesh::read_case_mesh(Path::new(&args[1])) {
            Ok(m) => {
                let (lo, hi) = m.bounds;
                say!(
                    "cells {} faces {} points {} volume {:.12e} bounds ({} {} {}) ({} {} {})",
                    m.n_cells(),
                    m.owner.len(),
                    m.points.len(),
                    m.cell_volumes.iter().sum::<f64>(),
                    lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
                );
                let e = m.typical_cell_extent();
                say!("typical cell {} {} {}", e.x, e.y, e.z);
                for p in &m.patches {
                    say!("patch {} {} {} faces", p.name, p.kind, p.size);
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("rust-dem mesh: {e}");
                ExitCode::FAILURE
            }
        },
        Some("run") if args.len() >= 2 => {
            let opts = match parse_run_options(&args[2..]) {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("rust-dem run: {e}");
                    return usage();
                }
            };
            match run(Path::new(&args[1]), opts) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("rust-dem run: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Some("impact") if args.len() >= 2 => {
            let (mut speed, mut pair, mut phase) = (0.39, false, 0.37);
            let mut i = 2;
            while i < args.len() {
                match args[i].as_str() {
                    "--pair" => pair = true,
                    "--speed" => match args.get(i + 1).and_then(|v| v.parse::<f64>().ok()).filter(|v| *v > 0.0 && v.is_finite()) {
                        Some(v) => {
                            speed = v;
                            i += 1;
                        }
                        None => {
                            eprintln!("rust-dem impact: --speed needs a positive speed in m/s");
                            return usage();
                        }
                    },
                    "--phase" => match args.get(i + 1).and_then(|v| v.parse::<f64>().ok()).filter(|v| (0.0..1.0).contains(v)) {
                        Some(v) => {
                            phase = v;
                            i += 1;
                        }
                        None => {
                            eprintln!("rust-dem impact: --phase needs the fraction of a DEM step, in [0, 1), after a step at which the contact starts");
                            return usage();
                        }
                    },
                    other => {
                        eprintln!("rust-dem impact: unknown option '{other}'; allowed: --speed V, --pair, --phase F");
                        return usage();
                    }
                }
                i += 1;
            }
            match impact(Path::new(&args[1]), speed, pair, phase) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("rust-dem impact: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        _ => usage(),
    }
}
