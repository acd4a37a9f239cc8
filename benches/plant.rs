//! Plant cost: real-time factor of the default rig at its default element count
//! (40 + 4 + 4) and at 2x / 4x elements, in-process (`Plant::advance`) and through the
//! packaged `.so` (`fmi2SetReal` of `m_1R`, `WoB` + `fmi2DoStep` per 5 ms step).
//!
//! Every iteration replays the 60 s of plant inputs `(m_1R, WoB)` of the S2 closed loop
//! into a fresh plant (for the default rig this is exactly the closed-loop trajectory; the
//! finer chains get the same torque open loop). RTF = 60 s / median wall time. The side file
//! `plant.json` records nodes and internal steps, so `bench.py` can also give the cost per
//! node and internal step (linear in the element count if that figure is constant).
#![allow(non_snake_case)]

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use drillstring::plant::{Plant, PlantParams};
use fmi::fmi2::instance::{CoSimulation, Common};
use std::hint::black_box;

/// `(label, multiplier)`: default element counts times 1, 2, 4.
const SCALES: [(&str, usize); 3] = [("1x", 1), ("2x", 2), ("4x", 4)];

fn scaled(m: usize) -> PlantParams {
    let p = s2_plant_params();
    PlantParams {
        n_dp: p.n_dp * m,
        n_hw: p.n_hw * m,
        n_c: p.n_c * m,
        ..p
    }
}

fn bench_inprocess(c: &mut Criterion) {
    let tr = s2_trace();
    let mut g = c.benchmark_group("plant");
    g.sample_size(10);
    let mut meta = Vec::new();
    for (label, m) in SCALES {
        let p = scaled(m);
        let fresh = Plant::new(&p).expect("plant");
        let steps_per_h = (H / fresh.internal_step()).ceil();
        meta.push((format!("{label}_nodes"), fresh.n_nodes() as f64));
        meta.push((format!("{label}_h_int"), H / steps_per_h));
        meta.push((
            format!("{label}_internal_steps_per_run"),
            steps_per_h * tr.plant.len() as f64,
        ));
        meta.push((format!("{label}_omega_max"), fresh.omega_max()));
        g.bench_with_input(BenchmarkId::new("s2_60s", label), &fresh, |b, fresh| {
            b.iter_batched_ref(
                || fresh.clone(),
                |plant| {
                    for &(m_1R, WoB) in &tr.plant {
                        plant.set_inputs(m_1R, WoB);
                        plant.advance(H);
                    }
                    black_box(plant.outputs().omega_2)
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
    // the replay of the default rig is the closed loop itself
    let mut plant = Plant::new(&scaled(1)).expect("plant");
    for &(m_1R, WoB) in &tr.plant {
        plant.set_inputs(m_1R, WoB);
        plant.advance(H);
    }
    assert_eq!(
        plant.outputs().omega_2,
        *tr.omega_2.last().expect("trace"),
        "replay must reproduce the closed loop"
    );
    meta.push(("sim_time".into(), T_END));
    let meta: Vec<(&str, f64)> = meta.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    write_meta("plant", &meta);
}

fn bench_fmu(c: &mut Criterion) {
    let tr = s2_trace();
    let imp = import("DrillStringPlant");
    let (vr_m1R, vr_wob, vr_w2) = (vr(&imp, "m_1R"), vr(&imp, "WoB"), vr(&imp, "omega_2"));
    let mut g = c.benchmark_group("plant_fmu");
    g.sample_size(10);
    g.bench_function("s2_60s/1x", |b| {
        b.iter_batched_ref(
            || start(&imp, "plant", Some(T_END), &[("omega_init", OMEGA_OP)], &[]),
            |inst| {
                for (k, &(m_1R, WoB)) in tr.plant.iter().enumerate() {
                    inst.set_real(&[vr_m1R, vr_wob], &[m_1R, WoB]).expect("set");
                    inst.do_step(k as f64 * H, H, true).expect("doStep");
                }
                let mut y = [0.0];
                inst.get_real(&[vr_w2], &mut y).expect("get");
                // the .so follows the in-process plant bit-identically when built from the
                // same source (make bench builds both)
                let w = *tr.omega_2.last().expect("trace");
                if y[0] != w {
                    eprintln!("WARNING: plant FMU {} vs in-process {w}: `make fmus`", y[0]);
                }
                black_box(y[0])
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion();
    targets = bench_inprocess, bench_fmu
}
criterion_main!(benches);
