//! The simulation core, the HRV analysis and the ECG synthesiser are pure: nothing under
//! `src/model`, `src/hrv` or `src/ecg` imports ROS, async runtimes, files, clocks, threads, networking or printing. This reads the
//! sources and fails on any such use.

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

/// Every use of a [`FORBIDDEN`] identifier in the shipped (non-test) code of `files`.
fn offences(files: &[std::path::PathBuf]) -> Vec<String> {
    offences_of(files, FORBIDDEN)
}

/// Every use of one of `forbidden` in the shipped (non-test) code of `files`.
fn offences_of(files: &[std::path::PathBuf], forbidden: &[&str]) -> Vec<String> {
    let mut offences = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(file).unwrap();
        // the test modules may use what they like; the shipped code may not
        let shipped = text.split("#[cfg(test)]").next().unwrap_or("");
        for (n, line) in shipped.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in forbidden {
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
    offences
}

/// `src/NAME.rs` and everything under `src/NAME/`.
/// The files of module `name`: `src/NAME.rs` and everything under `src/NAME/` (a module of
/// one file has no directory).
fn module_files(name: &str) -> Vec<std::path::PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![root.join(format!("{name}.rs"))];
    if root.join(name).is_dir() {
        sources(&root.join(name), &mut files);
    }
    files
}

#[test]
fn the_model_module_has_no_io_runtime_or_clock_imports() {
    let files = module_files("model");
    assert!(files.len() >= 8, "found only {files:?}");
    let offences = offences(&files);
    assert!(
        offences.is_empty(),
        "the core must stay pure:\n{}",
        offences.join("\n")
    );
}

/// The HRV analysis is pure the same way: the live node and the offline command feed it beats.
#[test]
fn the_hrv_module_has_no_io_runtime_or_clock_imports() {
    let files = module_files("hrv");
    assert!(files.len() >= 9, "found only {files:?}");
    let offences = offences(&files);
    assert!(
        offences.is_empty(),
        "the HRV analysis must stay pure:\n{}",
        offences.join("\n")
    );
}

/// The DDS, MCAP and async runtimes, which only the adapters may name.
const RUNTIMES: &[&str] = &["ros2_client", "rustdds", "mcap", "tokio"];

/// What the file formats (`wfdb`, `edf`, `waveform_files`) must never name besides
/// [`RUNTIMES`]: every layer above the cores.
const ABOVE_THE_FILE_FORMATS: &[&str] = &[
    "crate::interfaces",
    "crate::ports",
    "crate::record",
    "crate::live_view",
    "crate::config",
    "crate::cohort",
    "crate::ros",
    "crate::replay",
    "crate::batch",
    "crate::hrv_files",
];

/// The layers, bottom up: the pure cores (`model`, `hrv`), the file formats (`wfdb`, then `edf`
/// on its record spec, then `waveform_files` feeding both: encoders and no-clobber writers,
/// beside the cores), the wire types (`interfaces`), the
/// ports every adapter shares (`ports`), the recorder (`record`) and the live view (`live_view`,
/// beside it), the configuration (`config`),
/// the cohort planner (`cohort`), the ROS adapter with its host (`ros`), replay on that host
/// (`replay`). A module may import
/// only from the layers below it: each row lists what its shipped code must never name.
const LAYERS: &[(&str, &[&[&str]])] = &[
    (
        "wfdb",
        &[
            &["crate::edf", "crate::waveform_files"],
            ABOVE_THE_FILE_FORMATS,
            RUNTIMES,
        ],
    ),
    (
        "edf",
        &[&["crate::waveform_files"], ABOVE_THE_FILE_FORMATS, RUNTIMES],
    ),
    ("waveform_files", &[ABOVE_THE_FILE_FORMATS, RUNTIMES]),
    (
        "interfaces",
        &[&[
            "crate::live_view",
            "crate::ports",
            "crate::record",
            "crate::config",
            "crate::ros",
            "crate::replay",
            "crate::batch",
        ]],
    ),
    (
        "ports",
        &[
            &[
                "crate::live_view",
                "crate::record",
                "crate::config",
                "crate::ros",
                "crate::replay",
                "crate::batch",
                "crate::hrv_files",
            ],
            RUNTIMES,
        ],
    ),
    (
        "record",
        &[&[
            "crate::live_view",
            "crate::config",
            "crate::ros",
            "crate::replay",
            "crate::batch",
            "crate::hrv_files",
            // CDR comes from RustDDS's serializer (the bytes DDS puts on the wire); the DDS
            // runtime and ros2-client stay in the adapter.
            "ros2_client",
            "DomainParticipant",
        ]],
    ),
    (
        "live_view",
        &[&[
            "crate::record",
            "crate::config",
            "crate::ros",
            "crate::replay",
            "crate::batch",
            "crate::hrv_files",
            // the live view is a sink beside the recorder, not a DDS participant
            "ros2_client",
            "DomainParticipant",
        ]],
    ),
    (
        "config",
        &[&[
            "crate::ros",
            "crate::replay",
            "crate::batch",
            "crate::hrv_files",
            "rustdds",
            "tokio",
        ]],
    ),
    (
        "cohort",
        &[&[
            "crate::ros",
            "crate::record",
            "crate::replay",
            "crate::batch",
            "ros2_client",
            "rustdds",
            "tokio",
        ]],
    ),
    (
        "ros",
        &[&[
            "crate::record",
            "crate::replay",
            "crate::batch",
            "crate::hrv_files",
        ]],
    ),
    (
        "replay",
        &[&["crate::batch", "crate::hrv_files", "crate::config"]],
    ),
];

#[test]
fn every_layer_imports_only_from_the_layers_below_it() {
    let mut offences = Vec::new();
    for (module, forbidden) in LAYERS {
        let files = module_files(module);
        assert!(files[0].is_file(), "{module}: no {:?}", files[0]);
        offences.extend(offences_of(&files, &forbidden.concat()));
    }
    assert!(
        offences.is_empty(),
        "an import that runs back up the layers:\n{}",
        offences.join("\n")
    );
}

/// The YAML reader is a leaf: the configuration, the `--ros-args` parser and the HRV node's
/// config all read files through it, so it must import none of them.
#[test]
fn the_yaml_input_reader_imports_nothing_of_the_crate() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/config/yaml_input.rs");
    let text = std::fs::read_to_string(&path).unwrap();
    let shipped = text.split("#[cfg(test)]").next().unwrap_or("");
    let imports: Vec<&str> = shipped
        .lines()
        .map(|line| line.split("//").next().unwrap_or(""))
        .filter(|code| code.contains("crate::") || code.contains("super::"))
        .collect();
    assert!(imports.is_empty(), "yaml_input imports {imports:?}");
}

/// The ECG synthesiser is pure the same way: the batch run and a live publisher feed it beats.
#[test]
fn the_ecg_module_has_no_io_runtime_or_clock_imports() {
    let files = module_files("ecg");
    assert!(files.len() >= 7, "found only {files:?}");
    let offences = offences(&files);
    assert!(
        offences.is_empty(),
        "the ECG synthesiser must stay pure:\n{}",
        offences.join("\n")
    );
}
