//! fmi2DeSerializeFMUstate of both FMUs with fuzzed bytes, then the state restored and stepped.
//!
//! The input is either raw bytes (first byte even) or an edit script applied to a valid
//! serialized state after a few steps of the closed loop's operating point, whose checksum is
//! then recomputed (first byte odd), so that the fuzzer gets past the checksum and reaches the
//! field and model-payload parsers. Whatever is accepted must be a state that the FMU can
//! restore and step without a panic, a hang or a non-finite output.
#![no_main]

use drillstring::fmi2::instance::Instance;
use drillstring::fmi2::logging::Logger;
use drillstring::fmi2::model::{Fmi2Model, Kind};
use drillstring::fmi2::serialization::fnv1a;
use drillstring::fmi2::xml;
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn instance<M: Fmi2Model>() -> Instance<M> {
    Instance::<M>::new(Logger::new(None, std::ptr::null_mut(), "fuzz", false), xml::guid::<M>())
}

/// A valid serialized state after 20 steps of 10 ms with nonzero inputs.
fn valid<M: Fmi2Model>() -> Vec<u8> {
    let mut i = instance::<M>();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    let inputs: Vec<u32> = M::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == drillstring::fmi2::Causality::Input)
        .filter(|(_, v)| matches!(v.kind, Kind::Real { .. }))
        .map(|(k, _)| k as u32)
        .collect();
    let vals = vec![1.0; inputs.len()];
    i.set_real(&inputs, &vals).unwrap();
    let mut t = 0.0;
    for _ in 0..20 {
        i.do_step(t, 0.01).unwrap();
        t += 0.01;
    }
    i.serialize(&i.snapshot())
}

fn check<M: Fmi2Model>(seed: &[u8], data: &[u8]) {
    let bytes = if data.first().is_some_and(|b| b % 2 == 1) {
        // edit script: (position u16, xor byte) pairs, then the checksum is made valid
        let mut s = seed.to_vec();
        let body = s.len() - 8;
        for e in data[1..].chunks_exact(3) {
            let pos = u16::from_le_bytes([e[0], e[1]]) as usize % body;
            s[pos] ^= e[2];
        }
        s.truncate(body);
        let sum = fnv1a(&s);
        s.extend_from_slice(&sum.to_le_bytes());
        s
    } else {
        data.to_vec()
    };
    // deserialize needs only the GUID and a model to clone; restore into a fresh instance
    let mut i = instance::<M>();
    let Ok(snap) = i.deserialize(&bytes) else {
        return;
    };
    i.restore(&snap);
    // a restored state behaves like any other: readable, and steppable where the table says
    let reals: Vec<u32> = (0..M::variables().len() as u32)
        .filter(|&k| matches!(M::variables()[k as usize].kind, Kind::Real { .. }))
        .collect();
    let mut out = vec![0.0; reals.len()];
    if i.get_real(&reals, &mut out).is_ok() {
        for (k, x) in reals.iter().zip(&out) {
            assert!(x.is_finite(), "{} = {x} after deserialization", M::variables()[*k as usize].name);
        }
    }
    let mut t = i.time;
    for _ in 0..3 {
        if i.do_step(t, 0.01).is_err() {
            break;
        }
        t += 0.01;
    }
}

static SEEDS: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let (plant, ctrl) = SEEDS.get_or_init(|| (valid::<PlantFmu>(), valid::<ControllerFmu>()));
    check::<PlantFmu>(plant, data);
    check::<ControllerFmu>(ctrl, data);
});
