//! Hard cases of the sand spudcan (Δd 0.5 m, to d/D 0.67; issue 22, item 1):
//! 10 × the scene's speed (2 m/s), φ = 45° and ν = 0.49 each crushed (issue 22,
//! on the coupled scene) the bottom row into the no-slip wall (porosity 0.0092,
//! σ'zz −17.5 MPa) and stopped the run. Each runs to the end; no soil particle comes closer to a
//! solid wall than the contact distance Δd/4, and the porosity stays above
//! 0.26, the densest packing of equal spheres.

mod common;

use mudline::scene::MotionSection;
use mudline::Simulation;

fn hard_case(label: &str, edit: impl FnOnce(&mut mudline::Scene)) {
    let mut scene = common::scene("spudcan_sand.toml");
    let dd = 0.5;
    scene.simulation.spacing_m = dd;
    scene.output.snapshot_interval_s = 0.0;
    edit(&mut scene);
    let MotionSection::Velocity { table } = &scene.bodies[0].motion else { panic!("velocity controlled") };
    let v = -table[0][2];
    let t_end = (0.67 * 6.0 + 0.54) / v;
    let (x_max, z_min) = (scene.domain.x_max_m, scene.domain.z_min_m);
    let mut sim = Simulation::new(scene).unwrap();
    let (mut gap, mut n_min) = (f64::INFINITY, f64::INFINITY);
    let mut k = 1;
    while sim.time_s() < t_end - 1e-9 {
        sim.advance_to((0.05 * k as f64 * t_end).min(t_end)).unwrap_or_else(|e| panic!("{label}: {e}"));
        k += 1;
        let s = sim.soil().unwrap();
        for i in 0..s.len() {
            gap = gap.min(s.z[i] - z_min).min(x_max - s.x[i]);
            n_min = n_min.min(s.porosity[i]);
        }
    }
    eprintln!("{label}: to t = {t_end:.2} s; closest soil to a wall {gap:.4} m (Δd/4 = {}), lowest porosity {n_min:.3}", dd / 4.0);
    assert!(gap >= dd / 4.0 * (1.0 - 1e-6), "{label}: soil {gap:.4} m from a wall");
    assert!(n_min > 0.26, "{label}: porosity {n_min:.4}");
}

#[test]
fn ten_times_the_speed() {
    hard_case("2 m/s", |s| s.bodies[0].motion = MotionSection::Velocity { table: vec![[0.0, 0.0, -2.0]] });
}

#[test]
fn friction_angle_45() {
    hard_case("φ 45°", |s| s.soil.as_mut().unwrap().friction_angle_deg = 45.0);
}

#[test]
fn poisson_ratio_0_49() {
    hard_case("ν 0.49", |s| s.soil.as_mut().unwrap().poisson_ratio = 0.49);
}
