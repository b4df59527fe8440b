//! The `sppm` binary from a test: run it, name a bundled scene on its command line, read what
//! it said.

use std::process::{Command, Output};

/// `sppm ARGS`, run to its end.
pub fn sppm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sppm"))
        .args(args)
        .output()
        .expect("sppm runs")
}

/// The bundled scene `name`'s scene.gltf as a command-line argument.
pub fn scene_arg(name: &str) -> String {
    super::scene_path(name)
        .join("scene.gltf")
        .display()
        .to_string()
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}
