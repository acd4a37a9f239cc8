//! The checked-in modelDescription files are the generated ones (fails when stale), they
//! parse with an independent reader (`fmi-schema`), and the declaration is sound: unique
//! names, every value reference = its index, starts within their ranges.

use drillstring::fmi2::{xml, Causality, Fmi2Model, Kind};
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

#[test]
fn guid_follows_the_content() {
    // different models, different GUIDs; the same model, always the same GUID
    assert_ne!(xml::guid::<PlantFmu>(), xml::guid::<ControllerFmu>());
    assert_eq!(xml::guid::<PlantFmu>(), xml::guid::<PlantFmu>());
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
