//! [`export_fmi3!`](crate::export_fmi3): the `#[no_mangle] extern "C"` symbols of the FMI 3.0
//! API for one model type, each a thin call of a generic function of
//! [`fmi3::api`](crate::fmi3::api) or of the FMI 2.0 layer's [`api`](crate::api) (the
//! functions whose C arguments are the same).

/// Exports the complete FMI 3.0 API (75 functions) for one model type: co-simulation and the
/// common functions, and every function of what this FMU does not support (Model Exchange,
/// Scheduled Execution, Event Mode, clocks, Configuration Mode, derivatives, the types without
/// variables) as a refusal answered by the call table. Use it in a cdylib of its own: a
/// library that also exports the `fmi2*` functions would serve both versions from one file,
/// which the FMI 3.0 packaging (one library per platform directory) does not need.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        mod __fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use $crate::api as a2;
            use $crate::fmi3::api as a;
            use $crate::fmi3::state_machine::Func3;
            use $crate::fmi3::types::*;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                a::version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String,
            ) -> fmi3Status {
                unsafe { a2::set_debug_logging_as::<M>(c, Func3::SetDebugLogging, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                res: fmi3String,
                visible: fmi3Boolean,
                log: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required: *const fmi3ValueReference,
                n_required: usize,
                env: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                intermediate_update: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                unsafe {
                    a::instantiate_co_simulation::<M>(
                        name,
                        token,
                        res,
                        visible,
                        log,
                        event_mode_used,
                        early_return_allowed,
                        required,
                        n_required,
                        env,
                        log_message,
                        intermediate_update,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String,
                _token: fmi3String,
                _res: fmi3String,
                _visible: fmi3Boolean,
                _log: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                unsafe {
                    a::instantiate_refused::<M>(
                        "fmi3InstantiateModelExchange",
                        name,
                        env,
                        log_message,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: fmi3String,
                _token: fmi3String,
                _res: fmi3String,
                _visible: fmi3Boolean,
                _log: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                unsafe {
                    a::instantiate_refused::<M>(
                        "fmi3InstantiateScheduledExecution",
                        name,
                        env,
                        log_message,
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                unsafe { a2::free_instance_as::<M>(c, Func3::FreeInstance) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                _tolerance_defined: fmi3Boolean,
                _tolerance: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::enter_initialization_mode::<M>(c, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                unsafe {
                    a2::simple::<M>(c, Func3::ExitInitializationMode, |i| {
                        i.exit_initialization_mode()
                    })
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::simple::<M>(c, Func3::Terminate, |i| i.terminate()) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                unsafe { a2::simple::<M>(c, Func3::Reset, |i| i.reset()) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_float64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_float64::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_int32::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_int32::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *mut fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::get_boolean::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                v: *const fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                unsafe { a::set_boolean::<M>(c, vr, n, v, nv) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { a2::get_fmu_state_as::<M>(c, Func3::GetFMUState, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
            ) -> fmi3Status {
                unsafe { a2::set_fmu_state_as::<M>(c, Func3::SetFMUState, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { a2::free_fmu_state_as::<M>(c, Func3::FreeFMUState, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                unsafe { a2::serialized_size_as::<M>(c, Func3::SerializedFMUStateSize, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                b: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                unsafe {
                    a2::serialize_state_as::<M>(c, Func3::SerializeFMUState, s, b.cast(), size)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                b: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe {
                    a2::deserialize_state_as::<M>(c, Func3::DeserializeFMUState, b.cast(), size, s)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                nosp: fmi3Boolean,
                ev: *mut fmi3Boolean,
                term: *mut fmi3Boolean,
                early: *mut fmi3Boolean,
                last: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::do_step::<M>(c, t, h, nosp, ev, term, early, last) }
            }
            // the types this FMU has no variables of, and what it does not support
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3Float32,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetFloat32, "Float32", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3Float32,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetFloat32, "Float32", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt8(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3Int8,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetInt8, "Int8", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt8(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3Int8,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetInt8, "Int8", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt8(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3UInt8,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetUInt8, "UInt8", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt8(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3UInt8,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetUInt8, "UInt8", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt16(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3Int16,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetInt16, "Int16", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt16(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3Int16,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetInt16, "Int16", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt16(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3UInt16,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetUInt16, "UInt16", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt16(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3UInt16,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetUInt16, "UInt16", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3UInt32,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetUInt32, "UInt32", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3UInt32,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetUInt32, "UInt32", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3Int64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetInt64, "Int64", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3Int64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetInt64, "Int64", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3UInt64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetUInt64, "UInt64", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3UInt64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetUInt64, "UInt64", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *mut fmi3String,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetString, "String", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _v: *const fmi3String,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetString, "String", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _s: *mut usize,
                _v: *mut fmi3Binary,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::GetBinary, "Binary", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n: usize,
                _s: *const usize,
                _v: *const fmi3Binary,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::no_variables_of_type::<M>(c, Func3::SetBinary, "Binary", vr, n) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::EnterEventMode) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::EnterConfigurationMode) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::ExitConfigurationMode) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::EvaluateDiscreteStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::EnterContinuousTimeMode) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::EnterStepMode) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _v: *mut fmi3Clock,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetClock) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _v: *const fmi3Clock,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetClock) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                _vr: fmi3ValueReference,
                _n: *mut usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetNumberOfVariableDependencies) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: fmi3Instance,
                _d: fmi3ValueReference,
                _ed: *mut usize,
                _i: *mut fmi3ValueReference,
                _ei: *mut usize,
                _k: *mut fmi3DependencyKind,
                _n: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetVariableDependencies) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: fmi3Instance,
                _u: *const fmi3ValueReference,
                _nu: usize,
                _k: *const fmi3ValueReference,
                _nk: usize,
                _s: *const fmi3Float64,
                _ns: usize,
                _v: *mut fmi3Float64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetDirectionalDerivative) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: fmi3Instance,
                _u: *const fmi3ValueReference,
                _nu: usize,
                _k: *const fmi3ValueReference,
                _nk: usize,
                _s: *const fmi3Float64,
                _ns: usize,
                _v: *mut fmi3Float64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetAdjointDerivative) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _i: *mut fmi3Float64,
                _q: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetIntervalDecimal) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *mut fmi3UInt64,
                _r: *mut fmi3UInt64,
                _q: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetIntervalFraction) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _s: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetShiftDecimal) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *mut fmi3UInt64,
                _r: *mut fmi3UInt64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetShiftFraction) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _i: *const fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetIntervalDecimal) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *const fmi3UInt64,
                _r: *const fmi3UInt64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetIntervalFraction) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _s: *const fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetShiftDecimal) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *const fmi3UInt64,
                _r: *const fmi3UInt64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetShiftFraction) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: fmi3Instance,
                _a: *mut fmi3Boolean,
                _b: *mut fmi3Boolean,
                _changed: *mut fmi3Boolean,
                _d: *mut fmi3Boolean,
                _e: *mut fmi3Boolean,
                _t: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::UpdateDiscreteStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: fmi3Instance,
                _n: fmi3Boolean,
                _e: *mut fmi3Boolean,
                _t: *mut fmi3Boolean,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::CompletedIntegratorStep) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, _t: fmi3Float64) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetTime) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: fmi3Instance,
                _x: *const fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::SetContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: fmi3Instance,
                _x: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetContinuousStateDerivatives) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: fmi3Instance,
                _x: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetEventIndicators) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: fmi3Instance,
                _x: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: fmi3Instance,
                _x: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetNominalsOfContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: fmi3Instance,
                _n: *mut usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetNumberOfEventIndicators) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: fmi3Instance,
                _n: *mut usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetNumberOfContinuousStates) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _o: *const fmi3Int32,
                _v: *mut fmi3Float64,
                _nv: usize,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::GetOutputDerivatives) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: fmi3Instance,
                _clock: fmi3ValueReference,
                _t: fmi3Float64,
            ) -> fmi3Status {
                unsafe { a::refused::<M>(c, Func3::ActivateModelPartition) }
            }
        }
    };
}
