//! The water's reaction on a ghost-walled rigid body includes the hydrostatic
//! pore pressure on its buried faces (Archimedes).
//!
//! Inside the soil the water's pressure term takes the hydrostatic background
//! p̂ in difference form (the water's own p̂ gradient balances its weight), so
//! its pairs with a body's ghosts leave p̂ out and `structures::buried_faces`
//! adds it back as a surface integral; without it a body buried in saturated
//! soil lost its uplift (a spudcan 3.8 m into the clay: 12.6 MN; the box
//! below: −538 N/m instead of +3139 N/m at Δd = 0.1 m).
//!
//! A fixed 0.8 m × 0.4 m box in the column of `hydrostatic.toml` (soil to
//! z = 2 m, water to 3 m, at rest):
//! - buried (z = 0.8–1.2 m): the p̂ integral is ρ̃ g V within 1 % (the Tait
//!   water is 0.4 % denser at that depth than ρ̃0) with no horizontal part;
//!   the whole water force is upward and at least half of ρ̃ g V — not closer,
//!   because the ghost pairs' share is the excess pore pressure of the soil
//!   settling around the fixed box (the box takes the weight of the soil
//!   above it; measured −520 → −1200 N/m over 0–3 s at Δd = 0.1 m, k = 1e-4 m/s);
//! - in the free water (z = 2.3–2.7 m): the water force is ρ̃ g V within 5 %
//!   and horizontal within 5 % of it (there p̂ = 0 and the pairs carry the full
//!   pressure; measured 0.8 %).

mod common;

use mudline::scene::BodySection;
use mudline::Simulation;

struct BoxForces {
    /// Water force on the body averaged over 0.5–1.5 s [N/m].
    water: [f64; 2],
    /// The p̂ surface integral at the end [N/m].
    hydrostatic: [f64; 2],
    /// ρ̃0 g V [N/m].
    buoyancy: f64,
}

fn box_at(z_bottom_m: f64, spacing_m: f64) -> BoxForces {
    let mut scene = common::scene("hydrostatic.toml");
    scene.simulation.spacing_m = spacing_m;
    let (x0, x1, z0, z1) = (0.6, 1.4, z_bottom_m, z_bottom_m + 0.4);
    // the buried box starts in the soil: the soil it covers is removed
    let embedded = z0 < 2.0;
    let body: BodySection = toml::from_str(&format!(
        "name = \"box\"\nghost_walls = true\nembedded = {embedded}\nsoil_friction = 0.0\nwater_friction = 0.0\n\
         [shape]\nkind = \"polygon\"\npoints_m = [[{x0}, {z0}], [{x1}, {z0}], [{x1}, {z1}], [{x0}, {z1}]]\n\
         [motion]\nkind = \"fixed\"\n"
    ))
    .unwrap();
    scene.bodies.push(body);
    let mut sim = Simulation::new(scene.clone()).unwrap();
    // the start-up transient, then the force averaged over 1 s (several
    // periods of the column's sloshing)
    sim.advance_to(0.5).unwrap();
    let (mut f, mut t) = ([0.0; 2], 0.0);
    while sim.time_s() < 1.5 {
        let dt = sim.step(None).unwrap();
        let b = &sim.bodies()[0];
        f[0] += b.force_water_n[0] * dt;
        f[1] += b.force_water_n[1] * dt;
        t += dt;
    }
    let wp = sim.water_params().unwrap();
    let g = scene.simulation.gravity_m_s2;
    let p_hyd = |z: f64| mudline::scene::hydrostatic_pressure(wp.tait.rho0, wp.tait.c0, g, (wp.reference_level - z).max(0.0));
    let ctx = sim.cfg().ctx();
    let share = mudline::structures::buried_faces::mixture_share(&ctx, sim.water_points().unwrap(), &sim.water().unwrap().mixture);
    let hydrostatic = mudline::structures::buried_faces::hydrostatic_face_force(&ctx, &sim.bodies()[0].current_shape(), p_hyd, share);
    let buoyancy = wp.tait.rho0 * g * (x1 - x0) * (z1 - z0);
    BoxForces { water: [f[0] / t, f[1] / t], hydrostatic, buoyancy }
}

#[test]
fn buried_body_feels_the_pore_pressure() {
    let r = box_at(0.8, 0.1);
    let b = r.buoyancy;
    eprintln!(
        "box in the soil: water force ({:+.1}, {:+.1}) N/m, of it the p̂ integral ({:+.1}, {:+.1}) N/m; ρ̃0 g V = {b:.1} N/m",
        r.water[0], r.water[1], r.hydrostatic[0], r.hydrostatic[1]
    );
    assert!((r.hydrostatic[1] - b).abs() <= 0.01 * b, "p̂ integral {:.1} N/m, Archimedes {b:.1} N/m", r.hydrostatic[1]);
    assert!(r.hydrostatic[0].abs() <= 1e-9 * b, "horizontal p̂ integral {:.3e} N/m", r.hydrostatic[0]);
    assert!(r.water[1] >= 0.5 * b, "buried box: water force {:.1} N/m, below half of ρ̃0 g V = {b:.1} N/m", r.water[1]);
}

#[test]
fn body_in_free_water_feels_its_buoyancy() {
    let r = box_at(2.3, 0.05);
    let b = r.buoyancy;
    eprintln!("box in the free water: water force ({:+.1}, {:+.1}) N/m, ρ̃0 g V = {b:.1} N/m", r.water[0], r.water[1]);
    assert_eq!(r.hydrostatic, [0.0, 0.0], "no pore water at the box");
    assert!((r.water[1] - b).abs() <= 0.05 * b, "vertical water force {:.1} N/m, Archimedes {b:.1} N/m", r.water[1]);
    assert!(r.water[0].abs() <= 0.05 * b, "horizontal water force {:.1} N/m", r.water[0]);
}
