//! Portable, versioned serialization of an FMU state (fmi2SerializeFMUstate).
//!
//! Layout, all little-endian:
//! ```text
//! magic       8 bytes  "DSFMU2ST"
//! format      u64      FORMAT_VERSION of this layer
//! model       u64      Fmi2Model::STATE_VERSION
//! guid        u64 length + bytes (must equal the instance's GUID)
//! layer       state code u64, time f64, start f64, has-stop bool, stop f64, initialized bool
//! variables   u64 count + the value of every settable variable (parameters and inputs),
//!             in declaration order: Real f64, Integer i64, Boolean u8
//! payload     u64 length + the model's own bytes (its internal states)
//! checksum    u64 FNV-1a of every byte before it
//! ```
//! Anything else (foreign, truncated, corrupt, other model version) is refused with a message.

use crate::model::{Fmi2Model, Kind};
use crate::snapshot::Snapshot;
use crate::state_machine::State;
use state_io::{StateReader, StateWriter};

pub const MAGIC: &[u8; 8] = b"DSFMU2ST";
pub const FORMAT_VERSION: u64 = 1;

/// 64-bit FNV-1a.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

pub fn serialize<M: Fmi2Model>(guid: &str, s: &Snapshot<M>) -> Vec<u8> {
    let mut w = StateWriter::default();
    w.bytes.extend_from_slice(MAGIC);
    w.u64(FORMAT_VERSION);
    w.u64(M::STATE_VERSION as u64);
    w.u64(guid.len() as u64);
    w.bytes.extend_from_slice(guid.as_bytes());
    w.u64(s.state.code() as u64);
    w.f64(s.time);
    w.f64(s.start_time);
    w.bool(s.stop_time.is_some());
    w.f64(s.stop_time.unwrap_or(0.0));
    w.bool(s.initialized);
    let settable: Vec<_> = M::variables().iter().filter(|v| v.has_setter()).collect();
    w.u64(settable.len() as u64);
    for v in settable {
        match v.kind {
            Kind::Real { get, .. } => w.f64(get(&s.model)),
            Kind::Integer { get, .. } => w.i64(get(&s.model) as i64),
            Kind::Boolean { get, .. } => w.bool(get(&s.model)),
        }
    }
    let mut payload = StateWriter::default();
    s.model.write_state(&mut payload);
    w.u64(payload.bytes.len() as u64);
    w.bytes.extend_from_slice(&payload.bytes);
    let sum = fnv1a(&w.bytes);
    w.u64(sum);
    w.bytes
}

pub fn deserialize<M: Fmi2Model>(
    guid: &str,
    template: &M,
    bytes: &[u8],
) -> Result<Snapshot<M>, String> {
    if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not a serialized state of this FMU (bad magic)".into());
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    let sum = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a(body) != sum {
        return Err("serialized state is corrupt (checksum mismatch)".into());
    }
    let mut r = StateReader::new(&body[MAGIC.len()..]);
    let format = r.u64()?;
    if format != FORMAT_VERSION {
        return Err(format!(
            "serialized state has format {format}, expected {FORMAT_VERSION}"
        ));
    }
    let model_version = r.u64()?;
    if model_version != M::STATE_VERSION as u64 {
        return Err(format!(
            "serialized state has model version {model_version}, expected {}",
            M::STATE_VERSION
        ));
    }
    let n = r.u64()?;
    if n != guid.len() as u64 {
        return Err("serialized state belongs to another FMU (GUID differs)".into());
    }
    if r.slice(n)? != guid.as_bytes() {
        return Err("serialized state belongs to another FMU (GUID differs)".into());
    }
    let state = u32::try_from(r.u64()?)
        .ok()
        .and_then(State::from_code)
        .ok_or("serialized state has an invalid life-cycle state")?;
    let time = r.finite()?;
    let start_time = r.finite()?;
    let has_stop = r.bool()?;
    let stop = r.f64()?;
    let initialized = r.bool()?;
    let mut model = template.clone();
    let settable: Vec<_> = M::variables().iter().filter(|v| v.has_setter()).collect();
    if r.u64()? != settable.len() as u64 {
        return Err("serialized state has another set of variables".into());
    }
    for v in settable {
        // a value outside its declared range is refused here as fmi2SetXXX refuses it: the
        // model relies on the ranges (e.g. a sample time of 1e-300 s would make a step endless)
        let out_of_range = || format!("serialized value of '{}' is outside its range", v.name);
        match v.kind {
            Kind::Real {
                set: Some(f),
                min,
                max,
                ..
            } => {
                let x = r.finite()?;
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return Err(out_of_range());
                }
                f(&mut model, x)
            }
            Kind::Integer {
                set: Some(f),
                min,
                max,
                ..
            } => {
                let x = i32::try_from(r.i64()?).map_err(|_| "serialized integer out of range")?;
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return Err(out_of_range());
                }
                f(&mut model, x)
            }
            Kind::Boolean { set: Some(f), .. } => f(&mut model, r.bool()?),
            _ => unreachable!("filtered to settable variables"),
        }
    }
    let len = r.u64()?;
    let payload = r.slice(len)?;
    r.finish()?;
    let mut pr = StateReader::new(payload);
    model.read_state(&mut pr)?;
    pr.finish()?;
    model.check_restored_time(time)?;
    Ok(Snapshot {
        model,
        state,
        time,
        start_time,
        stop_time: has_stop.then_some(stop),
        initialized,
        // not in the format: a state serialized after a discarded step is in stepFailed
        last_step_ok: state != State::StepFailed,
    })
}
