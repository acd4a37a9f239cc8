//! modelDescription.xml generated from the model's one variable declaration.
//!
//! Written with `quick-xml` events (never by string concatenation). `fmi-schema` 0.8 was the
//! first choice but its FMI 2.0 `Real` element has no `unit`, `displayUnit`, `min` or `max`
//! attributes, and it has no `CoSimulation` capability flags we need, so it cannot express this
//! interface; the integration tests use it to read the generated file back instead.
//!
//! The GUID is derived from the content: SHA-256 of the document written with an empty GUID.

use crate::model::{Causality, Fmi2Model, Initial, Kind, Variability};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use sha2::{Digest, Sha256};

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn num(x: f64) -> String {
    // Rust's shortest round-trip representation: deterministic and exact
    format!("{x:?}")
}

struct Doc {
    w: Writer<Vec<u8>>,
}

impl Doc {
    fn open(&mut self, tag: &str, attrs: &[(&str, String)]) {
        let mut e = BytesStart::new(tag);
        for (k, v) in attrs {
            e.push_attribute((*k, v.as_str()));
        }
        self.w.write_event(Event::Start(e)).expect("write to Vec");
    }
    fn empty(&mut self, tag: &str, attrs: &[(&str, String)]) {
        let mut e = BytesStart::new(tag);
        for (k, v) in attrs {
            e.push_attribute((*k, v.as_str()));
        }
        self.w.write_event(Event::Empty(e)).expect("write to Vec");
    }
    fn close(&mut self, tag: &str) {
        self.w
            .write_event(Event::End(BytesEnd::new(tag)))
            .expect("write to Vec");
    }

