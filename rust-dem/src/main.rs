//! `rust-dem`: the command line of the DEM library.
//!
//!     rust-dem check CASE     validate CASE/constant/demProperties (and constant/g)
//!     rust-dem version        print the library and ABI versions

use rust_dem::World;
use std::path::Path;
use std::process::ExitCode;

fn usage() -> ExitCode {
    eprintln!("usage: rust-dem check CASE | rust-dem version");
    ExitCode::from(2)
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
        _ => usage(),
    }
}
