//! include/esaa_fmu.h and include/esaa_fmu3.h are what cbindgen makes of the functions
//! `export_fmi2!` and `export_fmi3!` export, regenerated here from each macro's table (cbindgen
//! does not expand macros) and compared byte for byte. `ESAA_BLESS=1` rewrites them instead.

use std::path::Path;

/// The exported functions of one version (`prefix` fmi2 or fmi3, the table in `abi`) as plain
/// Rust declarations, each with the doc comment of its generic body: what cbindgen reads.
fn declarations(abi: &str, prefix: &str, plain: &[(&str, &str)]) -> String {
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
    for (name, ret) in plain {
        out += &format!("#[no_mangle]\npub extern \"C\" fn {name}() -> {ret} {{}}\n");
    }
    let table = &abi[abi.find("@functions\n").expect("the macro's table") + 11..];
    for line in table
        .lines()
        .map(str::trim)
        .take_while(|l| l.starts_with(prefix))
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

/// Generates the header of `source` (src/abi.rs or src/abi3.rs) with `config`, checks that it
/// declares every one of `functions`, and compares it with the committed `header`.
fn check(
    source: &str,
    prefix: &str,
    plain: &[(&str, &str)],
    config: &str,
    header: &str,
    functions: &[&str],
) {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let abi = std::fs::read_to_string(crate_dir.join(source)).unwrap();
    let work = tempfile::tempdir().unwrap();
    let rust = work.path().join("fmi.rs");
    std::fs::write(&rust, declarations(&abi, prefix, plain)).unwrap();
    let config = cbindgen::Config::from_file(crate_dir.join(config)).expect("the cbindgen config");
    let bindings = cbindgen::Builder::new()
        .with_src(&rust)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = crate_dir.join("../../include").join(header);
    if std::env::var_os("ESAA_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
    }
    let text = String::from_utf8(generated.clone()).unwrap();
    let declared: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_alphabetic()))
        .collect();
    for f in functions {
        let name = format!("{f}(");
        assert!(
            declared.iter().any(|l| l.contains(&name)),
            "{header} does not declare {f}"
        );
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/{header} differs from the generated header; regenerate it with \
         ESAA_BLESS=1 cargo test -p esaa-fmi-export --test header"
    );
}

#[test]
fn the_committed_fmi2_header_is_what_cbindgen_generates() {
    // Every FMI 2.0 common and Co-Simulation function an FMU must export is declared.
    check(
        "src/abi.rs",
        "fmi2",
        &[
            ("fmi2GetTypesPlatform", "*const c_char"),
            ("fmi2GetVersion", "*const c_char"),
        ],
        "cbindgen.toml",
        "esaa_fmu.h",
        esaa_fmi::library::FUNCTIONS,
    );
}

#[test]
fn the_committed_fmi3_header_is_what_cbindgen_generates() {
    // Every FMI 3.0 common and Co-Simulation function is declared (and the others exported).
    check(
        "src/abi3.rs",
        "fmi3",
        &[("fmi3GetVersion", "*const c_char")],
        "cbindgen3.toml",
        "esaa_fmu3.h",
        esaa_fmi::library::FUNCTIONS3,
    );
}
