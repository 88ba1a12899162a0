//! The interface package in `msg/` is valid for ROS 2's own parser: rosidl_adapter (what
//! `colcon build` runs on .msg/.srv files) reads every file and finds exactly the fields this
//! crate's parser finds — which the unit tests in `src/interfaces.rs` hold the Rust structs to.
//! So rosidl, the `.msg` files and the Rust mirrors agree.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::process::Command;

use sh_cardio::interfaces::definition::{parse_fields, split_service};

fn our_fields(text: &str) -> Vec<Vec<String>> {
    parse_fields(text)
        .expect("our parser reads the file")
        .into_iter()
        .map(|f| vec![f.type_name, f.name])
        .collect()
}

#[test]
fn rosidl_reads_every_interface_file_with_the_fields_we_mirror() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/msg");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/check_msg_package.py"
    );
    let output = Command::new(process::python())
        .arg(script)
        .arg(root)
        .output()
        .expect("run python");
    assert!(
        output.status.success(),
        "rosidl_adapter rejected the package (or is not installed: pip install -r tests/requirements.txt): {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rosidl: std::collections::BTreeMap<String, Vec<Vec<String>>> =
        serde_json::from_slice(&output.stdout).expect("JSON from the checker");

    let mut expected = std::collections::BTreeMap::new();
    for entry in std::fs::read_dir(format!("{root}/msg")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        expected.insert(name, our_fields(&std::fs::read_to_string(&path).unwrap()));
    }
    for entry in std::fs::read_dir(format!("{root}/srv")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let (request, response) = split_service(&text).unwrap();
        expected.insert(format!("{name}_Request"), our_fields(request));
        expected.insert(format!("{name}_Response"), our_fields(response));
    }
    // Every interface file, as the directories list them (a new one needs no edit here).
    assert!(
        expected.len() >= 7 + 2 * 6,
        "the package's files: {expected:?}"
    );
    assert_eq!(rosidl, expected);
}

/// CMake 3.31 and newer warn that compatibility with CMake < 3.10 will be removed when a
/// project asks for such a version alone; a `min...max` range says the file has been checked
/// against the policies up to `max` and keeps the warning away (and the package building on
/// the CMake releases that drop the old policies), while `min` still admits ROS 2 Humble's.
#[test]
fn the_cmake_file_gives_a_policy_range_up_to_a_current_cmake() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/msg/CMakeLists.txt"))
        .unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("cmake_minimum_required("))
        .expect("a cmake_minimum_required line");
    let versions = line
        .split("VERSION")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .map(str::trim)
        .expect("cmake_minimum_required(VERSION ...)");
    let (min, max) = versions
        .split_once("...")
        .unwrap_or_else(|| panic!("`{line}` gives no min...max range"));
    let parse = |v: &str| -> (u32, u32) {
        let mut parts = v
            .split('.')
            .map(|p| p.parse::<u32>().expect("a version number"));
        (parts.next().unwrap(), parts.next().unwrap_or(0))
    };
    assert!(
        parse(min) <= (3, 8),
        "{line}: Humble's CMake must still be admitted"
    );
    assert!(
        parse(max) >= (3, 10),
        "{line}: the policy maximum must be at least 3.10"
    );
}
