//! `drillsim-run`: run scenario files through the two packaged FMUs and write CSV, or serve
//! runs over stdin/stdout for `python -m drillsim.sweep`.

use drillsim_runner::master::Fmus;
use drillsim_runner::output::{write_csv, write_error, write_frame};
use drillsim_runner::scenario::{self, Overrides, Scheme};
use std::io::{BufRead, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "\
usage: drillsim-run [OPTIONS] SCENARIO.json [SCENARIO.json ...]
       drillsim-run --serve [--plant-fmu PATH] [--controller-fmu PATH]

Runs every case of each scenario (scenarios/*.json format) through DrillStringPlant.fmu and
DrillStringController.fmu and writes one CSV per case: time, then the recorded signals
(the scenario's `record` list, else the default set), SI units.

options:
  --case LABEL           only the case with this label (repeatable)
  --out DIR              directory of the CSV files (default: out/run)
  --comm-step H          communication step in s (default: the scenario's, at most T)
  --scheme S             jacobi | gauss-seidel (default: the scenario's, else gauss-seidel)
  --record-step S        record every S seconds (default: the scenario's, else 10 ms)
  --plant-fmu PATH       default: $DRILLSIM_FMU_DIR, else $CARGO_TARGET_DIR/fmu, else
  --controller-fmu PATH    target/fmu of this workspace
  --list                 list the cases and exit
  --serve                read one scenario (a single-line JSON document) per stdin line and
                         answer each on stdout with one JSON line
                         {\"ok\": true, \"runs\": [{\"label\", \"columns\", \"rows\", \"starts\", \"h\"}]}
                         (a line may also be {\"scenario\": {...}, \"comm_step\": h,
                         \"scheme\": s, \"record_step\": r}: overrides for its cases)
                         followed by each run's rows x (1 + columns) f64 (little-endian,
                         row-major, time first), or {\"ok\": false, \"error\": \"...\"}";

struct Args {
    files: Vec<PathBuf>,
    cases: Vec<String>,
    out: PathBuf,
    over: Overrides,
    plant: PathBuf,
    controller: PathBuf,
    list: bool,
    serve: bool,
}

fn parse_args() -> Result<Args, String> {
    let dir = drillsim_runner::default_fmu_dir();
    let mut a = Args {
        files: Vec::new(),
        cases: Vec::new(),
        out: PathBuf::from("out/run"),
        over: Overrides::default(),
        plant: dir.join("DrillStringPlant.fmu"),
        controller: dir.join("DrillStringController.fmu"),
        list: false,
        serve: false,
    };
    let mut it = std::env::args().skip(1);
    let num = |v: Option<String>, k: &str| -> Result<f64, String> {
        let v = v.ok_or_else(|| format!("{k} needs a value"))?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| format!("{k}: expected a positive number, got {v:?}"))
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "-h" | "--help" => return Err(String::new()),
            "--case" => a.cases.push(it.next().ok_or("--case needs a label")?),
            "--out" => a.out = it.next().ok_or("--out needs a directory")?.into(),
            "--comm-step" => a.over.comm_step = Some(num(it.next(), "--comm-step")?),
            "--record-step" => a.over.record_step = Some(num(it.next(), "--record-step")?),
            "--scheme" => {
                a.over.scheme = Some(match it.next().as_deref() {
                    Some("jacobi") => Scheme::Jacobi,
                    Some("gauss-seidel") => Scheme::GaussSeidel,
                    other => {
                        return Err(format!("--scheme: jacobi or gauss-seidel, got {other:?}"))
                    }
                })
            }
            "--plant-fmu" => a.plant = it.next().ok_or("--plant-fmu needs a path")?.into(),
            "--controller-fmu" => {
                a.controller = it.next().ok_or("--controller-fmu needs a path")?.into()
            }
            "--list" => a.list = true,
            "--serve" => a.serve = true,
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            _ => a.files.push(arg.into()),
        }
    }
    if !a.serve && a.files.is_empty() {
        return Err("no scenario file given".into());
    }
    Ok(a)
}

fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

fn run_files(a: &Args) -> Result<(), String> {
    let scs: Vec<_> = a
        .files
        .iter()
        .map(|f| scenario::load(f))
        .collect::<Result<_, _>>()?;
    if a.list {
        for (f, sc) in a.files.iter().zip(&scs) {
            for c in sc.case_specs() {
                println!("{}\t{}", f.display(), c.label);
            }
        }
        return Ok(());
    }
    let fmus = Fmus::load(&a.plant, &a.controller)?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let mut matched = vec![false; a.cases.len()];
    for (f, sc) in a.files.iter().zip(&scs) {
        for spec in sc.case_specs() {
            if !a.cases.is_empty() {
                match a.cases.iter().position(|c| *c == spec.label) {
                    Some(i) => matched[i] = true,
                    None => continue,
                }
            }
            let case = sc
                .resolve(&spec, &a.over)
                .map_err(|e| format!("{}: {e}", f.display()))?;
            let t0 = Instant::now();
            let run = fmus
                .run(&case)
                .map_err(|e| format!("{}, case {:?}: {e}", f.display(), spec.label))?;
            let wall = t0.elapsed().as_secs_f64();
            let path = a
                .out
                .join(format!("{}_{}.csv", slug(&sc.id), slug(&spec.label)));
            let file =
                std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let mut w = BufWriter::new(file);
            write_csv(&run, &mut w)
                .and_then(|_| w.flush())
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let starts: Vec<String> = run
                .starts
                .iter()
                .map(|(n, t)| format!("{n} at {t:.3} s"))
                .collect();
            println!(
                "wrote {} ({} rows, {:.1} s simulated in {:.3} s; phases: {})",
                path.display(),
                run.rows(),
                case.duration,
                wall,
                starts.join(", ")
            );
        }
    }
    if let Some(i) = matched.iter().position(|m| !m) {
        let labels: Vec<String> = scs
            .iter()
            .flat_map(|s| s.case_specs().into_iter().map(|c| c.label))
            .collect();
        return Err(format!(
            "no case labelled {:?}; the cases: {}",
            a.cases[i],
            labels.join(" | ")
        ));
    }
    Ok(())
}

/// A `--serve` request: a scenario, or `{"scenario": {...}, "comm_step": h, "scheme": s,
/// "record_step": r}` (each override optional; `comm_step` is then used as given, also
/// above T).
fn request(line: &str, base: &Overrides) -> Result<(scenario::Scenario, Overrides), String> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Request {
        scenario: serde_json::Value,
        #[serde(default)]
        comm_step: Option<f64>,
        #[serde(default)]
        scheme: Option<Scheme>,
        #[serde(default)]
        record_step: Option<f64>,
    }
    let is_request = serde_json::from_str::<serde_json::Value>(line)
        .map(|v| v.get("scenario").is_some())
        .unwrap_or(false);
    if !is_request {
        return Ok((scenario::parse(line, "<stdin>")?, base.clone()));
    }
    let r: Request = serde_json::from_str(line).map_err(|e| format!("<stdin>: {e}"))?;
    let sc = scenario::parse(&r.scenario.to_string(), "<stdin>.scenario")?;
    let over = Overrides {
        comm_step: r.comm_step.or(base.comm_step),
        scheme: r.scheme.or(base.scheme),
        record_step: r.record_step.or(base.record_step),
    };
    Ok((sc, over))
}

fn serve(a: &Args) -> Result<(), String> {
    let fmus = Fmus::load(&a.plant, &a.controller)?;
    let stdin = std::io::stdin();
    let mut out = BufWriter::new(std::io::stdout().lock());
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| format!("stdin: {e}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = request(&line, &a.over).and_then(|(sc, over)| {
            sc.case_specs()
                .iter()
                .map(|c| sc.resolve(c, &over).and_then(|rc| fmus.run(&rc)))
                .collect::<Result<Vec<_>, _>>()
        });
        match reply {
            Ok(runs) => write_frame(&runs, &mut out),
            Err(e) => write_error(&e, &mut out),
        }
        .map_err(|e| format!("stdout: {e}"))?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let a = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("drillsim-run: {e}\n");
            }
            eprintln!("{USAGE}");
            return if e.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(2)
            };
        }
    };
    let r = if a.serve { serve(&a) } else { run_files(&a) };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drillsim-run: {e}");
            ExitCode::FAILURE
        }
    }
}
