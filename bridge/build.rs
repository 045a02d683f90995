//! Compiles the C shim for the FMI 2.0 variadic logger callback (src/fmi/logger.c).
fn main() {
    println!("cargo:rerun-if-changed=src/fmi/logger.c");
    cc::Build::new()
        .file("src/fmi/logger.c")
        .warnings(true)
        .compile("esaa_fmi_logger");
}
