//! Packaging tool: builds the FMU cdylibs in release mode for Linux (the host) and for
//! Windows (`x86_64-pc-windows-gnu`, cross-compiled with MinGW-w64) and writes
//! `target/fmu/<id>.fmu` (modelDescription.xml, binaries/linux64/<id>.so,
//! binaries/win64/<id>.dll, documentation/index.html and, for the drill-string FMUs,
//! documentation/design.md, the design document the page cites), the two drill-string FMUs
//! and the example of the FMI layer (`FirstOrderLag`, fmi2-cs/examples/first_order_lag).
//! The FMI 3.0 FMUs of the two drill-string models are built from their own cdylibs
//! (`fmus/fmi3/<id>`, the same model type under `export_fmi3!`) and written to
//! `target/fmu/fmi3/<id>.fmu` (FMI 3.0 modelDescription.xml, binaries/x86_64-linux/<id>.so,
//! the same documentation).
//! Also writes or checks the golden modelDescription files under `modelDescription/` (FMI 3.0:
//! `modelDescription/fmi3/`).
//!
//! Usage:
//!   fmu_build                 build both FMUs
//!   fmu_build --xml-only      only (re)write modelDescription/<id>.xml
//!   fmu_build --check-xml     fail if modelDescription/<id>.xml is stale
//!   fmu_build --readme        rewrite the generated tables of README.md, fmi2-cs/README.md
//!   fmu_build --readme --check  fail if they are stale
//!
//! The archive is byte-identical for identical input: fixed entry order, fixed timestamps and
//! permissions, no host-dependent metadata.

use drillstring::fmi2::{docs, fmi3, state_machine, xml, Fmi2Model};
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use FirstOrderLag::Lag;

/// The design document the documentation pages and variable descriptions cite.
const DESIGN: &str = include_str!("../../docs/design.md");