    /// The root element opened and the co-simulation capabilities.
    fn header<M: Fmi2Model>(&mut self, guid: &str) {
        self.open(
            "fmiModelDescription",
            &[
                ("fmiVersion", "2.0".into()),
                ("modelName", M::MODEL_NAME.into()),
                ("guid", guid.into()),
                ("description", M::DESCRIPTION.into()),
                ("version", M::VERSION.into()),
                ("generationTool", M::GENERATION_TOOL.into()),
                ("variableNamingConvention", "flat".into()),
                ("numberOfEventIndicators", "0".into()),
            ],
        );
        self.empty(
            "CoSimulation",
            &[
                ("modelIdentifier", M::MODEL_IDENTIFIER.into()),
                ("needsExecutionTool", "false".into()),
                ("canHandleVariableCommunicationStepSize", "true".into()),
                ("canInterpolateInputs", "false".into()),
                ("maxOutputDerivativeOrder", "0".into()),
                ("canRunAsynchronuously", "false".into()),
                ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
                ("canNotUseMemoryManagementFunctions", "true".into()),
                ("canGetAndSetFMUstate", "true".into()),
                ("canSerializeFMUstate", "true".into()),
                ("providesDirectionalDerivative", "false".into()),
            ],
        );
    }
    /// The units of the variables, with their display units.
    fn unit_definitions<M: Fmi2Model>(&mut self) {
        self.open("UnitDefinitions", &[]);
        for u in M::units() {
            self.open("Unit", &[("name", u.name.into())]);
            let mut base = Vec::new();
            for (k, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
                if e != 0 {
                    base.push((k, e.to_string()));
                }
            }
            if u.factor != 1.0 {
                base.push(("factor", num(u.factor)));
            }
            self.empty("BaseUnit", &base);
            for (name, factor) in u.display {
                self.empty(
                    "DisplayUnit",
                    &[("name", (*name).into()), ("factor", num(*factor))],
                );
            }
            self.close("Unit");
        }
        self.close("UnitDefinitions");
    }
    /// The log categories and the default experiment.
    fn log_categories_and_experiment<M: Fmi2Model>(&mut self) {
        self.open("LogCategories", &[]);
        for c in M::LOG_CATEGORIES {
            self.empty(
                "Category",
                &[
                    ("name", c.name().into()),
                    ("description", c.description().into()),
                ],
            );
        }
        self.close("LogCategories");
        let de = M::default_experiment();
        self.empty(
            "DefaultExperiment",
            &[
                ("startTime", num(de.start_time)),
                ("stopTime", num(de.stop_time)),
                ("stepSize", num(de.step_size)),
            ],
        );
    }
    /// One `ScalarVariable` per variable, value reference = index - 1.
    fn model_variables<M: Fmi2Model>(&mut self) {
        self.open("ModelVariables", &[]);
        for (vr, v) in M::variables().iter().enumerate() {
            self.w
                .write_event(Event::Comment(quick_xml::events::BytesText::new(&format!(
                    " index {} ",
                    vr + 1
                ))))
                .expect("write to Vec");
            let mut attrs = vec![
                ("name", v.name.to_string()),
                ("valueReference", vr.to_string()),
                ("description", v.description.to_string()),
                ("causality", causality(v.causality).into()),
                ("variability", variability(v.variability).into()),
            ];
            // `initial` (FMI 2.0.4 section 2.2.7): written for calculated parameters, outputs
            // and locals (cases C and E, where it says whether the start value is the initial
            // value); omitted for parameters and constants (A and B: always exact, the
            // default) and inputs (D: not allowed)
            if matches!(
                v.causality,
                Causality::CalculatedParameter | Causality::Output | Causality::Local
            ) {
                let initial = match v.initial() {
                    Some(Initial::Exact) => "exact",
                    Some(Initial::Approx) => "approx",
                    _ => "calculated",
                };
                attrs.push(("initial", initial.into()));
            }
            self.open("ScalarVariable", &attrs);
            self.type_element(&v.kind);
            self.close("ScalarVariable");
        }
        self.close("ModelVariables");
    }
    /// The type element of a variable (`Real`, `Integer`, `Boolean`) with its attributes.
    fn type_element<M>(&mut self, kind: &Kind<M>) {
        match *kind {
            Kind::Real {
                start,
                min,
                max,
                unit,
                display_unit,
                ..
            } => {
                let mut a = Vec::new();
                if let Some(u) = unit {
                    a.push(("unit", u.to_string()));
                }
                if let Some(u) = display_unit {
                    a.push(("displayUnit", u.to_string()));
                }
                if let Some(x) = start {
                    a.push(("start", num(x)));
                }
                if let Some(x) = min {
                    a.push(("min", num(x)));
                }
                if let Some(x) = max {
                    a.push(("max", num(x)));
                }
                self.empty("Real", &a);
            }
            Kind::Integer {
                start, min, max, ..
            } => {
                let mut a = Vec::new();
                if let Some(x) = start {
                    a.push(("start", x.to_string()));
                }
                if let Some(x) = min {
                    a.push(("min", x.to_string()));
                }
                if let Some(x) = max {
                    a.push(("max", x.to_string()));
                }
                self.empty("Integer", &a);
            }
            Kind::Boolean { start, .. } => {
                let a: Vec<(&str, String)> = start
                    .map(|b| ("start", b.to_string()))
                    .into_iter()
                    .collect();
                self.empty("Boolean", &a);
            }
        }
    }
    /// The outputs and initial unknowns.
    fn model_structure<M: Fmi2Model>(&mut self) {
        self.open("ModelStructure", &[]);
        let vars = M::variables();
        let outputs: Vec<usize> = (0..vars.len())
            .filter(|&i| vars[i].causality == Causality::Output)
            .collect();
        if !outputs.is_empty() {
            self.open("Outputs", &[]);
            // Outputs change only inside fmi2DoStep: no direct feedthrough from any input.
            for i in &outputs {
                self.empty(
                    "Unknown",
                    &[
                        ("index", (i + 1).to_string()),
                        ("dependencies", String::new()),
                    ],
                );
            }
            self.close("Outputs");
        }
        let initial_unknowns: Vec<usize> = (0..vars.len())
            .filter(|&i| {
                let v = &vars[i];
                v.causality == Causality::CalculatedParameter
                    || (v.causality == Causality::Output
                        && matches!(
                            v.initial(),
                            Some(Initial::Calculated) | Some(Initial::Approx)
                        ))
            })
            .collect();
        if !initial_unknowns.is_empty() {
            self.open("InitialUnknowns", &[]);
            // dependencies omitted: each may depend on every parameter (conservative and valid)
            for i in initial_unknowns {
                self.empty("Unknown", &[("index", (i + 1).to_string())]);
            }
            self.close("InitialUnknowns");
        }
        self.close("ModelStructure");
    }
}

