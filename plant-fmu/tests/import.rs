//! The importer's refusals of an FMU that unpacks but cannot be run, with real binaries: a
//! library without the FMI functions, and the plant's own library under a description of
//! another GUID. (Archive-level refusals are esaa-fmi's own tests.)
// The shared test module drives the C ABI directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]
use esaa_fmi::library::LoadError;
use esaa_fmi::{FmiError, Fmu, Instance};
use std::io::Write;
use std::path::{Path, PathBuf};

mod common;

/// An FMU of `description` with `binary` as its linux64 library, written to `dir/name`.
fn fmu(dir: &Path, name: &str, description: &str, binary: &Path) -> PathBuf {
    let path = dir.join(name);
    let mut w = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    w.start_file("modelDescription.xml", opts).unwrap();
    w.write_all(description.as_bytes()).unwrap();
    w.start_file("binaries/linux64/esaa_plant.so", opts)
        .unwrap();
    w.write_all(&std::fs::read(binary).unwrap()).unwrap();
    w.finish().unwrap();
    path
}

/// A shared library this process has loaded (the C library): real, and without FMI functions.
fn some_shared_library() -> PathBuf {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    maps.lines()
        .filter_map(|l| l.split_whitespace().nth(5))
        .find(|p| p.contains("libc.so") || p.contains("libc-"))
        .map(PathBuf::from)
        .expect("the C library is mapped")
}

#[cfg(target_os = "linux")]
#[test]
fn a_binary_without_the_fmi_functions_is_refused_naming_the_first_missing() {
    let dir = tempfile::tempdir().unwrap();
    let path = fmu(
        dir.path(),
        "no-symbols.fmu",
        &esaa_plant::description::model_description(10),
        &some_shared_library(),
    );
    let fmu = Fmu::open(&path).unwrap();
    match Instance::new(&fmu, "p") {
        Err(FmiError::Load(LoadError::Missing { function, .. })) => {
            assert_eq!(function, "fmi2GetTypesPlatform")
        }
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("a library without FMI functions was instantiated"),
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_description_of_another_guid_is_refused_with_the_fmus_reason() {
    let dir = tempfile::tempdir().unwrap();
    let guid = esaa_plant::description::guid(10);
    let other = esaa_plant::description::model_description(10).replace(&guid, "{not-this-one}");
    let path = fmu(dir.path(), "guid.fmu", &other, &common::library());
    let fmu = Fmu::open(&path).unwrap();
    match Instance::new(&fmu, "p") {
        Err(e @ FmiError::Call { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("fmi2Instantiate") && text.contains("GUID"),
                "{text}"
            );
        }
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("an instance of another GUID"),
    }
}