struct Fmu {
    id: &'static str,
    package: &'static str,
    xml: String,
    /// the FMI 3.0 cdylib of the same model and its modelDescription, if it has one
    fmi3: Option<(&'static str, String)>,
    doc: String,
    /// ships docs/design.md, which its documentation page and variable descriptions cite
    design: bool,
}

/// An FMU's files, or why its variable table cannot be written as a modelDescription.
fn fmu<M: Fmi2Model>(
    package: &'static str,
    fmi3_package: Option<&'static str>,
    design: bool,
) -> Result<Fmu, String> {
    let fmi3 = match fmi3_package {
        Some(p) => Some((p, xml::model_description_fmi3::<M>()?)),
        None => None,
    };
    Ok(Fmu {
        id: M::MODEL_IDENTIFIER,
        package,
        xml: xml::model_description::<M>()?,
        fmi3,
        doc: documentation::<M>(design),
        design,
    })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// documentation/index.html: the equations fragment of the model and a table of every
/// variable generated from the same declaration as the XML; with `design`, a note on the
/// design document's references.
fn documentation<M: Fmi2Model>(design: bool) -> String {
    let mut rows = String::new();
    for (vr, r) in docs::variable_rows::<M>().iter().enumerate() {
        rows.push_str(&format!("<tr><td>{vr}</td>"));
        for (i, cell) in r.iter().enumerate() {
            let c = esc(cell);
            rows.push_str(&if i == 0 {
                format!("<td><code>{c}</code></td>")
            } else {
                format!("<td>{c}</td>")
            });
        }
        rows.push_str("</tr>\n");
    }
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title>\
         <style>body{{font-family:sans-serif;max-width:70em}}td,th{{padding:2px 8px;\
         border-bottom:1px solid #ddd;text-align:left}}</style></head><body>\n\
         <h1>{id}</h1>\n<p>{desc}</p>\n{refs}{body}\n\
         <h2>Variables</h2>\n<table>\n<tr><th>vr</th>\
         <th>name</th><th>causality</th><th>type</th><th>start</th>\
         <th>unit (display)</th><th>range</th><th>description</th></tr>\n{rows}</table>\n\
         <p>FMI 2.0 and FMI 3.0 co-simulation (one model, two FMUs); GUID and \
         instantiationToken <code>{guid}</code>.</p>\n</body></html>\n",
        id = M::MODEL_IDENTIFIER,
        desc = esc(M::DESCRIPTION),
        refs = if design { DESIGN_REFS } else { "" },
        body = M::documentation(),
        guid = xml::guid::<M>(),
    )
}

const DESIGN_REFS: &str = "<p>References \"design §n.m\" and equation numbers \"(n.k)\" are \
     to the sections of <a href=\"design.md\">design.md</a> in this folder \
     (<code>docs/design.md</code> of the source repository).</p>\n";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

/// The Rust target of the Windows binaries.
const WIN64_TARGET: &str = "x86_64-pc-windows-gnu";

fn package(f: &Fmu, so: &Path, dll: &Path, out: &Path) -> Result<(), String> {
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    let (linux, windows) = (read(so)?, read(dll)?);
    let file = std::fs::File::create(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut entries: Vec<(String, &[u8])> = vec![
        ("modelDescription.xml".into(), f.xml.as_bytes()),
        (format!("binaries/linux64/{}.so", f.id), &linux),
        (format!("binaries/win64/{}.dll", f.id), &windows),
        ("documentation/index.html".into(), f.doc.as_bytes()),
    ];
    if f.design {
        entries.push(("documentation/design.md".into(), DESIGN.as_bytes()));
    }
    for (name, data) in entries {
        z.start_file(name, opts).map_err(|e| e.to_string())?;
        z.write_all(data).map_err(|e| e.to_string())?;
    }
    z.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// The FMI 3.0 FMU: its modelDescription, the host's library under FMI 3.0's platform name,
/// the same documentation as the FMI 2.0 FMU.
fn package_fmi3(f: &Fmu, xml3: &str, so: &Path, out: &Path) -> Result<(), String> {
    let linux = std::fs::read(so).map_err(|e| format!("{}: {e}", so.display()))?;
    let file = std::fs::File::create(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut entries: Vec<(String, &[u8])> = vec![
        ("modelDescription.xml".into(), xml3.as_bytes()),
        (format!("binaries/x86_64-linux/{}.so", f.id), &linux),
        ("documentation/index.html".into(), f.doc.as_bytes()),
    ];
    if f.design {
        entries.push(("documentation/design.md".into(), DESIGN.as_bytes()));
    }
    for (name, data) in entries {
        z.start_file(name, opts).map_err(|e| e.to_string())?;
        z.write_all(data).map_err(|e| e.to_string())?;
    }
    z.finish().map_err(|e| e.to_string())?;
    Ok(())
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fmus = [
        fmu::<PlantFmu>("fmu-plant", Some("fmu-plant-fmi3"), true)?,
        fmu::<ControllerFmu>("fmu-controller", Some("fmu-controller-fmi3"), true)?,
        fmu::<Lag>("first-order-lag", None, false)?,
    ];
    let md_dir = root().join("modelDescription");
    if args.iter().any(|a| a == "--readme") {
        return update_readme(args.iter().any(|a| a == "--check"));
    }
    if args.iter().any(|a| a == "--check-xml") {
        let all = fmus
            .iter()
            .map(|f| (md_dir.join(format!("{}.xml", f.id)), &f.xml));
        let fmi3 = fmus.iter().filter_map(|f| {
            let (_, x) = f.fmi3.as_ref()?;
            Some((md_dir.join("fmi3").join(format!("{}.xml", f.id)), x))
        });
        for (path, xml) in all.chain(fmi3) {
            let golden = std::fs::read_to_string(&path).unwrap_or_default();
            if golden != *xml {
                return Err(format!(
                    "{} is stale: run `cargo run -p fmu_build -- --xml-only` and commit it",
                    path.display()
                ));
            }
        }
        println!("modelDescription files are up to date");
        return Ok(());
    }
    std::fs::create_dir_all(&md_dir).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(md_dir.join("fmi3")).map_err(|e| e.to_string())?;
    for f in &fmus {
        std::fs::write(md_dir.join(format!("{}.xml", f.id)), &f.xml).map_err(|e| e.to_string())?;
        if let Some((_, x)) = &f.fmi3 {
            std::fs::write(md_dir.join("fmi3").join(format!("{}.xml", f.id)), x)
                .map_err(|e| e.to_string())?;
        }
    }
    if args.iter().any(|a| a == "--xml-only") {
        return Ok(());
    }
    // the host's build, then the Windows one (linker and bindgen set-up: Makefile and
    // .cargo/config.toml)
    for target in [None, Some(WIN64_TARGET)] {
        let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cmd.current_dir(root())
            .args(["build", "--release", "--locked"]);
        if let Some(t) = target {
            cmd.args(["--target", t]);
        }
        for f in &fmus {
            cmd.args(["-p", f.package]);
            // the FMI 3.0 libraries: the host's only (x86_64-linux)
            if let (None, Some((p, _))) = (target, &f.fmi3) {
                cmd.args(["-p", p]);
            }
        }
        let status = cmd.status().map_err(|e| format!("cargo: {e}"))?;
        if !status.success() {
            return Err(format!(
                "cargo build of the FMU libraries for {} failed",
                target.unwrap_or("the host")
            ));
        }
    }
    let out_dir = target_dir().join("fmu");
    std::fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    for f in &fmus {
        let so = target_dir().join("release").join(format!("lib{}.so", f.id));
        let dll = target_dir()
            .join(WIN64_TARGET)
            .join("release")
            .join(format!("{}.dll", f.id));
        let out = out_dir.join(format!("{}.fmu", f.id));
        package(f, &so, &dll, &out)?;
        println!("wrote {}", out.display());
        if let Some((_, xml3)) = &f.fmi3 {
            std::fs::create_dir_all(out_dir.join("fmi3")).map_err(|e| e.to_string())?;
            let so = target_dir()
                .join("release")
                .join(format!("lib{}_fmi3.so", f.id));
            let out = out_dir.join("fmi3").join(format!("{}.fmu", f.id));
            package_fmi3(f, xml3, &so, &out)?;
            println!("wrote {}", out.display());
        }
    }
    Ok(())
}

/// Rewrites (or with `check`, verifies) the generated tables of the READMEs: the variable
/// tables in README.md between the markers `<!-- variables:<id> -->` and
/// `<!-- /variables -->`, and the call table of the FMI layer (`state_machine`) in
/// fmi2-cs/README.md between `<!-- call-table -->` and `<!-- /call-table -->`.
fn update_readme(check: bool) -> Result<(), String> {
    let variables = [
        (
            format!("<!-- variables:{} -->\n", PlantFmu::MODEL_IDENTIFIER),
            "<!-- /variables -->",
            docs::variables_markdown::<PlantFmu>(),
        ),
        (
            format!("<!-- variables:{} -->\n", ControllerFmu::MODEL_IDENTIFIER),
            "<!-- /variables -->",
            docs::variables_markdown::<ControllerFmu>(),
        ),
    ];
    let calls = [
        (
            "<!-- call-table -->\n".to_string(),
            "<!-- /call-table -->",
            state_machine::call_table_markdown(),
        ),
        (
            "<!-- call-table-fmi3 -->\n".to_string(),
            "<!-- /call-table-fmi3 -->",
            fmi3::state_machine::call_table_markdown(),
        ),
    ];
    for (file, tables) in [
        ("README.md", &variables[..]),
        ("fmi2-cs/README.md", &calls[..]),
    ] {
        let path = root().join(file);
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut out = text.clone();
        for (open, close, table) in tables {
            let a = out
                .find(open.as_str())
                .ok_or(format!("{file} lacks the marker {open:?}"))?
                + open.len();
            let b = a + out[a..]
                .find(close)
                .ok_or(format!("{file} lacks {close}"))?;
            out.replace_range(a..b, table);
        }
        if check {
            if out != text {
                return Err(format!(
                    "{file}: generated tables are stale: run `make readme`"
                ));
            }
            println!("{file}: generated tables are up to date");
        } else {
            std::fs::write(&path, out).map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu_build: {e}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packaging_is_byte_identical_and_complete() {
        let dir = std::env::temp_dir().join(format!("fmu_build_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (so, dll) = (dir.join("fake.so"), dir.join("fake.dll"));
        std::fs::write(&so, b"\x7fELF not really a library").unwrap();
        std::fs::write(&dll, b"MZ not really a library either").unwrap();
        let f = fmu::<PlantFmu>("fmu-plant", None, true).unwrap();
        let (a, b) = (dir.join("a.fmu"), dir.join("b.fmu"));
        package(&f, &so, &dll, &a).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1100)); // a later mtime changes nothing
        package(&f, &so, &dll, &b).unwrap();
        let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert_eq!(ba, bb);
        let mut z = zip::ZipArchive::new(std::io::Cursor::new(ba)).unwrap();
        let names: Vec<String> = (0..z.len())
            .map(|i| z.by_index(i).unwrap().name().into())
            .collect();
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                "binaries/linux64/DrillStringPlant.so",
                "binaries/win64/DrillStringPlant.dll",
                "documentation/index.html",
                "documentation/design.md"
            ]
        );
        for (name, content) in [
            ("binaries/linux64/DrillStringPlant.so", &b"\x7fELF"[..]),
            ("binaries/win64/DrillStringPlant.dll", &b"MZ"[..]),
        ] {
            let mut data = Vec::new();
            std::io::Read::read_to_end(&mut z.by_name(name).unwrap(), &mut data).unwrap();
            assert!(data.starts_with(content), "{name}");
        }
        let mut doc = String::new();
        std::io::Read::read_to_string(
            &mut z.by_name("documentation/index.html").unwrap(),
            &mut doc,
        )
        .unwrap();
        for v in PlantFmu::variables() {
            assert!(
                doc.contains(&format!("<code>{}</code>", v.name)),
                "{} undocumented",
                v.name
            );
        }
        // the page's section references resolve inside the FMU
        assert!(doc.contains("<a href=\"design.md\">design.md</a>"));
        let mut design = String::new();
        std::io::Read::read_to_string(
            &mut z.by_name("documentation/design.md").unwrap(),
            &mut design,
        )
        .unwrap();
        assert_eq!(design, DESIGN);
        std::fs::remove_dir_all(&dir).ok();
    }
}