fn write<M: Fmi2Model>(guid: &str) -> Vec<u8> {
    let mut d = Doc {
        w: Writer::new_with_indent(Vec::new(), b' ', 2),
    };
    d.w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("write to Vec");
    d.header::<M>(guid);
    d.unit_definitions::<M>();
    d.log_categories_and_experiment::<M>();
    d.model_variables::<M>();
    d.model_structure::<M>();
    d.close("fmiModelDescription");
    let mut out = d.w.into_inner();
    out.push(b'\n');
    out
}

/// The GUID: SHA-256 of the document written with an empty GUID, formatted as a UUID.
pub fn guid<M: Fmi2Model>() -> String {
    guid_of(&write::<M>(""))
}

/// The GUID of a modelDescription document written with an empty GUID (`guid=""`): its
/// SHA-256, formatted as a UUID.
pub fn guid_of(document: &[u8]) -> String {
    let digest = Sha256::digest(document);
    let h: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// Every variable declaration checked against FMI 2.0 ([`Variable::check`]
/// (crate::Variable::check)): the problems, one per line.
pub fn check<M: Fmi2Model>() -> Result<(), String> {
    let problems: Vec<String> = M::variables()
        .iter()
        .filter_map(|v| v.check().err())
        .collect();
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{}: the variable table is not valid FMI 2.0:\n{}",
            M::MODEL_IDENTIFIER,
            problems.join("\n")
        ))
    }
}

/// The complete modelDescription.xml, or why the variable table cannot have one.
pub fn model_description<M: Fmi2Model>() -> Result<String, String> {
    check::<M>()?;
    Ok(String::from_utf8(write::<M>(&guid::<M>())).expect("quick-xml writes UTF-8"))
}

// ---- FMI 3.0 -------------------------------------------------------------------------------
//
// The FMI 3.0 modelDescription of the same variable table: the units, log categories and
// default experiment are written as for FMI 2.0 (the elements are the same); the variables are
// `Float64`, `Int32` and `Boolean` elements with the value reference of FMI 2.0 (the index in
// the table); `instantiationToken` is the FMI 2.0 GUID, so one table has one identity.

impl Doc {
    fn header_fmi3<M: Fmi2Model>(&mut self, token: &str) {
        self.open(
            "fmiModelDescription",
            &[
                ("fmiVersion", "3.0".into()),
                ("modelName", M::MODEL_NAME.into()),
                ("instantiationToken", token.into()),
                ("description", M::DESCRIPTION.into()),
                ("version", M::VERSION.into()),
                ("generationTool", M::GENERATION_TOOL.into()),
                ("variableNamingConvention", "flat".into()),
            ],
        );
        // what FMI 3.0 adds to co-simulation is declared absent: no event mode, no early
        // return, no intermediate update, no output derivatives (the refusals of
        // `fmi3::state_machine`)
        self.empty(
            "CoSimulation",
            &[
                ("modelIdentifier", M::MODEL_IDENTIFIER.into()),
                ("needsExecutionTool", "false".into()),
                ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
                ("canGetAndSetFMUState", "true".into()),
                ("canSerializeFMUState", "true".into()),
                ("providesDirectionalDerivatives", "false".into()),
                ("providesAdjointDerivatives", "false".into()),
                ("providesPerElementDependencies", "false".into()),
                ("canHandleVariableCommunicationStepSize", "true".into()),
                ("maxOutputDerivativeOrder", "0".into()),
                ("providesIntermediateUpdate", "false".into()),
                ("mightReturnEarlyFromDoStep", "false".into()),
                ("canReturnEarlyAfterIntermediateUpdate", "false".into()),
                ("hasEventMode", "false".into()),
                ("providesEvaluateDiscreteStates", "false".into()),
            ],
        );
    }

