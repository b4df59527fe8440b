//! SPIR-V of every pass, compiled from `shaders/*.comp` by build.rs.
include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
