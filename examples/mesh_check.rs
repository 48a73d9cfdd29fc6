//! Prints the checkMesh-like report of a case's mesh: `cargo run --example mesh_check -- <case>`.

use std::path::PathBuf;

use coarsefoam::mesh::{Geometry, check, read_polymesh};

fn main() {
    let case = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    match read_polymesh(&case.join("constant/polyMesh")) {
        Ok(mesh) => {
            let r = check(&mesh, &Geometry::new(&mesh));
            print!("{r}");
            std::process::exit(if r.ok() { 0 } else { 1 });
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
}
