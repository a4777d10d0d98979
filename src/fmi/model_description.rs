//! `modelDescription.xml` and the FMU's HTML documentation, rendered from the
//! variable table, plus the GUID that ties the model description to the binary.
//!
//! Elements are written in the order of the FMI 2.0 schema
//! (`fmi2ModelDescription.xsd`): CoSimulation, UnitDefinitions,
//! LogCategories, DefaultExperiment, ModelVariables, ModelStructure.

use super::setup::SpudcanScene;
use super::variables::{index_of, outputs, start_value, Causality, LogCategory, Type, UNITS, VARIABLES};
use super::MODEL_IDENTIFIER;
use std::fmt::Write;

/// Capability flags of the `CoSimulation` element (name, value).
pub const CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    ("canHandleVariableCommunicationStepSize", "true"),
    ("canInterpolateInputs", "false"),
    ("maxOutputDerivativeOrder", "0"),
    ("canRunAsynchronuously", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    ("canNotUseMemoryManagementFunctions", "true"),
    ("canGetAndSetFMUstate", "true"),
    ("canSerializeFMUstate", "true"),
    ("providesDirectionalDerivative", "false"),
];

/// The GUID: an RFC 4122 name-based UUID (version 5, SHA-1) of everything in
/// the table and the capability flags that the binary depends on, with the
/// package version, in [`GUID_NAMESPACE`]; written in braces, as FMUs commonly
/// do. Start values are not in it: the binary reads them from the scene at
/// run time, so the FMUs of all scenes share it.
pub fn guid() -> String {
    let mut text = format!("{MODEL_IDENTIFIER} {}\n", env!("CARGO_PKG_VERSION"));
    for v in VARIABLES {
        let _ = writeln!(
            text,
            "{} {} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
            v.name, v.vr, v.ty, v.causality, v.variability, v.unit, v.min, v.max, v.scene_key
        );
    }
    for u in UNITS {
        let _ = writeln!(text, "{u:?}");
    }
    for c in LogCategory::ALL {
        let _ = writeln!(text, "{}", c.name());
    }
    for (k, v) in CAPABILITIES {
        let _ = writeln!(text, "{k}={v}");
    }
    format!("{{{}}}", uuid_text(&uuid_v5(&GUID_NAMESPACE, text.as_bytes())))
}

/// The namespace of [`guid`]'s UUIDs (a version 4 UUID, drawn once for mudline).
pub const GUID_NAMESPACE: [u8; 16] =
    [0x43, 0x9c, 0x6b, 0x11, 0xbc, 0xf6, 0x48, 0x0e, 0x8c, 0x40, 0xf0, 0x43, 0x6e, 0xd0, 0x43, 0xa4];

/// RFC 4122 §4.3: SHA-1 of namespace and name, the version nibble set to 5
/// and the variant bits to 10.
pub fn uuid_v5(namespace: &[u8; 16], name: &[u8]) -> [u8; 16] {
    let mut h = sha1_smol::Sha1::new();
    h.update(namespace);
    h.update(name);
    let d = h.digest().bytes();
    let mut u = [0u8; 16];
    u.copy_from_slice(&d[..16]);
    u[6] = (u[6] & 0x0f) | 0x50;
    u[8] = (u[8] & 0x3f) | 0x80;
    u
}

/// The 8-4-4-4-12 hex form.
pub fn uuid_text(u: &[u8; 16]) -> String {
    let h: String = u.iter().map(|b| format!("{b:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

/// Escapes text for an XML attribute value or element content.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\n' => o.push_str("&#10;"),
            c => o.push(c),
        }
    }
    o
}

