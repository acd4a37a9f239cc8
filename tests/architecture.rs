//! The dependency directions of STYLE.md. The FMI layer is the workspace crate `fmi2-cs`: that it
//! knows nothing of drill strings is a fact of the Cargo dependency graph (read from
//! `Cargo.lock`), and its sources are checked for drill-string words as well. Physics and
//! control are modules of `drillstring`, which depends on the FMI layer for its FMU tables, so
//! for them the direction is checked on the source text.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir` (recursively), with its text.
fn sources(dir: &str) -> Vec<(String, String)> {
    fn walk(p: &Path, out: &mut Vec<(String, String)>) {
        for e in std::fs::read_dir(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push((
                    p.display().to_string(),
                    std::fs::read_to_string(&p).unwrap(),
                ));
            }
        }
    }
    let mut out = Vec::new();
    walk(&root().join(dir), &mut out);
    assert!(!out.is_empty(), "no sources in {dir}");
    out
}

/// The dependency graph of `Cargo.lock`: package name → names of its dependencies.
fn lock_graph() -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(root().join("Cargo.lock")).unwrap();
    let mut graph = BTreeMap::new();
    for block in text.split("[[package]]").skip(1) {
        let mut name = None;
        let mut deps = Vec::new();
        let mut in_deps = false;
        for line in block.lines().map(str::trim) {
            if let Some(n) = line.strip_prefix("name = ") {
                name = Some(n.trim_matches('"').to_string());
            } else if line.starts_with("dependencies = [") {
                in_deps = true;
            } else if in_deps && line == "]" {
                in_deps = false;
            } else if in_deps {
                // `"name"` or `"name version"` (when several versions are locked)
                let d = line.trim_end_matches(',').trim_matches('"');
                deps.push(d.split(' ').next().unwrap().to_string());
            }
        }
        let name = name.expect("every locked package has a name");
        graph.entry(name).or_insert_with(Vec::new).extend(deps);
    }
    graph
}

/// Every package `pkg` depends on, directly or not.
fn closure(graph: &BTreeMap<String, Vec<String>>, pkg: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![pkg.to_string()];
    while let Some(p) = todo.pop() {
        for d in graph
            .get(&p)
            .unwrap_or_else(|| panic!("{p} not in Cargo.lock"))
        {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn fmi_layer_depends_on_no_drill_string_crate() {
    let graph = lock_graph();
    // the layer, and its example FMU (which needs nothing else to be shipped)
    for pkg in ["fmi2-cs", "first-order-lag"] {
        let deps = closure(&graph, pkg);
        for drill in [
            "drillstring",
            "fmu-plant",
            "fmu-controller",
            "fmu_build",
            "drillsim-runner",
        ] {
            assert!(graph.contains_key(drill), "{drill} not in Cargo.lock");
            assert!(!deps.contains(drill), "{pkg} depends on {drill}");
        }
    }
    // the direct dependencies, as a list: a new one is a decision, not an accident
    let direct: BTreeSet<&str> = graph["fmi2-cs"].iter().map(String::as_str).collect();
    assert_eq!(
        direct,
        BTreeSet::from(["fmi-sys", "quick-xml", "sha2", "state-io"])
    );
    assert!(graph["state-io"].is_empty(), "state-io depends on nothing");
    // and the drill-string library reaches the layer only as a dependency
    assert!(closure(&graph, "drillstring").contains("fmi2-cs"));
}

#[test]
fn fmi_layer_sources_know_nothing_of_drill_strings() {
    for dir in ["fmi2-cs", "state-io"] {
        for (path, text) in sources(dir) {
            for word in [
                "drill", "plant", "control", "omega", "torque", "geometry", "WoB",
            ] {
                let hit = text
                    .lines()
                    .any(|l| l.to_lowercase().contains(&word.to_lowercase()));
                assert!(!hit, "{path} mentions '{word}'");
            }
        }
    }
}

#[test]
fn physics_and_control_know_nothing_of_fmi() {
    for dir in ["src/plant", "src/control"] {
        for (path, text) in sources(dir) {
            for word in ["fmi2", "fmi_sys", "crate::fmus"] {
                assert!(!text.contains(word), "{path} mentions '{word}'");
            }
        }
    }
}

/// Control knows no plant, and its blocks (and their unit tests) not the composite controller
/// built of them: the closed loops are in the harness crate and tests/.
#[test]
fn control_knows_no_plant_and_its_blocks_not_the_composite_controller() {
    for (path, text) in sources("src/control") {
        assert!(!text.contains("crate::plant"), "{path} imports the plant");
        let composite = Path::new(&path)
            .components()
            .any(|c| c.as_os_str().to_string_lossy().starts_with("controller"));
        if !composite {
            for word in ["controller::", "super::controller"] {
                assert!(!text.contains(word), "{path} mentions '{word}'");
            }
        }
    }
}
