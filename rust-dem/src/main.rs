//! `rust-dem`: the command line of the DEM library.
//!
//!     rust-dem check CASE     validate CASE/constant/demProperties (and constant/g)
//!     rust-dem run CASE [--end T] [--step DT] [--write W] [--threads N]
//!                             DEM-only run on the case's mesh (constant/polyMesh),
//!                             in a quiescent fluid (constant/transportProperties)
//!     rust-dem mesh CASE      summary of the mesh as the DEM reads it
//!     rust-dem version        print the library and ABI versions
//!
//! `run` takes its times from system/controlDict (startTime, endTime, deltaT
//! as the outer step, writeInterval) unless given on the command line, writes
//! `<time>/dem/{state.json,particles.vtk}` and `postProcessing/dem/<start>/dem.dat`,
//! and restarts from `<startTime>/dem/state.json` when it exists.

use rust_dem::dict::Dict;
use rust_dem::error::{DemError, Result};
use rust_dem::io::{self, TimeSeries};
use rust_dem::{World, polymesh};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

fn usage() -> ExitCode {
    eprintln!(
        "usage: rust-dem check CASE\n       rust-dem run CASE [--end T] [--step DT] [--write W] [--threads N]\n       rust-dem version"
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

fn run(case: &Path, opts: RunOptions) -> Result<()> {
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
    let n_cells = world.mesh().map_or(0, |m| m.n_cells());
    let forces = world.settings.coupling.forces;
    let transport = case.join("constant").join("transportProperties");
    let (rho, nu) = match Dict::read_file(&transport) {
        Ok(d) => (d.scalar("rho")?, d.scalar("nu")?),
        Err(e) if forces.drag || forces.pressure_gradient || forces.lift => {
            return Err(DemError::Input(format!(
                "{e}\n(fluid forces are on in 'coupling/forces': the DEM-only run needs rho and nu there, or set 'forces ();')"
            )));
        }
        Err(_) => (1.0, 1e-6),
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
    let get = |k: &str| control.as_ref().and_then(|d| d.scalar(k).ok());
    let start = get("startTime").unwrap_or(0.0);
    let end = opts.end.or_else(|| get("endTime")).ok_or_else(|| DemError::Input("no end time: give --end T or set endTime in system/controlDict".into()))?;
    let step = opts.step.or_else(|| get("deltaT")).unwrap_or(50.0 * world.dem_dt);
    let write = opts.write.or_else(|| get("writeInterval")).unwrap_or(end - start);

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
    let mut series = TimeSeries::open(case, &start_name)?;
    eprintln!(
        "rust-dem run: {} from t = {start} to {end} s, step {step} s ({} DEM sub-steps of at most {:e} s), writing every {write} s; {} particles",
        case.display(),
        (step / world.dem_dt).ceil(),
        world.dem_dt,
        world.particles.len()
    );

    let clock = Instant::now();
    let mut last_report = 0.0;
    let mut particle_steps = 0.0f64;
    let mut next_write = start + write;
    while world.time < end - 1e-9 * step {
        let dt = step.min(end - world.time);
        world.evolve(dt)?;
        particle_steps += world.particles.len() as f64 * world.stats.substeps as f64;
        series.append(&world)?;
        if world.time >= next_write - 1e-9 * step || world.time >= end - 1e-9 * step {
            let dir: PathBuf = case.join(time_name(world.time)).join("dem");
            io::write_state(&world, &dir)?;
            next_write += write;
        }
        let wall = clock.elapsed().as_secs_f64();
        if wall - last_report >= 2.0 {
            last_report = wall;
            eprintln!(
                "  t = {:.6} of {end} s, particles {}, contacts {}, max overlap/r {:.3}, {:.2} M particle-steps/s",
                world.time,
                world.particles.len(),
                world.stats.contacts,
                world.stats.max_overlap_ratio,
                particle_steps / wall / 1e6
            );
        }
    }
    let wall = clock.elapsed().as_secs_f64();
    println!(
        "rust-dem run: done, t = {} s, {} particles, {:.3} s wall, {:.3e} particle-steps, {:.3} M particle-steps/s, {} neighbour-list builds",
        world.time,
        world.particles.len(),
        wall,
        particle_steps,
        particle_steps / wall.max(1e-9) / 1e6,
        world.contacts.builds
    );
    let t = world.timers;
    let total = (t.neighbour_list + t.forces + t.integrate + t.locate + t.coupling + t.insertion).max(1e-12);
    println!(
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

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("version") => {
            println!("rust-dem {} (C ABI {})", env!("CARGO_PKG_VERSION"), rust_dem::ffi::RDEM_ABI_VERSION);
            ExitCode::SUCCESS
        }
        Some("check") if args.len() == 2 => match World::from_case(Path::new(&args[1])) {
            Ok(w) => {
                let p = &w.settings.particles;
                println!(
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
                println!(
                    "cells {} faces {} points {} volume {:.12e} bounds ({} {} {}) ({} {} {})",
                    m.n_cells(),
                    m.owner.len(),
                    m.points.len(),
                    m.cell_volumes.iter().sum::<f64>(),
                    lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
                );
                for p in &m.patches {
                    println!("patch {} {} {} faces", p.name, p.kind, p.size);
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
        _ => usage(),
    }
}
