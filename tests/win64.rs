//! The Windows binaries of the packaged FMUs (`binaries/win64/<id>.dll`), tested for real:
//!
//! - they import only system DLLs (kernel32, msvcrt, ntdll, the api-ms-win-* sets): nothing
//!   to ship beside them; they export the FMI 2.0 functions and nothing else; their PE
//!   header carries no link time stamp (the same sources give the same bytes);
//! - a C importer (`tests/c/closed_loop.c`) compiled for Windows with MinGW-w64 and run under
//!   wine loads both DLLs, runs the README example's closed loop, takes, restores and
//!   serializes the FMU states and provokes two refusals; the same program compiled for Linux
//!   does the same on the `.so` files; everything the two write is identical (the values to
//!   the last bit). One wine run does it all (starting wine is slow).

use drillstring::fmi2::model::{Causality, Fmi2Model, Kind};
use drillstring::fmi2::xml;
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

const IDS: [&str; 2] = ["DrillStringPlant", "DrillStringController"];
/// The speed reference of the README example (and of `closed_loop.c`), 60 rpm as written there.
#[allow(clippy::approx_constant)]
const README_OMEGA_R_OP: f64 = 6.283;

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"))
}

/// One entry of a packaged FMU.
fn entry(id: &str, name: &str) -> Vec<u8> {
    let file = std::fs::File::open(common::fmu_path(id)).unwrap();
    let mut z = zip::ZipArchive::new(file).unwrap();
    let mut e = z
        .by_name(name)
        .unwrap_or_else(|_| panic!("{id}.fmu has no {name}"));
    let mut data = Vec::new();
    e.read_to_end(&mut data).unwrap();
    data
}

/// The GUID written in the packaged modelDescription.xml.
fn packaged_guid(id: &str) -> String {
    let md = String::from_utf8(entry(id, "modelDescription.xml")).unwrap();
    let at = md.find("guid=\"").expect("guid attribute") + 6;
    md[at..at + md[at..].find('"').unwrap()].to_string()
}

/// The DLL names in the import table, as `objdump -p` lists them.
fn imported_dlls(dll: &Path) -> Vec<String> {
    let od = Command::new("objdump")
        .arg("-p")
        .arg(dll)
        .output()
        .expect("objdump");
    assert!(od.status.success(), "objdump -p {}", dll.display());
    String::from_utf8_lossy(&od.stdout)
        .lines()
        .filter_map(|l| l.trim().strip_prefix("DLL Name:"))
        .map(|n| n.trim().to_lowercase())
        .collect()
}

/// The `TimeDateStamp` of the PE file header.
fn pe_time_stamp(image: &[u8]) -> u32 {
    assert_eq!(&image[..2], b"MZ", "not a PE image");
    let pe = u32::from_le_bytes(image[0x3c..0x40].try_into().unwrap()) as usize;
    assert_eq!(&image[pe..pe + 4], b"PE\0\0");
    // PE signature, Machine (2), NumberOfSections (2), TimeDateStamp (4)
    u32::from_le_bytes(image[pe + 8..pe + 12].try_into().unwrap())
}

fn extract_dlls(dir: &Path) -> Vec<(String, PathBuf)> {
    IDS.iter()
        .map(|id| {
            let p = dir.join(format!("{id}.dll"));
            std::fs::write(&p, entry(id, &format!("binaries/win64/{id}.dll"))).unwrap();
            (id.to_string(), p)
        })
        .collect()
}

