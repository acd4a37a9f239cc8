//! The dependency directions of STYLE.md, checked on the source text: the FMI layer knows
//! nothing of drill strings, and physics/control know nothing of FMI.

use std::path::Path;

fn sources(dir: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    for e in std::fs::read_dir(&root).unwrap_or_else(|e| panic!("{}: {e}", root.display())) {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "rs") {
            out.push((
                p.display().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            ));
        }
    }
    assert!(!out.is_empty(), "no sources in {dir}");
    out
}

#[test]
fn fmi_layer_knows_nothing_of_drill_strings() {
    for (path, text) in sources("src/fmi2") {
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
