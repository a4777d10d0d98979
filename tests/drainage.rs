//! The drainage models of `soil.drainage` (drained, undrained, coupled).
//!
//! - Undrained element in r–z: an oedometer column (axis, free-slip outer
//!   wall and base, c large so it stays elastic) loaded by a smooth plate to
//!   20 kPa. The excess pore pressure follows the mean total stress with
//!   Skempton's B = 1/(1 + n K'/Kf): Δu = B Δσm, Δσm = Δp' + Δu, within 2 %,
//!   for the undrained model and for the coupled model at k → 0 (1e-9 m/s),
//!   whose plate is sealed against its pore water.
//! - Drained soil under still water at rest holds its buoyant geostatic
//!   stress.
//! - The scene keys' errors name the key.

mod common;

use mudline::{Scene, Simulation};

/// The oedometer column: r ≤ 1 m, 1 m of soil at Δd 0.1 m, its plate loaded
/// to 20 kPa over 0.1 s (Newton's law, damped below critical), sampled at
/// mid-height. Water: Kf = ρ̃ cf² = 1000 × 141.42² = 20.0 MPa; soil E 10 MPa,
/// ν 0.3 (K' = 8.33 MPa), n 0.4: B = 1/(1 + 0.4 · 8.33/20.0) = 0.857.
const OEDOMETER: &str = r#"
[simulation]
geometry = "axisymmetric"
spacing_m = 0.1             # [m]
end_time_s = 0.3            # [s]
gravity_m_s2 = 9.81         # [m/s²]
[domain]
x_min_m = 0.0
x_max_m = 1.0
z_min_m = 0.0
z_max_m = 1.6
left = "axis"
right = "free_slip"
bottom = "free_slip"
top = "open"
[water]
density_kg_m3 = 1000.0
sound_speed_m_s = 141.42    # Kf = 20.0 MPa [m/s]
reference_level_m = 1.0     # [m]
regions = []
[soil]
grain_density_kg_m3 = 2650.0
porosity = 0.4
youngs_modulus_pa = 10.0e6
poisson_ratio = 0.3
friction_angle_deg = 30.0
dilatancy_angle_deg = 0.0
cohesion_pa = 1.0e6         # elastic throughout [Pa]
permeability_m_s = 1.0e-9   # [m/s]
k0 = 1.0
drainage = "undrained"
[[soil.regions]]
x_m = [0.0, 1.0]
z_m = [0.0, 1.0]
[[bodies]]
name = "plate"
contacts_water = false
soil_friction = 0.0
normal = "predictor"
[bodies.shape]
kind = "polygon"
points_m = [[0.0, 1.0], [1.2, 1.0], [1.2, 1.2], [0.0, 1.2]]
[bodies.motion]
kind = "load"
method = "newton"
table = [[0.0, 0.0], [0.1, 62831.85]]   # 20 kPa over π (1 m)² [N]
mass_kg = 2000.0
damping_n_s_m = 0.6e6       # 0.5 of critical on the undrained column [N·s/m]
max_speed_m_s = 0.1
[[probes]]
name = "u"
kind = "excess_pore_pressure"
x_m = 0.45
z_m = 0.5
[[probes]]
name = "p_eff"
kind = "effective_stress"
x_m = 0.45
z_m = 0.5
measure = "mean"
"#;

const B: f64 = 1.0 / (1.0 + 0.4 * (10.0e6 / (3.0 * (1.0 - 2.0 * 0.3))) / (1000.0 * 141.42 * 141.42));

/// Δu / (Δp' + Δu) at mid-height at the end of the run (after the load ramp).
fn measured_b(scene: Scene) -> (f64, f64, f64) {
    let mut sim = Simulation::new(scene).unwrap();
    let probe = |sim: &Simulation| {
        let v = mudline::probes::values(sim);
        (v[0], v[1])
    };
    let (u0, p0) = probe(&sim);
    let end = sim.end_time_s();
    sim.advance_to(end).unwrap();
    let (u1, p1) = probe(&sim);
    let (du, dp) = (u1 - u0, p1 - p0);
    (du / (du + dp), du, dp)
}