/// `modelDescription.xml` of the FMU `model_name` running scene `s`, whose
/// values are the parameters' start values.
pub fn render(model_name: &str, s: &SpudcanScene) -> String {
    let mut x = String::new();
    let sim = &s.scene.simulation;
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<fmiModelDescription\n");
    let desc = format!(
        "Spudcan penetration into saturated soil (two-phase SPH, mudline), scene: {}. Velocity or load in, \
         penetration resistance and pore pressure out",
        s.scene.simulation.description
    );
    for (k, v) in [
        ("fmiVersion", "2.0".to_string()),
        ("modelName", model_name.to_string()),
        ("guid", guid()),
        ("description", desc),
        ("author", "mudline developers".to_string()),
        ("version", env!("CARGO_PKG_VERSION").to_string()),
        ("license", env!("CARGO_PKG_LICENSE").to_string()),
        ("generationTool", format!("mudline {} fmu-build", env!("CARGO_PKG_VERSION"))),
        ("variableNamingConvention", "flat".to_string()),
    ] {
        let _ = writeln!(x, "  {k}=\"{}\"", escape(&v));
    }
    x.truncate(x.len() - 1);
    x.push_str(">\n");

    let _ = writeln!(x, "  <CoSimulation\n    modelIdentifier=\"{MODEL_IDENTIFIER}\"");
    for (k, v) in CAPABILITIES {
        let _ = writeln!(x, "    {k}=\"{v}\"");
    }
    x.truncate(x.len() - 1);
    x.push_str("/>\n");

    x.push_str("  <UnitDefinitions>\n");
    for u in UNITS {
        let mut attrs = String::new();
        for (k, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(attrs, " {k}=\"{e}\"");
            }
        }
        if u.factor != 1.0 {
            let _ = write!(attrs, " factor=\"{}\"", u.factor);
        }
        let _ = writeln!(x, "    <Unit name=\"{}\">\n      <BaseUnit{attrs}/>\n    </Unit>", escape(u.name));
    }
    x.push_str("  </UnitDefinitions>\n");

    x.push_str("  <LogCategories>\n");
    for c in LogCategory::ALL {
        let _ = writeln!(x, "    <Category name=\"{}\" description=\"{}\"/>", c.name(), escape(c.description()));
    }
    x.push_str("  </LogCategories>\n");

    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        sim.end_time_s, s.scene.output.series_interval_s
    );

    x.push_str("  <ModelVariables>\n");
    for (i, v) in VARIABLES.iter().enumerate() {
        let _ = writeln!(x, "    <!-- {} -->", i + 1);
        let _ = write!(
            x,
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            escape(v.name),
            v.vr,
            escape(&describe(v)),
            v.causality.xml_name(),
            v.variability.xml_name()
        );
        if let Some(init) = v.initial() {
            let _ = write!(x, " initial=\"{init}\"");
        }
        x.push_str(">\n");
        let _ = write!(x, "      <{}", v.ty.xml_name());
        if let Some(u) = v.unit {
            let _ = write!(x, " unit=\"{}\"", escape(u));
        }
        if v.ty == Type::Real {
            if let Some(m) = v.min {
                let _ = write!(x, " min=\"{m}\"");
            }
            if let Some(m) = v.max {
                let _ = write!(x, " max=\"{m}\"");
            }
        }
        if v.has_start() {
            let start = start_value(v.id, s).expect("parameters and inputs have start values");
            let _ = write!(x, " start=\"{}\"", escape(&start.xml()));
        }
        x.push_str("/>\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n");

    x.push_str("  <ModelStructure>\n    <Outputs>\n");
    // No output depends directly on an input: inputs act through fmi2DoStep.
    for v in outputs() {
        let _ = writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", index_of(v.id));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    // outputs and calculated parameters, in index order
    for v in VARIABLES.iter().filter(|v| matches!(v.causality, Causality::Output | Causality::CalculatedParameter)) {
        let _ = writeln!(x, "      <Unknown index=\"{}\"/>", index_of(v.id));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// Description with the scene key a parameter sets.
fn describe(v: &super::variables::Variable) -> String {
    match (v.causality, v.scene_key) {
        (Causality::Parameter, Some(k)) => format!("{} (scene key {k})", v.description),
        _ => v.description.to_string(),
    }
}

/// `documentation/index.html` of the FMU `model_name` running the scene in
/// `resources/<scene_file>`: variables, units, modes, state handling.
/// One run and quantity of the measured cost table, `docs/spudcan/cost.csv`
/// (written by `scripts/spudcan_report.py` from `scripts/spudcan_runs.py`'s runs).
#[derive(Debug, Clone, PartialEq)]
pub struct CostRow {
    pub commit: String,
    pub spacing_m: f64,
    pub particles: u64,
    pub wall_s: f64,
    /// The depth the run reached (its wall time is that of the curve to there).
    pub to_d_over_d: f64,
    pub quantity: String,
    pub sph_kpa: f64,
    pub reference_kpa: f64,
    pub reference: String,
    pub relative_error: f64,
}

/// The rows of `cost.csv` whose `kind` is `kind` (sand, clay). The file is
/// plain comma-separated values without quoting (its texts hold no commas).
pub fn cost_rows(csv: &str, kind: &str) -> Result<Vec<CostRow>, String> {
    let mut lines = csv.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<&str> = lines.next().ok_or("cost table: empty")?.split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).ok_or(format!("cost table: no `{name}` column"));
    let [commit, k, dd, n, wall, to, q, sph, rf, src, err] =
        ["commit", "kind", "spacing_m", "particles", "wall_s", "to_d_over_d", "quantity", "sph_kpa", "reference_kpa", "reference", "relative_error"]
            .map(col);
    let (commit, k, dd, n, wall, to, q, sph, rf, src, err) = (commit?, k?, dd?, n?, wall?, to?, q?, sph?, rf?, src?, err?);
    let mut rows = Vec::new();
    for (line_no, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != head.len() {
            return Err(format!("cost table line {}: {} fields, the header has {}", line_no + 2, f.len(), head.len()));
        }
        if f[k] != kind {
            continue;
        }
        let num = |i: usize| f[i].parse::<f64>().map_err(|e| format!("cost table line {}: `{}`: {e}", line_no + 2, f[i]));
        rows.push(CostRow {
            commit: f[commit].to_string(),
            spacing_m: num(dd)?,
            particles: num(n)? as u64,
            wall_s: num(wall)?,
            to_d_over_d: num(to)?,
            quantity: f[q].to_string(),
            sph_kpa: num(sph)?,
            reference_kpa: num(rf)?,
            reference: f[src].to_string(),
            relative_error: num(err)?,
        });
    }
    Ok(rows)
}

/// The documentation's cost section: spacing → particles → wall time of the
/// scene's curve → error against the reference, the scene's spacing marked.
fn cost_html(h: &mut String, cost: &[CostRow], default_spacing_m: f64) {
    h.push_str("<h2>Cost and accuracy</h2>\n");
    let Some(first) = cost.first() else {
        h.push_str(
            "<p>No measured table is packed for this scene. <code>docs/spudcan/runs.md</code> in the repository has \
             the shipped scenes' (<code>scripts/spudcan_runs.py</code>).</p>\n",
        );
        return;
    };
    let _ = writeln!(
        h,
        "<p>The scene's penetration curve run with <code>mudline run</code> at each spacing (the <code>spacing</code> \
         parameter; 2 solver threads on a 2-core machine), measured at commit \
         {} by <code>scripts/spudcan_runs.py</code>. The error is |SPH / reference &minus; 1|; \
         <code>docs/spudcan.md</code> discusses each gap.</p>\n<table>\n<tr><th>spacing [m]</th><th>particles</th>\
         <th>wall [s] (to d/D)</th><th>quantity</th><th>SPH [kPa]</th><th>reference [kPa]</th><th>error</th></tr>",
        escape(&first.commit)
    );
    for r in cost {
        let mark = if (r.spacing_m - default_spacing_m).abs() < 1e-9 { " (this FMU's start value)" } else { "" };
        let _ = writeln!(
            h,
            "<tr><td>{}{mark}</td><td>{}</td><td>{:.0} ({:.2})</td><td>{}</td><td>{:.0}</td><td>{:.0} ({})</td><td>{:.2}</td></tr>",
            r.spacing_m,
            r.particles,
            r.wall_s,
            r.to_d_over_d,
            escape(&r.quantity),
            r.sph_kpa,
            r.reference_kpa,
            escape(&r.reference),
            r.relative_error
        );
    }
    h.push_str("</table>\n");
}

pub fn documentation_html(model_name: &str, scene_file: &str, s: &SpudcanScene, cost: &[CostRow]) -> String {
    let mut h = String::new();
    let _ = writeln!(h, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{} FMU</title>", escape(model_name));
    h.push_str(
        "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}\
         table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:left;vertical-align:top}\
         code{background:#f3f3f3}</style>\n</head>\n<body>\n",
    );
    let _ = writeln!(
        h,
        "<h1>{} FMU (FMI 2.0 Co-Simulation)</h1>\n<p>mudline {}: a rigid spudcan pushed into saturated soil, \
         computed by two-phase SPH (soil and water particles superimposed, coupled by pore pressure and Darcy drag). \
         The FMU is axisymmetric: forces and masses are those of the whole spudcan.</p>",
        escape(model_name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        h,
        "<h2>Scene</h2>\n<p>This FMU runs one scene, <code>resources/{}</code> ({}), and its parameters' start values \
         are that scene's: a parameter left unset and one set to its start value give the same run, so a master that \
         writes every start value runs this scene unchanged. Other scenes are other FMUs (<code>fmu-build</code> \
         makes <code>Spudcan.fmu</code> for the sand and <code>SpudcanClay.fmu</code> for the clay, and one for \
         any scene file with <code>--scene FILE --out NAME.fmu</code>).</p>",
        escape(scene_file),
        escape(&s.scene.simulation.description)
    );
    h.push_str(
        "<h2>Modes</h2>\n<ul>\n<li><b>Velocity control</b> (<code>load_control = false</code>): the spudcan moves \
         down at the input <code>velocity</code> (downward positive).</li>\n<li><b>Load control</b> \
         (<code>load_control = true</code>): the input <code>load</code> (downward positive) drives the spudcan by \
         Newton's law with mass <code>spudcan_mass</code> and linear damping <code>spudcan_damping</code> = \
         <code>spudcan_damping_ratio</code> &times; 2&radic;(E&middot;D&middot;m), a fraction of critical damping \
         against the soil's elastic stiffness (a calculated parameter: it follows E, D and m), speed \
         limited to the scene's <code>max_speed_m_s</code> (default 1 m/s). A scene whose spudcan is load-driven \
         keeps its own law (servo or Newton).</li>\n</ul>\n<p>Inputs are held constant over each communication \
         step; <code>fmi2DoStep(t, H)</code> advances exactly to t + H in CFL-limited solver steps, so any \
         communication step size works. Changing <code>diameter</code> scales the spudcan's heights and leg radius \
         in proportion; the modelled leg length and the tip's start elevation are kept.</p>\n",
    );
    h.push_str(
        "<h2>Errors</h2>\n<p>A bad parameter makes <code>fmi2ExitInitializationMode</code> return fmi2Error and logs \
         the variable, the scene key and the allowed range. A run that goes unstable makes <code>fmi2DoStep</code> \
         return fmi2Error with the solver's diagnosis; outputs are never returned non-finite with fmi2OK. After \
         fmi2Error the getters return the values of the last completed communication point, and \
         <code>fmi2SetFMUstate</code> or <code>fmi2Reset</code> recover the instance.</p>\n<h2>FMU state</h2>\n\
         <p><code>canGetAndSetFMUstate</code> and <code>canSerializeFMUstate</code>: a state holds the parameters, \
         inputs, time, the whole particle state and the outputs; after <code>fmi2SetFMUstate</code> the run \
         continues bit-identically, also from a state serialized to bytes and read back (the bytes carry a format \
         version, the GUID and a CRC-32, and are refused by a different build or when changed). A state is checked \
         in full before it is taken (array lengths, indices, finite values within the domain and the solver's \
         ranges, the scene's particle counts, masses and bodies); one that fails returns fmi2Error naming what is \
         wrong and leaves the instance as it was.</p>\n",
    );
    cost_html(&mut h, cost, s.scene.simulation.spacing_m);
    h.push_str("<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for v in VARIABLES {
        let start = if v.has_start() {
            start_value(v.id, s).map(|x| x.xml()).unwrap_or_default()
        } else {
            String::new()
        };
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(v.name),
            v.vr,
            v.ty.xml_name(),
            v.causality.xml_name(),
            v.unit.unwrap_or(if v.ty == Type::Real { "1" } else { "" }),
            escape(&start),
            escape(&describe(v))
        );
    }
    h.push_str("</table>\n<h2>Log categories</h2>\n<ul>\n");
    for c in LogCategory::ALL {
        let _ = writeln!(h, "<li><code>{}</code>: {}</li>", c.name(), escape(c.description()));
    }
    h.push_str(
        "</ul>\n<p>Warnings and errors are logged whatever <code>loggingOn</code> says; <code>loggingOn</code> and \
         <code>fmi2SetDebugLogging</code> switch categories on and off.</p>\n</body>\n</html>\n",
    );
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uuid_v5_matches_rfc_4122() {
        // Python's uuid.uuid5(uuid.NAMESPACE_DNS, "python.org")
        let dns = [0x6b, 0xa7, 0xb8, 0x10, 0x9d, 0xad, 0x11, 0xd1, 0x80, 0xb4, 0x00, 0xc0, 0x4f, 0xd4, 0x30, 0xc8];
        assert_eq!(uuid_text(&uuid_v5(&dns, b"python.org")), "886313e1-3b8a-5372-9b90-0c9aee199e5d");
    }

    #[test]
    fn the_guid_is_a_version_5_uuid_and_a_function_of_the_table() {
        let g = guid();
        assert_eq!(g, guid());
        let u = g.strip_prefix('{').and_then(|g| g.strip_suffix('}')).expect("braces");
        let parts: Vec<&str> = u.split('-').collect();
        assert_eq!(parts.iter().map(|p| p.len()).collect::<Vec<_>>(), [8, 4, 4, 4, 12], "{g}");
        assert!(u.chars().all(|c| c == '-' || c.is_ascii_hexdigit() && !c.is_ascii_uppercase()), "{g}");
        assert!(parts[2].starts_with('5'), "version 5: {g}");
        assert!(matches!(parts[3].as_bytes()[0], b'8' | b'9' | b'a' | b'b'), "RFC 4122 variant: {g}");
    }

    const COST: &str = "commit,kind,scene,spacing_m,particles,steps,wall_s,to_d_over_d,quantity,sph_kpa,reference_kpa,reference,relative_error\n\
        abc1234,sand,spudcan_sand,0.5,336,20901,7,0.67,resistance at d/D = 0.3,490,550,Wu et al. (2018),0.109\n\
        abc1234,sand,spudcan_sand,0.25,1344,41637,52,0.67,resistance at d/D = 0.3,600,550,Wu et al. (2018),0.0909\n\
        abc1234,clay,spudcan_clay,0.5,1500,61952,147,0.8,resistance at d/D = 0.8,261,184.7,ISO 19905-1,0.413\n";

    #[test]
    fn cost_rows_keep_one_kind_with_every_field() {
        let sand = cost_rows(COST, "sand").unwrap();
        assert_eq!(sand.len(), 2);
        assert_eq!(
            sand[1],
            CostRow {
                commit: "abc1234".into(),
                spacing_m: 0.25,
                particles: 1344,
                wall_s: 52.0,
                to_d_over_d: 0.67,
                quantity: "resistance at d/D = 0.3".into(),
                sph_kpa: 600.0,
                reference_kpa: 550.0,
                reference: "Wu et al. (2018)".into(),
                relative_error: 0.0909,
            }
        );
        assert_eq!(cost_rows(COST, "clay").unwrap()[0].reference, "ISO 19905-1");
        assert!(cost_rows(COST, "silt").unwrap().is_empty());
    }

    #[test]
    fn a_malformed_cost_table_is_refused_with_its_line() {
        let short = format!("{COST}abc1234,sand,spudcan_sand,0.5\n");
        assert!(cost_rows(&short, "sand").unwrap_err().contains("line 5: 4 fields"), "{:?}", cost_rows(&short, "sand"));
        let bad = COST.replace("1344", "many");
        assert!(cost_rows(&bad, "sand").unwrap_err().contains("`many`"));
        assert!(cost_rows("kind,spacing_m\n", "sand").unwrap_err().contains("no `commit` column"));
    }

    #[test]
    fn the_cost_section_marks_the_scenes_spacing() {
        let mut h = String::new();
        cost_html(&mut h, &cost_rows(COST, "sand").unwrap(), 0.25);
        assert!(h.contains("<tr><td>0.25 (this FMU's start value)</td><td>1344</td><td>52 (0.67)</td>"), "{h}");
        assert!(h.contains("<tr><td>0.5</td><td>336</td>"), "{h}");
        assert!(h.contains("commit abc1234"), "{h}");
        let mut none = String::new();
        cost_html(&mut none, &[], 0.25);
        assert!(none.contains("No measured table"), "{none}");
    }
}
