//! include/esaa_plant.h is what cbindgen makes of the ffi module now: regenerated here and
//! compared byte for byte. `ESAA_BLESS=1` rewrites it instead.

use std::path::Path;

#[test]
fn the_committed_header_is_what_cbindgen_generates() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config =
        cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = crate_dir.join("../include/esaa_plant.h");
    if std::env::var_os("ESAA_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
    }
    // Every FMI 2.0 common and Co-Simulation function the library exports is declared (cbindgen
    // skips functions that a macro generates).
    let text = String::from_utf8(generated.clone()).unwrap();
    let declarations: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_alphabetic()))
        .collect();
    for f in FUNCTIONS {
        let name = format!("fmi2{f}(");
        assert!(
            declarations.iter().any(|l| l.contains(&name)),
            "the header does not declare fmi2{f}"
        );
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/esaa_plant.h differs from the generated header; regenerate it with \
         ESAA_BLESS=1 cargo test -p esaa-plant-fmu --test header"
    );
}

const FUNCTIONS: [&str; 34] = [
    "GetTypesPlatform",
    "GetVersion",
    "SetDebugLogging",
    "Instantiate",
    "FreeInstance",
    "SetupExperiment",
    "EnterInitializationMode",
    "ExitInitializationMode",
    "Terminate",
    "Reset",
    "GetReal",
    "GetInteger",
    "GetBoolean",
    "GetString",
    "SetReal",
    "SetInteger",
    "SetBoolean",
    "SetString",
    "GetFMUstate",
    "SetFMUstate",
    "FreeFMUstate",
    "SerializedFMUstateSize",
    "SerializeFMUstate",
    "DeSerializeFMUstate",
    "GetDirectionalDerivative",
    "SetRealInputDerivatives",
    "GetRealOutputDerivatives",
    "DoStep",
    "CancelStep",
    "GetStatus",
    "GetRealStatus",
    "GetIntegerStatus",
    "GetBooleanStatus",
    "GetStringStatus",
];