#[test]
fn undrained_element_pore_pressure_is_b_times_the_mean_stress() {
    let (b, du, dp) = measured_b(Scene::from_toml(OEDOMETER).unwrap());
    eprintln!("undrained: Δu = {du:.0} Pa, Δp' = {dp:.0} Pa, Δu/Δσm = {b:.4} (B = {B:.4})");
    assert!(du > 10.0e3, "the load reached the pore water: Δu = {du} Pa");
    assert!((b / B - 1.0).abs() < 0.02, "Δu/Δσm = {b:.4}, B = {B:.4}");
}

/// The coupled element's plate is sealed (it also pushes the pore water), as an
/// undrained test's boundaries are. With the plate on the skeleton alone the
/// pore water's surface under it is free, a drained top, and the column drains
/// far faster than k allows: Δu/Δσm 0.907 at 0.3 s, and with the load ramped
/// over 1 s 0.878 / 0.793 / 0.680 at 1 / 2 / 5 s (δ-SPH carries part of it:
/// without it 0.915 / 0.919 / 0.855), at Δd 0.1 m; at 0.3 s it is 0.857 / 0.858
/// at Δd 0.05 / 0.025 m. Sealed, it is 0.863 at 0.3 s and drifts to 0.846 at 3 s.
#[test]
fn coupled_element_at_small_k_pore_pressure_is_b_times_the_mean_stress() {
    let text = OEDOMETER
        .replace("regions = []", "[[water.regions]]\nx_m = [0.0, 1.0]\nz_m = [0.0, 1.0]")
        .replace("drainage = \"undrained\"", "drainage = \"coupled\"")
        .replace("contacts_water = false", "contacts_water = true");
    let scene = Scene::from_toml(&text).unwrap();
    assert_eq!(scene.soil.as_ref().unwrap().drainage, mudline::scene::Drainage::Coupled);
    let (b, du, dp) = measured_b(scene);
    eprintln!("coupled, k = 1e-9 m/s: Δu = {du:.0} Pa, Δp' = {dp:.0} Pa, Δu/Δσm = {b:.4} (B = {B:.4})");
    assert!((b / B - 1.0).abs() < 0.02, "Δu/Δσm = {b:.4}, B = {B:.4}");
}

/// Drained soil under still water (the hydrostatic scene's soil, its free
/// water replaced by still water to the same level) at rest: after 2 s its
/// σ'zz at the base is within 1 % of the buoyant overburden
/// ∫ (1 − n)(ρ̃s − ρ̃f(z)) g dz, and every soil particle moves less than 1 mm/s.
#[test]
fn drained_soil_under_still_water_stays_at_rest() {
    let text = std::fs::read_to_string(common::scene_path("hydrostatic.toml")).unwrap();
    let text = without_water_regions(&text).replacen("permeability_m_s = 1.0e-4 ", "drainage = \"drained\"\npermeability_m_s = 1.0e-4 ", 1);
    let mut sim = Simulation::new(Scene::from_toml(&text).unwrap()).unwrap();
    assert!(sim.water().is_none(), "drained soil under still water allocates no water particles");
    sim.advance_to(2.0).unwrap();
    let s = sim.soil().unwrap();
    let vmax = s.vx.iter().zip(&s.vz).map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max);
    // probe 2 is σ'zz at (1.0, 0.25): 1.75 m below the surface
    let szz = mudline::probes::values(&sim)[2];
    let still = mudline::physics::eos::StillWater { tait: mudline::physics::eos::Tait::new(1000.0, 60.0), gravity: 9.81, level_m: 3.0 };
    let steps = 1000;
    let expect: f64 = (0..steps)
        .map(|k| {
            let z = 0.25 + (k as f64 + 0.5) * 1.75 / steps as f64;
            (1.0 - 0.4) * (2650.0 - still.density(z)) * 9.81 * 1.75 / steps as f64
        })
        .sum();
    eprintln!("drained: σ'zz at the base {szz:.0} Pa (buoyant overburden {expect:.0} Pa), fastest soil particle {vmax:.2e} m/s");
    assert!((-szz / expect - 1.0).abs() < 0.01, "σ'zz = {szz} Pa, buoyant overburden {expect} Pa");
    assert!(vmax < 1e-3, "drained soil not at rest: {vmax} m/s");
}

