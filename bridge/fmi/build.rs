//! Compiles the C shim for the FMI 2.0 variadic logger callback (src/logger.c).
fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .compile("esaa_fmi_logger");
}
