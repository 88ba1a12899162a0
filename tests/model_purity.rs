//! The simulation core is pure: nothing under `src/model` imports ROS, async runtimes, files,
//! clocks, threads, networking or printing. This reads the sources and fails on any such use.

use std::path::Path;

/// Identifiers that would tie the core to I/O or a runtime.
const FORBIDDEN: &[&str] = &[
    "ros2_client",
    "rustdds",
    "tokio",
    "mcap",
    "futures",
    "rayon",
    "std::fs",
    "std::io",
    "std::net",
    "std::thread",
    "std::time",
    "std::env",
    "std::process",
    "Instant",
    "SystemTime",
    "println!",
    "eprintln!",
    "print!",
    "File::",
    "log::",
    "indicatif",
    // nor the adapters above it: the layers only ever import downwards
    "crate::ros",
    "crate::record",
    "crate::config",
    "crate::batch",
    "crate::replay",
    "crate::plot",
    "crate::interfaces",
];

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_model_module_has_no_io_runtime_or_clock_imports() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![root.join("model.rs")];
    sources(&root.join("model"), &mut files);
    assert!(files.len() >= 8, "found only {files:?}");
    let mut offences = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        // the test modules may use what they like; the shipped code may not
        let shipped = text.split("#[cfg(test)]").next().unwrap_or("");
        for (n, line) in shipped.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in FORBIDDEN {
                if code.contains(word) {
                    offences.push(format!(
                        "{}:{}: `{word}` in `{}`",
                        file.display(),
                        n + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(
        offences.is_empty(),
        "the core must stay pure:\n{}",
        offences.join("\n")
    );
}