/// The scene text with its `[[water.regions]]` tables removed and
/// `regions = []` in `[water]`.
fn without_water_regions(text: &str) -> String {
    let mut out = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with("[[water.regions]]") {
            skip = true;
            continue;
        }
        if skip && line.starts_with('[') {
            skip = false;
        }
        if !skip {
            out.push_str(line);
            out.push('\n');
        }
        if line.starts_with("[water]") {
            out.push_str("regions = []\n");
        }
    }
    out
}

/// The keys of the drainage models name themselves and what they need.
#[test]
fn drainage_keys_name_what_is_wrong() {
    let base = std::fs::read_to_string(common::scene_path("hydrostatic.toml")).unwrap();
    let with = |extra: &str| base.replacen("permeability_m_s = 1.0e-4 ", &format!("{extra}\npermeability_m_s = 1.0e-4 "), 1);
    // Kf only with undrained soil
    let e = Scene::from_toml(&with("pore_fluid_bulk_modulus_pa = 2.0e8")).err().expect("Kf accepted for coupled soil");
    assert_eq!(e.key, "soil.pore_fluid_bulk_modulus_pa", "{e}");
    assert!(e.message.contains("undrained"), "{e}");
    let e = Scene::from_toml(&without_water_regions(&with("drainage = \"undrained\"\npore_fluid_bulk_modulus_pa = -1.0")))
        .err()
        .expect("negative Kf accepted");
    assert_eq!(e.key, "soil.pore_fluid_bulk_modulus_pa", "{e}");
    // free water particles need the coupled model
    let e = Scene::from_toml(&with("drainage = \"drained\"")).err().expect("free water over drained soil accepted");
    assert_eq!(e.key, "water.regions", "{e}");
    assert!(e.message.contains("coupled"), "{e}");
    // soil above the still water cannot be drained or undrained saturated soil
    let high = without_water_regions(&with("drainage = \"drained\"")).replacen("reference_level_m = 3.0 ", "reference_level_m = 1.5 ", 1);
    let e = Scene::from_toml(&high).err().expect("soil above the water level accepted");
    assert_eq!(e.key, "soil.regions[0]", "{e}");
    assert!(e.message.contains("reference_level_m"), "{e}");
    // undrained soil without water needs its Kf
    let dry = r#"
[simulation]
spacing_m = 0.1
end_time_s = 1.0
[domain]
x_min_m = 0.0
x_max_m = 1.0
z_min_m = 0.0
z_max_m = 1.0
left = "free_slip"
right = "free_slip"
bottom = "no_slip"
top = "open"
[soil]
grain_density_kg_m3 = 2650.0
porosity = 0.4
youngs_modulus_pa = 1.0e7
poisson_ratio = 0.3
friction_angle_deg = 30.0
dilatancy_angle_deg = 0.0
permeability_m_s = 1.0e-7
drainage = "undrained"
[[soil.regions]]
x_m = [0.0, 1.0]
z_m = [0.0, 0.5]
"#;
    let e = Scene::from_toml(dry).err().expect("undrained soil without Kf accepted");
    assert_eq!(e.key, "soil.drainage", "{e}");
    assert!(e.message.contains("pore_fluid_bulk_modulus_pa"), "{e}");
    assert!(Scene::from_toml(&dry.replace("drainage = \"undrained\"", "drainage = \"undrained\"\npore_fluid_bulk_modulus_pa = 2.2e9")).is_ok());
}
