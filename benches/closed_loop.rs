//! Closed loop of S2 through a native Rust master: the `fmi` crate loads both
//! packaged `.fmu`s (dlopen of `binaries/linux64/*.so`), value references are resolved by
//! name once, and every 5 ms step does what `python/drillsim/master.py` `simulate` does:
//! operator inputs, the connections (`m_1R` -> plant, `omega_1`, `m_1` -> controller, Jacobi),
//! recording of the same 17 signals, `fmi2DoStep` of both FMUs.
//!
//! One iteration = one complete 60 s run from instantiation to `fmi2FreeInstance` (the
//! FMUs are unzipped once, as any master caches them). The run is checked against the
//! in-process closed loop (bit-identical bit speed), and its SSS over 40-60 s is recorded in
//! `closed_loop.json` beside the wall time so `bench.py` can compare masters on equal work.
//!
//! `runner_s2_60s` is the same run through the closed-loop runner of the sweep
//! (`drillsim_runner`, the library of `drillsim-run`): the S2 scenario as JSON (the WoB ramp
//! a table), the same 17 signals recorded every step, both FMUs instantiated and freed per
//! run; its cost per simulated second is compared with the native master's.
#![allow(non_snake_case)]

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use drillsim_runner::master::Fmus;
use drillsim_runner::scenario::{self, Overrides, ResolvedCase, DEFAULT_RECORD};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use std::hint::black_box;

const PLANT_REALS: [&str; 8] = [
    "omega_1",
    "omega_2",
    "m",
    "m_1",
    "m_f2",
    "P_1",
    "delta_alpha",
    "theta_1",
];
const CTRL_REALS: [&str; 6] = [
    "m_1R",
    "m_hat",
    "omega_R",
    "M_max",
    "Omega_01_hat",
    "Omega_02_hat",
];
const CTRL_INTS: [&str; 2] = ["backspin_state", "autotune_state"];
/// columns: time, plant reals, bit_stuck, controller reals, controller integers
const COLS: usize = 1 + PLANT_REALS.len() + 1 + CTRL_REALS.len() + CTRL_INTS.len();

struct Master {
    plant: Fmi2Import,
    ctrl: Fmi2Import,
    p_reals: Vec<u32>,
    p_stuck: u32,
    p_in: [u32; 2],
    c_reals: Vec<u32>,
    c_ints: Vec<u32>,
    c_in: [u32; 4],
    c_bob: u32,
}

impl Master {
    fn new() -> Self {
        let plant = import("DrillStringPlant");
        let ctrl = import("DrillStringController");
        let names = |imp: &Fmi2Import, n: &[&str]| n.iter().map(|s| vr(imp, s)).collect();
        Master {
            p_reals: names(&plant, &PLANT_REALS),
            p_stuck: vr(&plant, "bit_stuck"),
            p_in: [vr(&plant, "m_1R"), vr(&plant, "WoB")],
            c_reals: names(&ctrl, &CTRL_REALS),
            c_ints: names(&ctrl, &CTRL_INTS),
            c_in: [
                vr(&ctrl, "omega_R_op"),
                vr(&ctrl, "M_max_op"),
                vr(&ctrl, "omega_1"),
                vr(&ctrl, "m_1"),
            ],
            c_bob: vr(&ctrl, "bit_on_bottom"),
            plant,
            ctrl,
        }
    }

    /// One S2 run; returns the recorded rows (`COLS` values per communication point).
    fn run(&self, rec: &mut Vec<f64>) {
        let stop = Some(T_END + 10.0 * H);
        let mut p = start(&self.plant, "plant", stop, &[("omega_init", OMEGA_OP)], &[]);
        let mut c = start(&self.ctrl, "controller", stop, &[("T", H)], &[("mode", 1)]);
        let n = n_steps();
        rec.clear();
        let (mut pr, mut cr) = ([0.0; PLANT_REALS.len()], [0.0; CTRL_REALS.len()]);
        let (mut ci, mut pb) = ([0i32; CTRL_INTS.len()], [0i32]);
        let mut m_1R = [0.0];
        for k in 0..=n {
            let t = k as f64 * H;
            // connections: read all outputs at t, then set (Jacobi)
            c.get_real(&self.c_reals[..1], &mut m_1R).expect("get m_1R");
            p.get_real(&self.p_reals, &mut pr).expect("get plant");
            p.set_real(&self.p_in, &[m_1R[0], wob(t)])
                .expect("set plant");
            c.set_real(&self.c_in, &[OMEGA_OP, M_MAX_OP, pr[0], pr[3]])
                .expect("set controller");
            c.set_boolean(&[self.c_bob], &[1])
                .expect("set bit_on_bottom");
            // record the same signals as master.py's DEFAULT_RECORD
            c.get_real(&self.c_reals, &mut cr).expect("get controller");
            c.get_integer(&self.c_ints, &mut ci).expect("get ints");
            p.get_boolean(&[self.p_stuck], &mut pb).expect("get bool");
            rec.push(t);
            rec.extend_from_slice(&pr);
            rec.push(pb[0] as f64);
            rec.extend_from_slice(&cr);
            rec.extend(ci.iter().map(|&v| v as f64));
            if k == n {
                break;
            }
            p.do_step(t, H, true).expect("plant doStep");
            c.do_step(t, H, true).expect("controller doStep");
        }
    }
}

