//! SPIR-V of every pass, compiled from `shaders/*.comp` by build.rs (`ALL`), and of the test-only
//! kernels in `shaders/tests/*.comp` (`TEST_SHADERS`, used by the tests, never by the renderer).
include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
