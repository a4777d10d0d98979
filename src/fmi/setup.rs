//! From the FMU's parameters to a validated [`Scene`]: finding the FMU's scene
//! (named by `resources/fmu.toml`), checking that it has what the FMU needs,
//! applying the parameter overrides, and the spudcan's motion law for the
//! inputs.

use super::variables::{by_id, Id, VARIABLES};
use crate::scene::{BodySection, Drainage, LoadMethod, MotionSection, Scene, SceneError, ShapeSection, SoilSection};
use crate::structures::Motion;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The body the FMU drives and reads.
pub const SPUDCAN_BODY: &str = "spudcan";

/// Spudcan mass used when the scene does not give one (its spudcan is not
/// load-driven by Newton's law) [kg].
pub const DEFAULT_SPUDCAN_MASS_KG: f64 = 1.0e5;

/// Speed limit in load control when the scene does not give one [m/s].
pub const DEFAULT_MAX_SPEED_M_S: f64 = 1.0;

/// A scene the FMU can run: it has soil, water and a spudcan-shaped body
/// named `spudcan`.
#[derive(Clone, Debug)]
pub struct SpudcanScene {
    pub scene: Scene,
    /// Index of the spudcan in `scene.bodies`.
    pub body: usize,
    /// The file it was read from.
    pub source: PathBuf,
}

impl SpudcanScene {
    pub fn new(scene: Scene, source: PathBuf) -> Result<Self, String> {
        let file = source.display();
        if scene.soil.is_none() || scene.water.is_none() {
            return Err(format!("scene {file}: the FMU needs a scene with both [soil] and [water]"));
        }
        let Some(body) = scene.body_index(SPUDCAN_BODY) else {
            return Err(format!("scene {file}: the FMU needs a body named `{SPUDCAN_BODY}`"));
        };
        if !matches!(scene.bodies[body].shape, ShapeSection::Spudcan { .. }) {
            return Err(format!("scene {file}: body `{SPUDCAN_BODY}` must have shape kind = \"spudcan\""));
        }
        Ok(Self { scene, body, source })
    }

    pub fn soil(&self) -> &SoilSection {
        self.scene.soil.as_ref().expect("checked in SpudcanScene::new")
    }

    pub fn body(&self) -> &BodySection {
        &self.scene.bodies[self.body]
    }

    pub fn diameter_m(&self) -> f64 {
        match &self.body().shape {
            ShapeSection::Spudcan { diameter_m, .. } => *diameter_m,
            ShapeSection::Polygon { .. } => unreachable!("checked in SpudcanScene::new"),
        }
    }

    /// Whether the scene drives its spudcan by load.
    pub fn load_controlled(&self) -> bool {
        matches!(self.body().motion, MotionSection::Load { .. })
    }

    /// The scene's Newton mass, or [`DEFAULT_SPUDCAN_MASS_KG`].
    pub fn spudcan_mass_kg(&self) -> f64 {
        match &self.body().motion {
            MotionSection::Load { mass_kg, .. } if *mass_kg > 0.0 => *mass_kg,
            _ => DEFAULT_SPUDCAN_MASS_KG,
        }
    }

    /// The scene's Newton damping as a fraction of critical damping
    /// ([`critical_damping`] at the scene's E, D and mass) when its spudcan is
    /// load-driven by Newton's law, else 1 (critical damping).
    pub fn spudcan_damping_ratio(&self) -> f64 {
        match &self.body().motion {
            MotionSection::Load { damping_n_s_m, method: LoadMethod::Newton, .. } => {
                let c = critical_damping(self.soil().youngs_modulus_pa, self.diameter_m(), self.spudcan_mass_kg());
                if c > 0.0 {
                    damping_n_s_m / c
                } else {
                    0.0
                }
            }
            _ => 1.0,
        }
    }

    /// Downward velocity of the scene's motion table at t = 0, or 0.
    pub fn start_velocity_m_s(&self) -> f64 {
        match &self.body().motion {
            MotionSection::Velocity { table } => {
                let rows: Vec<[f64; 2]> = table.iter().map(|r| [r[0], r[2]]).collect();
                let v = -crate::scene::interpolate_table(&rows, 0.0);
                v + 0.0 // no negative zero in the model description
            }
            _ => 0.0,
        }
    }

    /// Downward load of the scene's load table at t = 0, or 0.
    pub fn start_load_n(&self) -> f64 {
        match &self.body().motion {
            MotionSection::Load { table, .. } => crate::scene::interpolate_table(table, 0.0),
            _ => 0.0,
        }
    }
}