fn omega_2_column(rec: &[f64]) -> impl Iterator<Item = (f64, f64)> + '_ {
    rec.chunks(COLS).map(|r| (r[0], r[2]))
}

fn bench_closed_loop(c: &mut Criterion) {
    let m = Master::new();
    let tr = s2_trace();
    let mut rec = Vec::with_capacity((n_steps() + 1) * COLS);
    m.run(&mut rec);
    // the native master computes the in-process closed loop: bit-identical when the .so
    // was built from the same source as this bench (make bench builds both); otherwise the
    // figures below are for other code, which is reported, not hidden
    let w2: Vec<(f64, f64)> = omega_2_column(&rec).collect();
    let max_dev = tr
        .omega_2
        .iter()
        .zip(&w2[1..])
        .map(|(a, b)| (a - b.1).abs())
        .fold(0.0, f64::max);
    if max_dev != 0.0 {
        eprintln!(
            "WARNING: the FMUs differ from this source (omega_2 deviates by {max_dev} rad/s \
             from the in-process loop): rebuild them with `make fmus`"
        );
    }
    let settled: Vec<f64> = w2.iter().filter(|(t, _)| *t >= 40.0).map(|p| p.1).collect();
    let sss_40_60 = sss(&settled);
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10);
    g.bench_function("native_s2_60s", |b| {
        b.iter(|| {
            m.run(&mut rec);
            black_box(rec.len())
        })
    });
    g.finish();
    write_meta(
        "closed_loop",
        &[
            ("steps", n_steps() as f64),
            ("h", H),
            ("t_end", T_END),
            ("sss_40_60", sss_40_60),
            ("omega_2_end", w2.last().expect("rows").1),
            ("recorded_signals", (COLS - 1) as f64),
            ("max_dev_omega_2_vs_inprocess", max_dev),
        ],
    );
}

/// S2 as a runner scenario: the inputs of `Master::run` (omega_R_op, M_max_op, bit on
/// bottom constant; WoB 0 -> 15 t over 20 s as a table), Jacobi, h = T, every step recorded.
fn runner_case() -> ResolvedCase {
    let record: Vec<String> = DEFAULT_RECORD[..17]
        .iter()
        .map(|s| format!("\"{s}\""))
        .collect();
    let json = format!(
        r#"{{"id": "bench-S2",
            "rig": {{"plant": {{"omega_init": {OMEGA_OP:?}}}, "controller": {{"mode": 1, "T": {H:?}}}}},
            "operator": {{"phases": [{{"name": "drill", "omega_R_op": {OMEGA_OP:?},
                "M_max_op": {M_MAX_OP:?}, "WoB": [[0, 0.0], [20.0, 15.0]], "bit_on_bottom": true}}]}},
            "cases": [{{"label": "S2"}}], "duration": {T_END:?}, "comm_step": {H:?},
            "scheme": "jacobi", "record_step": {H:?}, "record": [{}]}}"#,
        record.join(",")
    );
    let sc = scenario::parse(&json, "bench-S2").expect("the bench scenario parses");
    sc.resolve(&sc.case_specs()[0], &Overrides::default())
        .expect("resolves")
}

fn bench_runner(c: &mut Criterion) {
    let fmus = Fmus::load(
        &fmu_path("DrillStringPlant"),
        &fmu_path("DrillStringController"),
    )
    .expect("the runner imports the FMUs");
    let case = runner_case();
    let run = fmus.run(&case).expect("runner S2");
    assert_eq!(run.rows(), n_steps() + 1);
    // the runner's inputs are the native master's up to the rounding of the WoB table
    let m = Master::new();
    let mut rec = Vec::new();
    m.run(&mut rec);
    let cols = run.names.len() + 1;
    let dev = run
        .data
        .chunks(cols)
        .zip(omega_2_column(&rec))
        .map(|(r, (_, w))| (r[2] - w).abs())
        .fold(0.0, f64::max);
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10);
    g.bench_function("runner_s2_60s", |b| {
        b.iter(|| black_box(fmus.run(&case).expect("runner S2").data.len()))
    });
    g.finish();
    write_meta(
        "closed_loop_runner",
        &[
            ("steps", n_steps() as f64),
            ("recorded_signals", run.names.len() as f64),
            ("max_dev_omega_2_vs_native", dev),
        ],
    );
}

criterion_group! {
    name = benches;
    config = criterion();
    targets = bench_closed_loop, bench_runner
}
criterion_main!(benches);
