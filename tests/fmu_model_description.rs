//! The committed model descriptions (modelDescription/modelDescription.xml of
//! Spudcan.fmu, the sand scene; modelDescription/SpudcanClay.xml, the clay
//! scene) are what the variable table renders with each scene's start
//! values, and their structure follows the FMI 2.0 schema's element order.

use mudline::fmi::model_description::{guid, render};
use mudline::fmi::setup::SpudcanScene;
use mudline::fmi::variables::{index_of, outputs, Causality, UNITS, VARIABLES};
use mudline::Scene;
use std::path::Path;

fn rendered(model: &str, scene: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("examples/scenes").join(scene);
    let s = SpudcanScene::new(Scene::from_file(&path).unwrap(), path).unwrap();
    render(model, &s)
}

#[test]
fn committed_model_descriptions_match_the_table() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (file, model, scene) in
        [("modelDescription.xml", "Spudcan", "spudcan_sand.toml"), ("SpudcanClay.xml", "SpudcanClay", "spudcan_clay.toml")]
    {
        let committed = std::fs::read_to_string(root.join("modelDescription").join(file)).unwrap_or_default();
        let want = rendered(model, scene);
        if committed != want {
            let line = committed.lines().zip(want.lines()).position(|(a, b)| a != b).unwrap_or(0);
            panic!(
                "modelDescription/{file} differs from src/fmi/variables.rs (first at line {}):\n  committed: {:?}\n  table:     {:?}\n\
                 regenerate it with `cargo run --release -p fmu-build -- --update-model-description` and commit it",
                line + 1,
                committed.lines().nth(line).unwrap_or(""),
                want.lines().nth(line).unwrap_or("")
            );
        }
    }
}

#[test]
fn elements_in_schema_order_and_everything_declared() {
    let x = rendered("Spudcan", "spudcan_sand.toml");
    let order = ["<CoSimulation", "<UnitDefinitions>", "<LogCategories>", "<DefaultExperiment", "<ModelVariables>", "<ModelStructure>"];
    let pos: Vec<usize> = order.iter().map(|e| x.find(e).unwrap_or_else(|| panic!("{e} missing"))).collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "element order {pos:?}");
    assert!(x.contains(&format!("guid=\"{}\"", guid())));
    for flag in ["canGetAndSetFMUstate=\"true\"", "canSerializeFMUstate=\"true\"", "canHandleVariableCommunicationStepSize=\"true\""] {
        assert!(x.contains(flag), "{flag}");
    }
    for v in VARIABLES {
        assert!(x.contains(&format!("name=\"{}\" valueReference=\"{}\"", v.name, v.vr)), "{}", v.name);
        if let Some(u) = v.unit {
            assert!(UNITS.iter().any(|d| d.name == u));
            assert!(x.contains(&format!("<Unit name=\"{u}\">")), "unit {u} not declared");
        }
    }
    for o in outputs() {
        assert!(x.contains(&format!("<Unknown index=\"{}\" dependencies=\"\"/>", index_of(o.id))), "{}", o.name);
    }
    // parameters carry the sand scene's values; the clay FMU's its own
    assert!(x.contains("<Real unit=\"deg\" min=\"0\" max=\"90\" start=\"31.5\"/>"));
    assert!(rendered("SpudcanClay", "spudcan_clay.toml").contains("<Real unit=\"deg\" min=\"0\" max=\"90\" start=\"23\"/>"));
    // no scene parameter (each FMU runs its own scene): the one String is the drainage model, the scene's
    assert_eq!(x.matches("<String").count(), 1);
    assert!(x.contains("<String start=\"drained\"/>"));
    assert!(rendered("SpudcanClay", "spudcan_clay.toml").contains("<String start=\"undrained\"/>"));
    let n_params = VARIABLES.iter().filter(|v| v.causality == Causality::Parameter).count();
    assert_eq!(x.matches("causality=\"parameter\" variability=\"fixed\" initial=\"exact\"").count(), n_params);
    // the derived damping is a calculated parameter (no start value), listed among the initial unknowns
    assert!(x.contains("name=\"spudcan_damping\" valueReference=\"14\""));
    assert!(x.contains("causality=\"calculatedParameter\" variability=\"fixed\" initial=\"calculated\">\n      <Real unit=\"N.s/m\"/>"));
    let damping = mudline::fmi::variables::index_of(mudline::fmi::variables::Id::SpudcanDamping);
    assert!(x.contains(&format!("<InitialUnknowns>\n      <Unknown index=\"{damping}\"/>")), "{x}");
}
