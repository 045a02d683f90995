//! include/esaa_fmu.h is what cbindgen makes of the functions `export_fmi2!` exports, regenerated
//! here from the macro's table (cbindgen does not expand macros) and compared byte for byte.
//! `ESAA_BLESS=1` rewrites it instead.

use std::path::Path;

/// The exported functions as plain Rust declarations, each with the doc comment of its generic
/// body in src/abi.rs: what cbindgen reads.
fn declarations(abi: &str) -> String {
    let doc = |name: &str| -> String {
        let Some(at) = abi.find(&format!("pub unsafe fn {name}<M: Model>(")) else {
            return String::new();
        };
        let mut lines: Vec<&str> = abi[..at]
            .lines()
            .rev()
            .take_while(|l| l.starts_with("///"))
            .collect();
        lines.reverse();
        lines.iter().map(|l| format!("{l}\n")).collect()
    };
    let mut out = String::new();
    for (name, ret) in [
        ("fmi2GetTypesPlatform", "*const c_char"),
        ("fmi2GetVersion", "*const c_char"),
    ] {
        out += &format!("#[no_mangle]\npub extern \"C\" fn {name}() -> {ret} {{}}\n");
    }
    let table = &abi[abi.find("@functions\n").expect("the macro's table") + 11..];
    for line in table
        .lines()
        .map(str::trim)
        .take_while(|l| l.starts_with("fmi2"))
    {
        let name = &line[..line.find('(').expect("a signature")];
        let signature = line.trim_end_matches(';').replace(" -> ()", "");
        out += &format!(
            "{}#[no_mangle]\npub unsafe extern \"C\" fn {signature} {{}}\n",
            doc(name)
        );
    }
    out
}

#[test]
fn the_committed_header_is_what_cbindgen_generates() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let abi = std::fs::read_to_string(crate_dir.join("src/abi.rs")).unwrap();
    let work = tempfile::tempdir().unwrap();
    let source = work.path().join("fmi2.rs");
    std::fs::write(&source, declarations(&abi)).unwrap();
    let config =
        cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_src(&source)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = crate_dir.join("../../include/esaa_fmu.h");
    if std::env::var_os("ESAA_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
    }
    // Every FMI 2.0 common and Co-Simulation function an FMU must export is declared.
    let text = String::from_utf8(generated.clone()).unwrap();
    let declared: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_alphabetic()))
        .collect();
    for f in esaa_fmi::library::FUNCTIONS {
        let name = format!("{f}(");
        assert!(
            declared.iter().any(|l| l.contains(&name)),
            "the header does not declare {f}"
        );
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/esaa_fmu.h differs from the generated header; regenerate it with \
         ESAA_BLESS=1 cargo test -p esaa-fmi-export --test header"
    );
}
