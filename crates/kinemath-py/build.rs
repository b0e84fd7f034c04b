//! Links numpy's static distributions library (`numpy/random/lib/libnpyrandom.a`, the
//! one numpy ships for compiled code that draws from a `numpy.random.Generator`) when
//! the Python that builds the extension has it, and then sets `cfg(npyrandom)`.
//! Without it the extension still builds; `Rotation.random` then calls the
//! generator's method instead (see `src/random.rs`).

use std::env;
use std::path::PathBuf;
use std::process::Command;

const FIND_LIB: &str =
    "import os, numpy.random as r; print(os.path.join(os.path.dirname(r.__file__), 'lib'))";

fn main() {
    println!("cargo:rustc-check-cfg=cfg(npyrandom)");
    for var in ["KINEMATH_PYTHON", "PYO3_PYTHON", "VIRTUAL_ENV"] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    let python = env::var("KINEMATH_PYTHON")
        .or_else(|_| env::var("PYO3_PYTHON"))
        .or_else(|_| env::var("VIRTUAL_ENV").map(|v| format!("{v}/bin/python")))
        .unwrap_or_else(|_| "python3".into());
    let Ok(found) = Command::new(&python).args(["-c", FIND_LIB]).output() else {
        return;
    };
    if !found.status.success() {
        return;
    }
    let dir = PathBuf::from(String::from_utf8_lossy(&found.stdout).trim());
    if ["libnpyrandom.a", "npyrandom.lib"].iter().any(|f| dir.join(f).is_file()) {
        println!("cargo:rerun-if-changed={}", dir.display());
        println!("cargo:rustc-link-search=native={}", dir.display());
        println!("cargo:rustc-link-lib=static=npyrandom");
        println!("cargo:rustc-cfg=npyrandom");
    }
}
