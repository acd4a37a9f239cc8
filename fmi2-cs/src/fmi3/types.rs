//! The C types of the FMI 3.0 standard's headers (`fmi3PlatformTypes.h`,
//! `fmi3FunctionTypes.h`) that the exported `fmi3*` functions take, with the names bindgen
//! gives them (as `types.rs` does for FMI 2.0, and for the same reason: an FMU binary links no
//! importer crate). A unit test checks them against `fmi-sys`'s bindgen output of the headers.
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_uint, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool` (one byte), unlike FMI 2.0's `int`.
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;

/// A C enum: `fmi3OK` … `fmi3Fatal`, the same codes as FMI 2.0's first five.
pub type fmi3Status = c_uint;
pub const fmi3Status_fmi3OK: fmi3Status = 0;
pub const fmi3Status_fmi3Warning: fmi3Status = 1;
pub const fmi3Status_fmi3Discard: fmi3Status = 2;
pub const fmi3Status_fmi3Error: fmi3Status = 3;
pub const fmi3Status_fmi3Fatal: fmi3Status = 4;

pub type fmi3DependencyKind = c_uint;
pub type fmi3IntervalQualifier = c_uint;

pub type fmi3LogMessageCallback = Option<
    unsafe extern "C" fn(
        instanceEnvironment: fmi3InstanceEnvironment,
        status: fmi3Status,
        category: fmi3String,
        message: fmi3String,
    ),
>;
pub type fmi3ClockUpdateCallback =
    Option<unsafe extern "C" fn(instanceEnvironment: fmi3InstanceEnvironment)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        instanceEnvironment: fmi3InstanceEnvironment,
        intermediateUpdateTime: fmi3Float64,
        intermediateVariableSetRequested: fmi3Boolean,
        intermediateVariableGetAllowed: fmi3Boolean,
        intermediateStepFinished: fmi3Boolean,
        canReturnEarly: fmi3Boolean,
        earlyReturnRequested: *mut fmi3Boolean,
        earlyReturnTime: *mut fmi3Float64,
    ),
>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

#[cfg(test)]
mod tests {
    use fmi_sys::fmi3 as sys;

    #[test]
    fn types_and_constants_are_those_of_the_headers() {
        // the same types: these assignments compile only if they are
        let _: (
            super::fmi3ValueReference,
            super::fmi3Float64,
            super::fmi3Int32,
        ) = (
            0 as sys::fmi3ValueReference,
            0.0 as sys::fmi3Float64,
            0 as sys::fmi3Int32,
        );
        let _: (super::fmi3Boolean, super::fmi3Byte, super::fmi3Float32) = (
            false as sys::fmi3Boolean,
            0 as sys::fmi3Byte,
            0.0 as sys::fmi3Float32,
        );
        let _: (
            super::fmi3Int8,
            super::fmi3UInt8,
            super::fmi3Int16,
            super::fmi3UInt16,
        ) = (
            0 as sys::fmi3Int8,
            0 as sys::fmi3UInt8,
            0 as sys::fmi3Int16,
            0 as sys::fmi3UInt16,
        );
        let _: (super::fmi3UInt32, super::fmi3Int64, super::fmi3UInt64) = (
            0 as sys::fmi3UInt32,
            0 as sys::fmi3Int64,
            0 as sys::fmi3UInt64,
        );
        let _: (
            super::fmi3Instance,
            super::fmi3FMUState,
            super::fmi3InstanceEnvironment,
        ) = (
            std::ptr::null_mut() as sys::fmi3Instance,
            std::ptr::null_mut() as sys::fmi3FMUState,
            std::ptr::null_mut() as sys::fmi3InstanceEnvironment,
        );
        let _: super::fmi3String = std::ptr::null::<sys::fmi3Char>();
        let _: super::fmi3Binary = std::ptr::null::<sys::fmi3Byte>();
        let _: super::fmi3LogMessageCallback = None::<sys::fmi3LogMessageCallback>.flatten();
        let _: super::fmi3IntermediateUpdateCallback =
            None::<sys::fmi3IntermediateUpdateCallback>.flatten();
        let _: super::fmi3ClockUpdateCallback = None::<sys::fmi3ClockUpdateCallback>.flatten();
        let _: super::fmi3Status = sys::fmi3Status_fmi3OK;
        assert_eq!(
            [
                super::fmi3Status_fmi3OK,
                super::fmi3Status_fmi3Warning,
                super::fmi3Status_fmi3Discard,
                super::fmi3Status_fmi3Error,
                super::fmi3Status_fmi3Fatal,
            ],
            [
                sys::fmi3Status_fmi3OK,
                sys::fmi3Status_fmi3Warning,
                sys::fmi3Status_fmi3Discard,
                sys::fmi3Status_fmi3Error,
                sys::fmi3Status_fmi3Fatal,
            ]
        );
        // the same codes as FMI 2.0: the layer's typed statuses serve both
        assert_eq!(
            super::fmi3Status_fmi3Fatal,
            crate::types::fmi2Status_fmi2Fatal
        );
    }
}
