//! The checked-in modelDescription files are the generated ones (fails when stale), they
//! parse with an independent reader (`fmi-schema`), and the declaration is sound: unique
//! names, every value reference = its index, starts within their ranges.

use drillstring::fmi2::{
    xml, Causality, DefaultExperiment, Fmi2Model, Kind, UnitDef, Variability, Variable,
};
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use fmi_schema::fmi2::Fmi2ModelDescription;
use std::collections::HashSet;
use std::str::FromStr;

fn check<M: Fmi2Model>() {
    let generated = xml::model_description::<M>().expect("a valid variable table");
    let path = format!(
        "{}/modelDescription/{}.xml",
        env!("CARGO_MANIFEST_DIR"),
        M::MODEL_IDENTIFIER
    );
    let golden = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        golden == generated,
        "{path} is stale: run `cargo run --release -p fmu_build -- --xml-only` and commit it"
    );
    let md = Fmi2ModelDescription::from_str(&generated).expect("fmi-schema parses it");
    assert_eq!(md.guid, xml::guid::<M>());
    assert_eq!(md.num_variables(), M::variables().len());
    let cs = md.co_simulation.as_ref().expect("CoSimulation element");
    assert_eq!(cs.model_identifier, M::MODEL_IDENTIFIER);
    let mut names = HashSet::new();
    for (vr, (v, sv)) in M::variables()
        .iter()
        .zip(&md.model_variables.variables)
        .enumerate()
    {
        assert!(names.insert(v.name), "duplicate variable name {}", v.name);
        assert_eq!(sv.name, v.name);
        assert_eq!(sv.value_reference as usize, vr);
        if let Kind::Real {
            start: Some(s),
            min,
            max,
            ..
        } = v.kind
        {
            assert!(
                min.is_none_or(|m| s >= m) && max.is_none_or(|m| s <= m),
                "{}",
                v.name
            );
        }
        if v.causality == Causality::Input || v.causality == Causality::Parameter {
            assert!(
                v.has_start() && v.has_setter(),
                "{} needs a start and a setter",
                v.name
            );
        }
    }
}

#[test]
fn plant_model_description_is_current_and_sound() {
    check::<PlantFmu>();
}

#[test]
fn controller_model_description_is_current_and_sound() {
    check::<ControllerFmu>();
}

/// Test models for the GUID: one small model declared several times, each declaration a
/// type. `$description`, `$u_start`, `$y_unit` and `$extra` change the model description;
/// `$gain` and `$state_version` change only the code behind it.
macro_rules! probe {
    ($name:ident, $description:expr, $u_start:expr, $y_unit:expr, $extra:expr, $gain:expr,
     $state_version:expr) => {
        #[derive(Clone, Debug)]
        struct $name {
            u: f64,
            y: f64,
        }
        impl Fmi2Model for $name {
            const MODEL_IDENTIFIER: &'static str = "Probe";
            const MODEL_NAME: &'static str = "Probe";
            const DESCRIPTION: &'static str = $description;
            const VERSION: &'static str = "1";
            const STATE_VERSION: u32 = $state_version;
            fn variables() -> &'static [Variable<Self>] {
                static BASE: &[Variable<$name>] = &[
                    Variable::real(
                        "u",
                        "Input",
                        Causality::Input,
                        Variability::Continuous,
                        |m: &$name| m.u,
                    )
                    .start_real($u_start, |m: &mut $name, v| m.u = v),
                    Variable::real(
                        "y",
                        "Output",
                        Causality::Output,
                        Variability::Continuous,
                        |m: &$name| m.y,
                    )
                    .unit($y_unit, None),
                    Variable::real(
                        "z",
                        "Another output",
                        Causality::Output,
                        Variability::Continuous,
                        |m: &$name| m.y,
                    ),
                ];
                if $extra {
                    BASE
                } else {
                    &BASE[..2]
                }
            }
            fn units() -> &'static [UnitDef] {
                static UNITS: &[UnitDef] = &[
                    UnitDef {
                        name: "s",
                        kg: 0,
                        m: 0,
                        s: 1,
                        rad: 0,
                        factor: 1.0,
                        display: &[],
                    },
                    UnitDef {
                        name: "m",
                        kg: 0,
                        m: 1,
                        s: 0,
                        rad: 0,
                        factor: 1.0,
                        display: &[],
                    },
                ];
                UNITS
            }
            fn default_experiment() -> DefaultExperiment {
                DefaultExperiment {
                    start_time: 0.0,
                    stop_time: 1.0,
                    step_size: 0.1,
                }
            }
            fn documentation() -> &'static str {
                "<p>probe</p>"
            }
            fn blank() -> Self {
                Self { u: 0.0, y: 0.0 }
            }
            fn initialize(&mut self) -> drillstring::fmi2::Fmi2Result {
                Ok(())
            }
            fn do_step(&mut self, _t: f64, _h: f64) -> drillstring::fmi2::Fmi2Result {
                self.y = $gain * self.u;
                Ok(())
            }
            fn write_state(&self, w: &mut drillstring::state_io::StateWriter) {
                w.f64(self.y);
            }
            fn read_state(
                &mut self,
                r: &mut drillstring::state_io::StateReader,
            ) -> Result<(), String> {
                self.y = r.finite()?;
                Ok(())
            }
        }
    };
}

