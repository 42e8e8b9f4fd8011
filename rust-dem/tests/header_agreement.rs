//! The committed C header must be exactly what cbindgen generates from
//! src/ffi.rs with cbindgen.toml: a change to the ABI that is not carried
//! into include/rust_dem.h fails here (and the C++ solver and the C test,
//! which compile against the header, would otherwise drift from the library).

use std::path::Path;

#[test]
fn committed_header_matches_the_rust_abi() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("read cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = crate_dir.join("include/rust_dem.h");
    // RDEM_WRITE_HEADER=1 cargo test --test header_agreement regenerates it
    // (for machines without the cbindgen command).
    if std::env::var_os("RDEM_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write include/rust_dem.h");
    }
    let committed = std::fs::read_to_string(&path).expect("read include/rust_dem.h");
    assert!(
        generated == committed,
        "include/rust_dem.h is out of date with src/ffi.rs; regenerate it with\n  \
         cd rust-dem && cbindgen --config cbindgen.toml --output include/rust_dem.h\n\
         (or RDEM_WRITE_HEADER=1 cargo test --test header_agreement)\n\
         --- generated ---\n{generated}"
    );
}
