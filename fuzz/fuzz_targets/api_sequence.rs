//! Sequences of FMI 2.0 C API calls, decoded from the fuzz input, on both FMUs through the
//! generic entry points that the exported `fmi2*` symbols call (`drillstring::fmi2::api`).
//!
//! Arguments are fuzzed too: value references (known, unknown, mistyped), nvr 0..3 with NULL
//! or real arrays, any f64 bit pattern (NaN, inf, huge) for values, times and step sizes.
//! Checked: no panic escapes (the guard would turn one into fmi2Fatal: asserted never to
//! happen), every call the state table forbids returns fmi2Error, and no output read is ever
//! non-finite. The decoding and the checks are `harness::fuzzing::api_sequence` (shared
//! with `tests/fuzz_regressions.rs`, which replays `fuzz/regressions/api_sequence/*` in
//! `make test`).
#![no_main]

use harness::fuzzing;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // logging as the input's first byte says (fmi-sys's printing logger)
    fuzzing::api_sequence_both(&fuzzing::quiet_callbacks(), true, data);
});