probe!(Base, "probe", 0.0, "s", false, 1.0, 1);
probe!(OtherCode, "probe", 0.0, "s", false, 2.0, 7);
probe!(OtherDescription, "probe!", 0.0, "s", false, 1.0, 1);
probe!(OtherStart, "probe", 0.5, "s", false, 1.0, 1);
probe!(OtherUnit, "probe", 0.0, "m", false, 1.0, 1);
probe!(OneMoreVariable, "probe", 0.0, "s", true, 1.0, 1);

/// The document with its GUID attribute emptied: what the GUID is computed from.
fn without_guid(md: &str, guid: &str) -> String {
    let attr = format!("guid=\"{guid}\"");
    assert_eq!(md.matches(&attr).count(), 1, "one guid attribute");
    md.replace(&attr, "guid=\"\"")
}

#[test]
fn guid_changes_with_the_model_description_and_with_nothing_else() {
    let base = xml::guid::<Base>();
    // each change of the description (model attribute, start value, unit, variable list)
    // gives another GUID, and the probes differ from each other
    let changed = [
        xml::guid::<OtherDescription>(),
        xml::guid::<OtherStart>(),
        xml::guid::<OtherUnit>(),
        xml::guid::<OneMoreVariable>(),
    ];
    let all: HashSet<&String> = changed.iter().chain([&base]).collect();
    assert_eq!(all.len(), changed.len() + 1, "{base} {changed:?}");
    // another implementation (step law, state version) behind the same description: the same
    // description, the same GUID
    assert_eq!(
        xml::model_description::<OtherCode>(),
        xml::model_description::<Base>()
    );
    assert_eq!(xml::guid::<OtherCode>(), base);
    // the GUID is a function of the rest of the document alone: the checked-in description of
    // each FMU, its GUID emptied, gives that GUID again
    for (id, guid) in [
        ("DrillStringPlant", xml::guid::<PlantFmu>()),
        ("DrillStringController", xml::guid::<ControllerFmu>()),
    ] {
        let path = format!("{}/modelDescription/{id}.xml", env!("CARGO_MANIFEST_DIR"));
        let golden = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            xml::guid_of(without_guid(&golden, &guid).as_bytes()),
            guid,
            "{id}"
        );
    }
    assert_ne!(xml::guid::<PlantFmu>(), xml::guid::<ControllerFmu>());
}

#[test]
fn start_values_are_the_library_defaults() {
    use drillstring::control::controller::{ControllerInputs, ControllerParams};
    use drillstring::fmi2::instance::Instance;
    use drillstring::fmi2::logging::Logger;
    use drillstring::plant::PlantParams;
    let logger = || Logger::new(None, std::ptr::null_mut(), "t", false);
    let p = Instance::<PlantFmu>::new(logger(), String::new());
    assert_eq!(p.model.p, PlantParams::default());
    let c = Instance::<ControllerFmu>::new(logger(), String::new());
    assert_eq!(c.model.p, ControllerParams::default());
    assert_eq!(c.model.u, ControllerInputs::default());
}