/// Where a scene named in `resources/fmu.toml` is: a built-in name (`sand`, `clay`:
/// `<resources>/<name>.toml`) or a TOML path, absolute or relative to the
/// resources folder. The working directory is never used.
pub fn resolve_scene(value: &str, resources: Option<&Path>) -> Result<PathBuf, String> {
    let value = value.trim();
    if value.is_empty() {
        return Err("scene = \"\": give a built-in scene name (sand, clay) or a scene TOML path".into());
    }
    let builtin = !value.contains(['/', '\\', '.']);
    let path = Path::new(value);
    if builtin {
        let Some(res) = resources else {
            return Err(format!(
                "scene = \"{value}\": a built-in scene is read from the FMU's resources folder, but the FMU was \
                 instantiated without a usable fmuResourceLocation"
            ));
        };
        let file = res.join(format!("{value}.toml"));
        if !file.is_file() {
            let found = packaged_scenes(res);
            return Err(format!(
                "scene = \"{value}\": the built-in scene {value}.toml is not packaged in this FMU (resources has: {})",
                if found.is_empty() { "no scenes".to_string() } else { found.join(", ") }
            ));
        }
        Ok(file)
    } else if path.is_absolute() {
        Ok(path.to_path_buf())
    } else {
        match resources {
            Some(res) => Ok(res.join(path)),
            None => Err(format!(
                "scene = \"{value}\": a relative path is resolved against the FMU's resources folder, but the FMU \
                 was instantiated without a usable fmuResourceLocation; give an absolute path"
            )),
        }
    }
}

/// Names of the `*.toml` scenes in a resources folder, sorted.
pub fn packaged_scenes(resources: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(resources)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml") && n != super::FMU_CONFIG_FILE)
        .collect();
    v.sort();
    v
}

/// Reads and checks the scene `value` names (see [`resolve_scene`]).
pub fn load_scene(value: &str, resources: Option<&Path>) -> Result<SpudcanScene, String> {
    let path = resolve_scene(value, resources)?;
    let scene = Scene::from_file(&path).map_err(|e| format!("scene = \"{value}\": {e}"))?;
    SpudcanScene::new(scene, path)
}

/// Parameter values the master has set (the others keep the scene's values).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Overrides {
    pub load_control: Option<bool>,
    pub drainage: Option<Drainage>,
    pub reals: BTreeMap<u32, f64>,
}

impl Overrides {
    pub fn real(&self, id: Id) -> Option<f64> {
        self.reals.get(&by_id(id).vr).copied()
    }
}

/// How the spudcan is driven after initialisation.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Control {
    /// Follows the `velocity` input.
    Velocity,
    /// Driven by the `load` input.
    Load(LoadLaw),
}

/// Parameters of load control (see `Body::update_velocity`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoadLaw {
    pub method: LoadMethod,
    pub gain: f64,
    pub mass_kg: f64,
    pub damping_n_s_m: f64,
    pub max_speed_m_s: f64,
}

impl Control {
    /// The spudcan's motion over a communication step with the inputs held.
    pub fn motion(&self, velocity_down_m_s: f64, load_down_n: f64) -> Motion {
        match self {
            Control::Velocity => Motion::Velocity { table: vec![[0.0, 0.0, -velocity_down_m_s]] },
            Control::Load(l) => Motion::Load {
                table: vec![[0.0, load_down_n]],
                method: l.method,
                gain: l.gain,
                mass_kg: l.mass_kg,
                damping_n_s_m: l.damping_n_s_m,
                max_speed_m_s: l.max_speed_m_s,
            },
        }
    }
}