    fn model_variables_fmi3<M: Fmi2Model>(&mut self) {
        self.open("ModelVariables", &[]);
        // FMI 3.0 requires exactly one independent variable: the time, after the table's
        // value references (it is read with fmi3GetFloat64 and never set)
        self.empty(
            "Float64",
            &[
                ("name", "time".into()),
                ("valueReference", time_value_reference::<M>().to_string()),
                ("description", "Simulation time".into()),
                ("causality", "independent".into()),
                ("variability", "continuous".into()),
            ],
        );
        for (vr, v) in M::variables().iter().enumerate() {
            let mut a = vec![
                ("name", v.name.to_string()),
                ("valueReference", vr.to_string()),
                ("description", v.description.to_string()),
                ("causality", causality(v.causality).into()),
                ("variability", variability(v.variability).into()),
            ];
            // `initial` as for FMI 2.0 (FMI 3.0.1 section 2.4.7.5 has the same table)
            if matches!(
                v.causality,
                Causality::CalculatedParameter | Causality::Output | Causality::Local
            ) {
                let initial = match v.initial() {
                    Some(Initial::Exact) => "exact",
                    Some(Initial::Approx) => "approx",
                    _ => "calculated",
                };
                a.push(("initial", initial.into()));
            }
            let tag = match v.kind {
                Kind::Real {
                    start,
                    min,
                    max,
                    unit,
                    display_unit,
                    ..
                } => {
                    a.extend(unit.map(|u| ("unit", u.to_string())));
                    a.extend(display_unit.map(|u| ("displayUnit", u.to_string())));
                    a.extend(start.map(|x| ("start", num(x))));
                    a.extend(min.map(|x| ("min", num(x))));
                    a.extend(max.map(|x| ("max", num(x))));
                    "Float64"
                }
                Kind::Integer {
                    start, min, max, ..
                } => {
                    a.extend(start.map(|x| ("start", x.to_string())));
                    a.extend(min.map(|x| ("min", x.to_string())));
                    a.extend(max.map(|x| ("max", x.to_string())));
                    "Int32"
                }
                Kind::Boolean { start, .. } => {
                    a.extend(start.map(|b| ("start", b.to_string())));
                    "Boolean"
                }
            };
            self.empty(tag, &a);
        }
        self.close("ModelVariables");
    }

    /// Outputs (no direct feedthrough: they change only in `fmi3DoStep`) and the initial
    /// unknowns, chosen as for FMI 2.0, by value reference.
    fn model_structure_fmi3<M: Fmi2Model>(&mut self) {
        self.open("ModelStructure", &[]);
        let vars = M::variables();
        for (vr, v) in vars.iter().enumerate() {
            if v.causality == Causality::Output {
                self.empty(
                    "Output",
                    &[
                        ("valueReference", vr.to_string()),
                        ("dependencies", String::new()),
                    ],
                );
            }
        }
        for (vr, v) in vars.iter().enumerate() {
            let unknown = v.causality == Causality::CalculatedParameter
                || (v.causality == Causality::Output
                    && matches!(v.initial(), Some(Initial::Calculated | Initial::Approx)));
            if unknown {
                self.empty("InitialUnknown", &[("valueReference", vr.to_string())]);
            }
        }
        self.close("ModelStructure");
    }
}

/// The value reference of FMI 3.0's independent variable `time`: the one after the table's.
pub fn time_value_reference<M: Fmi2Model>() -> u32 {
    M::variables().len() as u32
}

/// The complete FMI 3.0 modelDescription.xml of the same variable table, or why it cannot
/// have one (the checks of FMI 2.0, whose rules FMI 3.0 keeps for these types).
pub fn model_description_fmi3<M: Fmi2Model>() -> Result<String, String> {
    check::<M>()?;
    let mut d = Doc {
        w: Writer::new_with_indent(Vec::new(), b' ', 2),
    };
    d.w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("write to Vec");
    d.header_fmi3::<M>(&guid::<M>());
    d.unit_definitions::<M>();
    d.log_categories_and_experiment::<M>();
    d.model_variables_fmi3::<M>();
    d.model_structure_fmi3::<M>();
    d.close("fmiModelDescription");
    let mut out = d.w.into_inner();
    out.push(b'\n');
    Ok(String::from_utf8(out).expect("quick-xml writes UTF-8"))
}