#[test]
fn dlls_import_only_system_dlls_export_only_fmi2_and_carry_no_time_stamp() {
    let dir = tempfile::tempdir().unwrap();
    for (id, dll) in extract_dlls(dir.path()) {
        let image = std::fs::read(&dll).unwrap();
        assert_eq!(pe_time_stamp(&image), 0, "{id}.dll has a link time stamp");
        let dlls = imported_dlls(&dll);
        println!("{id}.dll imports {dlls:?}");
        assert!(dlls.iter().any(|d| d == "kernel32.dll"), "{id}: {dlls:?}");
        for d in &dlls {
            let system = ["kernel32.dll", "msvcrt.dll", "ntdll.dll"].contains(&d.as_str())
                || d.starts_with("api-ms-win-");
            assert!(system, "{id}.dll imports {d}, not a system DLL");
        }
        let od = Command::new("objdump")
            .arg("-p")
            .arg(&dll)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&od.stdout);
        for f in [
            "fmi2Instantiate",
            "fmi2DoStep",
            "fmi2GetReal",
            "fmi2SerializeFMUstate",
            "fmi2GetTypesPlatform",
        ] {
            assert!(
                text.lines().any(|l| l.split_whitespace().last() == Some(f)),
                "{id}.dll does not export {f}"
            );
        }
        // the export names: the "[Ordinal/Name Pointer] Table" of `objdump -p`, up to the
        // blank line; the FMI functions and nothing else (no importer's `callback_log`)
        let exports: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.contains("[Ordinal/Name Pointer] Table"))
            .skip(1)
            .take_while(|l| !l.trim().is_empty())
            .filter_map(|l| l.split_whitespace().last())
            .collect();
        assert_eq!(exports.len(), 44, "{id}.dll exports {exports:?}");
        let other: Vec<_> = exports.iter().filter(|n| !n.starts_with("fmi2")).collect();
        assert!(other.is_empty(), "{id}.dll exports {other:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// the C importer on both platforms

fn vr<M: Fmi2Model>(name: &str) -> usize {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{}: no {name}", M::MODEL_IDENTIFIER))
}

fn list(vrs: impl Iterator<Item = usize>) -> String {
    vrs.map(|v| v.to_string()).collect::<Vec<_>>().join(",")
}

/// Value references of the Real outputs and calculated parameters, and of the non-Real
/// outputs.
fn reported<M: Fmi2Model>() -> (String, String) {
    let vars = M::variables();
    let is_out = |c: Causality| matches!(c, Causality::Output | Causality::CalculatedParameter);
    let reals = (0..vars.len())
        .filter(|&i| is_out(vars[i].causality) && matches!(vars[i].kind, Kind::Real { .. }));
    let others = (0..vars.len())
        .filter(|&i| is_out(vars[i].causality) && !matches!(vars[i].kind, Kind::Real { .. }));
    (list(reals), list(others))
}

/// The importer's arguments after the two library paths.
fn harness_args(out: &str) -> Vec<String> {
    for (id, guid) in IDS
        .iter()
        .zip([xml::guid::<PlantFmu>(), xml::guid::<ControllerFmu>()])
    {
        assert_eq!(packaged_guid(id), guid, "{id}: stale FMU?");
    }
    let loop_vrs = [
        vr::<PlantFmu>("m_1R"),
        vr::<PlantFmu>("WoB"),
        vr::<PlantFmu>("omega_1"),
        vr::<PlantFmu>("m_1"),
        vr::<ControllerFmu>("omega_R_op"),
        vr::<ControllerFmu>("omega_1"),
        vr::<ControllerFmu>("m_1"),
        vr::<ControllerFmu>("m_1R"),
    ];
    let (p_reals, p_bools) = reported::<PlantFmu>();
    let (c_reals, c_ints) = reported::<ControllerFmu>();
    // the controller's only non-Real outputs are Integers, the plant's Booleans
    for v in ControllerFmu::variables() {
        if v.causality == Causality::Output {
            assert!(!matches!(v.kind, Kind::Boolean { .. }), "{}", v.name);
        }
    }
    for v in PlantFmu::variables() {
        if v.causality == Causality::Output {
            assert!(!matches!(v.kind, Kind::Integer { .. }), "{}", v.name);
        }
    }
    vec![
        xml::guid::<PlantFmu>(),
        xml::guid::<ControllerFmu>(),
        list(loop_vrs.into_iter()),
        p_reals,
        p_bools,
        c_reals,
        c_ints,
        out.to_string(),
    ]
}

fn compile(compiler: &str, exe: &Path, extra: &[&str]) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c/closed_loop.c");
    let r = Command::new(compiler)
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(exe)
        .arg(&src)
        .args(extra)
        .output()
        .unwrap_or_else(|e| panic!("{compiler}: {e} (make deps installs it)"));
    assert!(
        r.status.success(),
        "{compiler}: {}",
        String::from_utf8_lossy(&r.stderr)
    );
}

