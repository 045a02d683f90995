//! Parses each description given, and a few hostile ones made here, with esaa-fmi's parser and
//! with fmi-schema; prints what each made of it (or its error) and the median parse time.
//! Usage: fmi-schema-compare FILE.xml...
use std::time::{Duration, Instant};

fn ours(xml: &str) -> Result<String, String> {
    esaa_fmi::ModelDescription::parse(xml).map(|d| {
        format!(
            "FMI {}, {} scalars",
            d.fmi_version,
            d.model_variables.variables.len()
        )
    })
}

fn theirs(xml: &str) -> Result<String, String> {
    use fmi_schema::traits::FmiModelDescription;
    let min: fmi_schema::minimal::MinModelDescription =
        fmi_schema::deserialize(xml).map_err(|e| e.to_string())?;
    if min.fmi_version.starts_with("3.") {
        let md: fmi_schema::fmi3::Fmi3ModelDescription =
            fmi_schema::deserialize(xml).map_err(|e| e.to_string())?;
        Ok(format!(
            "FMI {}, {} variables",
            md.version_string(),
            md.model_variables.len()
        ))
    } else {
        let md: fmi_schema::fmi2::Fmi2ModelDescription =
            fmi_schema::deserialize(xml).map_err(|e| e.to_string())?;
        Ok(format!(
            "FMI {}, {} variables",
            md.version_string(),
            md.model_variables.variables.len()
        ))
    }
}

/// The median of `runs` parses, each run bounded to about a second in all.
fn time(parse: fn(&str) -> Result<String, String>, xml: &str) -> Duration {
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 5 || (times.len() < 200 && start.elapsed() < Duration::from_secs(1)) {
        let t = Instant::now();
        let _ = std::hint::black_box(parse(xml));
        times.push(t.elapsed());
    }
    times.sort();
    times[times.len() / 2]
}

fn line(result: Result<String, String>) -> String {
    let mut s = match result {
        Ok(s) => format!("ok: {s}"),
        Err(e) => format!("error: {e}"),
    };
    s.truncate(160);
    s.replace('\n', " ")
}

fn report(name: &str, xml: &str, timed: bool) {
    println!("{name} ({} bytes)", xml.len());
    for (who, parse) in [("esaa-fmi", ours as fn(&str) -> _), ("fmi-schema", theirs)] {
        let t = if timed {
            format!(" [{:.1?}]", time(parse, xml))
        } else {
            String::new()
        };
        println!("  {who:10} {}{t}", line(parse(xml)));
    }
}

const HEAD2: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{x}">
<CoSimulation modelIdentifier="m"/>
<ModelVariables>"#;
const HEAD3: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{x}">
<CoSimulation modelIdentifier="m"/>
<ModelVariables>"#;
const TAIL: &str = "</ModelVariables>\n<ModelStructure/>\n</fmiModelDescription>";

fn hostile() -> Vec<(&'static str, String)> {
    let laughs = {
        let mut dtd = String::from("<!DOCTYPE fmiModelDescription [<!ENTITY l0 \"lol\">");
        for i in 1..10 {
            let prev = format!("&l{};", i - 1).repeat(10);
            dtd.push_str(&format!("<!ENTITY l{i} \"{prev}\">"));
        }
        dtd.push(']');
        dtd.push('>');
        HEAD2.replacen(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\"",
            &format!("{dtd}<fmiModelDescription fmiVersion=\"2.0\" modelName=\"&l9;\""),
            1,
        ) + TAIL
    };
    let nested = HEAD2.to_string()
        + &"<ScalarVariable name=\"a\" valueReference=\"1\"><Real/>".to_string()
        + "<Annotations>"
        + &"<Tool name=\"t\">".repeat(100_000)
        + &"</Tool>".repeat(100_000)
        + "</Annotations></ScalarVariable>"
        + TAIL;
    vec![
        ("billion laughs (entities 10^9 characters deep)", laughs),
        ("an FMI 3.0 array of 10^12 elements", format!(
            "{HEAD3}<Float64 name=\"a\" valueReference=\"1\" causality=\"output\"><Dimension start=\"1000000000000\"/></Float64>{TAIL}")),
        ("a Dimension naming a variable that is not there", format!(
            "{HEAD3}<Float64 name=\"a\" valueReference=\"1\" causality=\"output\"><Dimension valueReference=\"99\"/></Float64>{TAIL}")),
        ("a valueReference that is not a number", format!(
            "{HEAD2}<ScalarVariable name=\"a\" valueReference=\"x\"><Real/></ScalarVariable>{TAIL}")),
        ("a valueReference of 2^32", format!(
            "{HEAD2}<ScalarVariable name=\"a\" valueReference=\"4294967296\"><Real/></ScalarVariable>{TAIL}")),
        ("an unknown causality", format!(
            "{HEAD2}<ScalarVariable name=\"a\" valueReference=\"1\" causality=\"sideways\"><Real/></ScalarVariable>{TAIL}")),
        ("a variable without a type", format!(
            "{HEAD2}<ScalarVariable name=\"a\" valueReference=\"1\"/>{TAIL}")),
        ("an attribute the standard does not define", format!(
            "{HEAD2}<ScalarVariable name=\"a\" valueReference=\"1\" vendorHint=\"x\"><Real/></ScalarVariable>{TAIL}")),
        ("100 000 nested Annotations elements", nested),
        ("truncated", HEAD2.to_string() + "<ScalarVariable name=\"a\" valueRef"),
    ]
}

fn main() {
    for path in std::env::args().skip(1) {
        match std::fs::read_to_string(&path) {
            Ok(xml) => report(&path, &xml, true),
            Err(e) => println!("{path}: {e}"),
        }
    }
    for (name, xml) in hostile() {
        // The deep nesting can overflow a recursive parser's stack: each case in a thread of
        // the default 8 MiB main-thread stack, so that a crash is reported, not fatal.
        let handle = std::thread::Builder::new()
            .stack_size(8 << 20)
            .spawn(move || report(name, &xml, false))
            .expect("a thread");
        if handle.join().is_err() {
            println!("  (a parser panicked)");
        }
    }
}
