//! Links the FMU's shared library with `-z nodelete`: a host may dlclose and dlopen the library
//! while instances are alive (ECOS does between instantiations); the image then stays mapped,
//! so the code and static data those instances point into stay valid.
fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}
