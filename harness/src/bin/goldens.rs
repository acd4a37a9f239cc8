//! `make goldens`: rewrites the golden model states (`tests/golden/`) and the api_sequence
//! regression corpus (`fuzz/regressions/api_sequence/`) of the workspace (`harness::golden`).
//! For an intended change of behaviour or of the state layout (then with a new
//! tag/version), or a new case; `git diff` shows what changed.

use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the harness is a workspace member");
    match harness::golden::write_all(root) {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
        }
        Err(e) => {
            eprintln!("goldens: {e}");
            std::process::exit(1);
        }
    }
}
