//! Links the FMU's shared library with `-z nodelete` (a host may dlclose and dlopen it while
//! instances are alive, as ECOS does: the image then stays mapped) and without debug sections,
//! which zenoh's line tables make 95 MB of a 120 MB library.
fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
        println!("cargo:rustc-cdylib-link-arg=-Wl,--strip-debug");
    }
}