/// Runs `cmd` with stdout/stderr in `log`; kills it after `limit`.
fn run(mut cmd: Command, log: &Path, limit: Duration) -> bool {
    let f = std::fs::File::create(log).unwrap();
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(f.try_clone().unwrap())
        .stderr(f)
        .spawn()
        .expect("start the importer");
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.success();
        }
        if t0.elapsed() > limit {
            child.kill().ok();
            child.wait().ok();
            panic!("{cmd:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A path as a Windows program under wine sees it (drive Z: is the Unix root).
fn wine_path(p: &Path) -> String {
    format!("Z:{}", p.display()).replace('/', "\\")
}

/// The lines the importer wrote, by label and name.
fn read_report(path: &Path, log: &Path) -> (Vec<String>, BTreeMap<(String, String), String>) {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<String> = text.lines().map(String::from).collect();
    assert_eq!(
        lines.last().map(String::as_str),
        Some("done"),
        "the importer did not finish:\n{text}\n{}",
        std::fs::read_to_string(log).unwrap_or_default()
    );
    let mut map = BTreeMap::new();
    for l in &lines[..lines.len() - 1] {
        let mut it = l.splitn(3, ' ');
        let (label, name, value) = (it.next().unwrap(), it.next().unwrap(), it.next());
        map.insert(
            (label.to_string(), name.to_string()),
            value.unwrap_or("").to_string(),
        );
    }
    (lines, map)
}

#[test]
fn c_importer_under_wine_matches_linux_to_the_last_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for id in IDS {
        std::fs::write(
            d.join(format!("{id}.so")),
            entry(id, &format!("binaries/linux64/{id}.so")),
        )
        .unwrap();
    }
    extract_dlls(d);

    // Linux
    let (exe, out, log) = (
        d.join("closed_loop"),
        d.join("linux.txt"),
        d.join("linux.log"),
    );
    compile("cc", &exe, &["-ldl"]);
    let mut cmd = Command::new(&exe);
    cmd.arg(d.join("DrillStringPlant.so"))
        .arg(d.join("DrillStringController.so"))
        .args(harness_args(&out.display().to_string()));
    assert!(run(cmd, &log, Duration::from_secs(120)), "linux importer");
    let (linux, values) = read_report(&out, &log);

    // Windows, under wine (its prefix is kept in the target directory between runs)
    let (exe_w, out_w, log_w) = (
        d.join("closed_loop.exe"),
        d.join("win64.txt"),
        d.join("w.log"),
    );
    compile("x86_64-w64-mingw32-gcc", &exe_w, &[]);
    let prefix = target_dir().join("wine-prefix");
    std::fs::create_dir_all(&prefix).unwrap();
    let mut cmd = Command::new("/usr/lib/wine/wine64");
    cmd.env("WINEPREFIX", &prefix)
        .env("WINEDEBUG", "-all")
        // no Mono / Gecko installation dialogs when the prefix is created
        .env("WINEDLLOVERRIDES", "mscoree,mshtml=")
        .env_remove("DISPLAY")
        .arg(&exe_w)
        .arg(wine_path(&d.join("DrillStringPlant.dll")))
        .arg(wine_path(&d.join("DrillStringController.dll")))
        .args(harness_args(&wine_path(&out_w)));
    let t0 = Instant::now();
    let ok = run(cmd, &log_w, Duration::from_secs(300));
    println!("wine run: {:.1} s", t0.elapsed().as_secs_f64());
    assert!(
        ok,
        "wine importer: {}",
        std::fs::read_to_string(&log_w).unwrap_or_default()
    );
    let (windows, _) = read_report(&out_w, &log_w);

    // identical, line by line: every value to the last bit, the statuses, the serialized
    // states' sizes and checksums
    assert_eq!(linux.len(), windows.len());
    for (l, w) in linux.iter().zip(&windows) {
        assert_eq!(l, w, "linux64 vs win64");
    }

    // and what the lines say
    let get = |label: &str, name: &str| -> &str {
        values
            .get(&(label.to_string(), name.to_string()))
            .unwrap_or_else(|| panic!("no {label} {name}"))
    };
    let real = |label: &str, fmu: &str, v: usize| -> f64 {
        get(label, &format!("{fmu}.{v}"))
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert_eq!(get("wrong_guid", "plant.instance"), "NULL");
    assert!(get("wrong_guid", "plant.log").contains("wrong GUID"));
    assert_eq!(get("foreign_state", "controller.status"), "3"); // fmi2Error
                                                                // refused before anything is restored (here on the plant's model version)
    let refusal = get("foreign_state", "controller.log");
    assert!(
        refusal.starts_with("fmi2DeSerializeFMUstate: serialized state"),
        "{refusal}"
    );
    // the loop drills: the motor at the operator's 6.283 rad/s, the bit turning forward
    let omega_1 = real("final", "plant", vr::<PlantFmu>("omega_1"));
    let omega_2 = real("final", "plant", vr::<PlantFmu>("omega_2"));
    assert!(
        (omega_1 - README_OMEGA_R_OP).abs() < 0.5,
        "omega_1 {omega_1}"
    );
    assert!(omega_2 > 1.0, "omega_2 {omega_2}");
    // both restores continue exactly as the run that was not interrupted
    let t_half = 5999.0 * 0.005 + 0.005;
    for label in ["after_set_state", "after_deserialize"] {
        let mut n = 0;
        for ((l, name), v) in values.iter().filter(|((l, _), _)| l == "final") {
            assert_eq!(get(label, name), v, "{label} {name} vs {l}");
            n += 1;
        }
        assert!(n >= 20, "{n} values compared");
    }
    for (label, fmu) in [
        ("set_state", "plant"),
        ("set_state", "controller"),
        ("deserialized", "plant"),
        ("deserialized", "controller"),
    ] {
        // fmi2GetStatus answers fmi2OK with fmi2OK; the last successful time is the state's
        assert_eq!(get(label, &format!("{fmu}.fmi2GetStatus")), "0 0");
        assert_eq!(
            get(label, &format!("{fmu}.fmi2GetRealStatus")),
            format!("0 {}", fmt17(t_half))
        );
    }
}

/// `%.17g` of a value in (1, 1e17): 17 significant digits, trailing zeros dropped.
fn fmt17(x: f64) -> String {
    let int_digits = x.abs().log10().floor() as usize + 1;
    let s = format!("{:.*}", 17 - int_digits, x);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}