/// A scene with the parameter overrides applied, validated, plus how its
/// spudcan is driven. Errors name the FMU variable and the scene key.
pub fn configure(base: &SpudcanScene, o: &Overrides, velocity: f64, load: f64) -> Result<(Scene, Control), String> {
    let mut scene = base.scene.clone();
    let bi = base.body;
    if let Some(d) = o.drainage {
        if d != base.soil().drainage {
            scene.set_drainage(d).map_err(|e| format!("drainage = \"{}\" (scene key soil.drainage): {}: {}", d.name(), e.key, e.message))?;
        }
    }
    let real = |id: Id, scene_value: f64| o.real(id).unwrap_or(scene_value);
    scene.simulation.spacing_m = real(Id::Spacing, scene.simulation.spacing_m);
    {
        let soil = scene.soil.as_mut().expect("checked in SpudcanScene::new");
        soil.friction_angle_deg = real(Id::FrictionAngle, soil.friction_angle_deg);
        soil.dilatancy_angle_deg = real(Id::DilatancyAngle, soil.dilatancy_angle_deg);
        soil.cohesion_pa = real(Id::Cohesion, soil.cohesion_pa);
        soil.youngs_modulus_pa = real(Id::YoungsModulus, soil.youngs_modulus_pa);
        soil.poisson_ratio = real(Id::PoissonRatio, soil.poisson_ratio);
        soil.porosity = real(Id::Porosity, soil.porosity);
        soil.permeability_m_s = real(Id::Permeability, soil.permeability_m_s);
        soil.grain_density_kg_m3 = real(Id::GrainDensity, soil.grain_density_kg_m3);
    }
    let youngs = scene.soil.as_ref().map(|s| s.youngs_modulus_pa).unwrap_or(0.0);
    let body = &mut scene.bodies[bi];
    body.soil_friction = real(Id::InterfaceFriction, body.soil_friction);
    if let Some(d_new) = o.real(Id::Diameter) {
        if let ShapeSection::Spudcan { diameter_m, underside_height_m, widest_height_m, upper_height_m, leg_radius_m, .. } =
            &mut body.shape
        {
            // Proportional scaling of the can; the modelled leg length and the tip elevation are kept.
            let f = d_new / *diameter_m;
            if f.is_finite() && f > 0.0 {
                *underside_height_m *= f;
                *widest_height_m *= f;
                *upper_height_m *= f;
                *leg_radius_m *= f;
            }
            *diameter_m = d_new;
        }
    }
    let d_now = match &body.shape {
        ShapeSection::Spudcan { diameter_m, .. } => *diameter_m,
        ShapeSection::Polygon { .. } => f64::NAN,
    };
    let load_control = o.load_control.unwrap_or(base.load_controlled());
    let mass = real(Id::SpudcanMass, base.spudcan_mass_kg());
    let ratio = real(Id::SpudcanDampingRatio, base.spudcan_damping_ratio());
    if !(ratio.is_finite() && ratio >= 0.0) {
        return Err(format!("spudcan_damping_ratio (scene key bodies[{bi}].motion.damping_n_s_m) = {ratio}: must be ≥ 0"));
    }
    let damping = ratio * critical_damping(youngs, d_now, mass);
    let control = if load_control {
        let law = match &body.motion {
            MotionSection::Load { method, gain, max_speed_m_s, .. } => LoadLaw {
                method: *method,
                gain: *gain,
                mass_kg: mass,
                damping_n_s_m: damping,
                max_speed_m_s: *max_speed_m_s,
            },
            _ => LoadLaw {
                method: LoadMethod::Newton,
                gain: 0.01,
                mass_kg: mass,
                damping_n_s_m: damping,
                max_speed_m_s: DEFAULT_MAX_SPEED_M_S,
            },
        };
        body.motion = MotionSection::Load {
            table: vec![[0.0, load]],
            method: law.method,
            gain: law.gain,
            mass_kg: law.mass_kg,
            damping_n_s_m: law.damping_n_s_m,
            max_speed_m_s: law.max_speed_m_s,
        };
        // The scene check does not require a mass for the servo law; the FMU does.
        if !(mass.is_finite() && mass > 0.0) {
            return Err(format!("spudcan_mass (scene key bodies[{bi}].motion.mass_kg) = {mass}: must be > 0"));
        }
        Control::Load(law)
    } else {
        body.motion = MotionSection::Velocity { table: vec![[0.0, 0.0, -velocity]] };
        if !(mass.is_finite() && mass > 0.0) {
            return Err(format!("spudcan_mass (scene key bodies[{bi}].motion.mass_kg) = {mass}: must be > 0"));
        }
        Control::Velocity
    };
    scene.validate().map_err(|e| describe(&e, bi, &base.source))?;
    Ok((scene, control))
}

/// The damping load control uses with these overrides (`spudcan_damping`,
/// a calculated parameter: the ratio times critical damping at the current E,
/// D and mass) [N·s/m].
pub fn effective_damping(base: &SpudcanScene, o: &Overrides) -> f64 {
    let ratio = o.real(Id::SpudcanDampingRatio).unwrap_or(base.spudcan_damping_ratio());
    let e = o.real(Id::YoungsModulus).unwrap_or(base.soil().youngs_modulus_pa);
    let d = o.real(Id::Diameter).unwrap_or(base.diameter_m());
    let m = o.real(Id::SpudcanMass).unwrap_or(base.spudcan_mass_kg());
    ratio * critical_damping(e, d, m)
}

/// Critical damping of the spudcan mass against the soil's elastic stiffness
/// E·D, 2 √(E D m) [N·s/m] (0 where that is not a finite number).
pub fn critical_damping(youngs_pa: f64, diameter_m: f64, mass_kg: f64) -> f64 {
    let c = 2.0 * (youngs_pa * diameter_m * mass_kg).sqrt();
    if c.is_finite() {
        c
    } else {
        0.0
    }
}

/// A scene error in the FMU's terms: the variable that set the key, if any.
pub fn describe(e: &SceneError, body: usize, source: &Path) -> String {
    for v in VARIABLES {
        if let Some(key) = v.scene_key {
            let key = key.replace("bodies[spudcan]", &format!("bodies[{body}]"));
            if e.key == key || (v.id == Id::Diameter && e.key.starts_with(&format!("bodies[{body}].shape"))) {
                return format!("{} (scene key {}) {}", v.name, e.key, e.message);
            }
        }
    }
    format!("scene {}: {}: {}", source.display(), e.key, e.message)
}
