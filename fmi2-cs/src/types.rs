//! The C types of the FMI 2.0 standard's headers (`fmi2TypesPlatform.h`,
//! `fmi2FunctionTypes.h`) that the exported functions take, with the names bindgen gives them
//! in `fmi-sys`. They are written out here instead of taken from `fmi-sys` because that crate
//! is an importer: linking it puts its `callback_log` symbol among an FMU binary's exports,
//! and an FMU exports the `fmi2*` functions only. A unit test checks every type, constant and
//! struct layout against `fmi-sys` (a dev-dependency), the bindgen output of the headers.
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: u32 = 1;
pub const fmi2False: u32 = 0;

pub type fmi2Status = c_uint;
pub const fmi2Status_fmi2OK: fmi2Status = 0;
pub const fmi2Status_fmi2Warning: fmi2Status = 1;
pub const fmi2Status_fmi2Discard: fmi2Status = 2;
pub const fmi2Status_fmi2Error: fmi2Status = 3;
pub const fmi2Status_fmi2Fatal: fmi2Status = 4;
pub const fmi2Status_fmi2Pending: fmi2Status = 5;

pub type fmi2Type = c_uint;
pub const fmi2Type_fmi2ModelExchange: fmi2Type = 0;
pub const fmi2Type_fmi2CoSimulation: fmi2Type = 1;

pub type fmi2StatusKind = c_uint;
pub const fmi2StatusKind_fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2StatusKind_fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2StatusKind_fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2StatusKind_fmi2Terminated: fmi2StatusKind = 3;

pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
pub type fmi2StepFinished = Option<
    unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status),
>;

#[repr(C)]
#[derive(Debug, Copy, Clone)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

#[repr(C)]
#[derive(Debug, Copy, Clone, Default)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

#[cfg(test)]
mod tests {
    use fmi_sys::fmi2 as sys;
    use std::mem::{align_of, offset_of, size_of};

    #[test]
    fn types_constants_and_layouts_are_those_of_the_headers() {
        // the same types: these assignments compile only if they are
        let _: [super::fmi2ValueReference; 1] = [0 as sys::fmi2ValueReference];
        let _: (super::fmi2Real, super::fmi2Integer, super::fmi2Boolean) = (
            0.0 as sys::fmi2Real,
            0 as sys::fmi2Integer,
            0 as sys::fmi2Boolean,
        );
        let _: (super::fmi2Byte, super::fmi2String) =
            (0 as sys::fmi2Byte, std::ptr::null::<sys::fmi2Char>());
        let _: (
            super::fmi2Component,
            super::fmi2FMUstate,
            super::fmi2ComponentEnvironment,
        ) = (
            std::ptr::null_mut() as sys::fmi2Component,
            std::ptr::null_mut() as sys::fmi2FMUstate,
            std::ptr::null_mut() as sys::fmi2ComponentEnvironment,
        );
        let _: super::fmi2CallbackLogger = None::<sys::fmi2CallbackLogger>.flatten();
        let _: super::fmi2CallbackAllocateMemory =
            None::<sys::fmi2CallbackAllocateMemory>.flatten();
        let _: super::fmi2CallbackFreeMemory = None::<sys::fmi2CallbackFreeMemory>.flatten();
        let _: super::fmi2StepFinished = None::<sys::fmi2StepFinished>.flatten();
        assert_eq!(
            (super::fmi2True, super::fmi2False),
            (sys::fmi2True, sys::fmi2False)
        );
        assert_eq!(
            [
                super::fmi2Status_fmi2OK,
                super::fmi2Status_fmi2Warning,
                super::fmi2Status_fmi2Discard,
                super::fmi2Status_fmi2Error,
                super::fmi2Status_fmi2Fatal,
                super::fmi2Status_fmi2Pending,
            ],
            [
                sys::fmi2Status_fmi2OK,
                sys::fmi2Status_fmi2Warning,
                sys::fmi2Status_fmi2Discard,
                sys::fmi2Status_fmi2Error,
                sys::fmi2Status_fmi2Fatal,
                sys::fmi2Status_fmi2Pending,
            ]
        );
        assert_eq!(
            [
                super::fmi2Type_fmi2ModelExchange,
                super::fmi2Type_fmi2CoSimulation
            ],
            [
                sys::fmi2Type_fmi2ModelExchange,
                sys::fmi2Type_fmi2CoSimulation
            ]
        );
        assert_eq!(
            [
                super::fmi2StatusKind_fmi2DoStepStatus,
                super::fmi2StatusKind_fmi2PendingStatus,
                super::fmi2StatusKind_fmi2LastSuccessfulTime,
                super::fmi2StatusKind_fmi2Terminated,
            ],
            [
                sys::fmi2StatusKind_fmi2DoStepStatus,
                sys::fmi2StatusKind_fmi2PendingStatus,
                sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                sys::fmi2StatusKind_fmi2Terminated,
            ]
        );
        macro_rules! same_layout {
            ($t:ident: $($f:ident),*) => {
                assert_eq!(size_of::<super::$t>(), size_of::<sys::$t>());
                assert_eq!(align_of::<super::$t>(), align_of::<sys::$t>());
                $(assert_eq!(offset_of!(super::$t, $f), offset_of!(sys::$t, $f));)*
            };
        }
        same_layout!(fmi2CallbackFunctions: logger, allocateMemory, freeMemory, stepFinished,
            componentEnvironment);
        same_layout!(fmi2EventInfo: newDiscreteStatesNeeded, terminateSimulation,
            nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
            nextEventTimeDefined, nextEventTime);
    }
}
