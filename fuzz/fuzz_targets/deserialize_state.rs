//! fmi2DeSerializeFMUstate of both FMUs with fuzzed bytes, then the state restored and stepped.
//!
//! The input is either raw bytes (first byte even) or an edit script applied to a valid
//! serialized state after a few steps, whose checksum is then recomputed (first byte odd), so
//! that the fuzzer gets past the checksum and reaches the field and model-payload parsers.
//! Whatever is accepted must be a state that the FMU can restore and step without a panic, a
//! hang or a non-finite output. The interpretation of the bytes and the checks are
//! `harness::fuzzing::deserialize_state` (shared with `tests/fuzz_regressions.rs`, which
//! replays `fuzz/regressions/deserialize_state/*` in `make test`).
#![no_main]

use harness::fuzzing;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    fuzzing::deserialize_state_both(&fuzzing::quiet_callbacks(), false, data);
});
