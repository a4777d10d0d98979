//! Exact properties of the δ-SPH density diffusion (water continuity).
//!
//! With every velocity zero the continuity rate is the δ-term alone, so the
//! solver's own passes (`density_gradient`, `water_continuity`) on its own
//! packed points show what the term does to a prescribed density field:
//! - the "linear" form (renormalised density gradients subtracted) leaves a
//!   smooth quadratic field alone, while the "hydrostatic" form diffuses it —
//!   in pore water that diffusion is a flow Darcy does not know of;
//! - both forms damp the particle-scale (checkerboard) mode at the same rate;
//! - either form moves water between particles without creating any, also
//!   between particles of different porosity (mixture, randomised).
//!
//! The block stands in a large open domain, far from every wall, so there
//! are no ghosts and every neighbourhood is made of real particles.

mod common;

use common::Lcg;
use mudline::physics::points::{PointSet, WaterParams, WaterPoint};
use mudline::physics::water_rates::{density_gradient, water_continuity, ContinuityIn};
use mudline::{Scene, Simulation};

/// A 3 m × 3 m block of water at Δd = 0.1 m (optionally with soil in its lower
/// half), no gravity unless asked, in an open 10 m × 10 m domain.
fn block(with_soil: bool, gravity: f64) -> Simulation {
    let mut s = format!(
        r#"
[simulation]
geometry = "plane_strain"
spacing_m = 0.1
end_time_s = 1.0
gravity_m_s2 = {gravity}
[domain]
x_min_m = -5.0
x_max_m = 5.0
z_min_m = -5.0
z_max_m = 5.0
left = "open"
right = "open"
bottom = "open"
top = "open"
[water]
sound_speed_m_s = 40.0
delta_sph = 0.1
reference_level_m = 1.5
[[water.regions]]
x_m = [-1.5, 1.5]
z_m = [-1.5, 1.5]
"#
    );
    if with_soil {
        s += r#"
[soil]
grain_density_kg_m3 = 2650.0
porosity = 0.4
youngs_modulus_pa = 5.0e6
poisson_ratio = 0.3
friction_angle_deg = 30.0
dilatancy_angle_deg = 0.0
permeability_m_s = 1.0e-4
[[soil.regions]]
x_m = [-1.5, 1.5]
z_m = [-1.5, 0.0]
"#;
    }
    let sim = Simulation::new(Scene::from_toml(&s).unwrap()).unwrap();
    assert_eq!(sim.ghost_count(), 0, "test scene must have no ghost particles");
    sim
}

/// Sets the water's intrinsic density to ρ0 (1 + field(x, z)) (scaled by the
/// porosity into the apparent density), all velocities to zero, and repacks.
/// Masses scale with the density, so every particle keeps its lattice area
/// (with equal masses, areas would vary with the field, and a neighbourhood
/// of unequal areas is not symmetric: the gradients of a curved field then
/// carry a second-order error of (δA/A)·h·∇²ρ).
fn set_density(sim: &mut Simulation, field: impl Fn(f64, f64) -> f64, perturb_positions: Option<u64>) {
    let rho0 = sim.water_params().unwrap().tait.rho0;
    let dd = sim.cfg().spacing_m;
    let mut st = sim.save_state();
    let mut rng = Lcg(perturb_positions.unwrap_or(1));
    if let Some(s) = &mut st.soil {
        for i in 0..s.len() {
            s.vx[i] = 0.0;
            s.vz[i] = 0.0;
            if perturb_positions.is_some() {
                s.porosity[i] += rng.sym(0.1);
            }
        }
    }
    let w = st.water.as_mut().unwrap();
    for a in 0..w.len() {
        if perturb_positions.is_some() {
            w.x[a] += rng.sym(0.25 * dd);
            w.z[a] += rng.sym(0.25 * dd);
        }
        w.vx[a] = 0.0;
        w.vz[a] = 0.0;
    }
    sim.restore_state(&st).unwrap();
    // the porosity at each water particle is known only after the repack
    let n: Vec<f64> = sim.water_points().unwrap().pts.iter().map(|p| p.n).collect();
    let mut st = sim.save_state();
    let w = st.water.as_mut().unwrap();
    let order: Vec<usize> = sim.water_points().unwrap().pts.iter().map(|p| p.src as usize).collect();
    for (k, &a) in order.iter().enumerate() {
        let f = field(w.x[a], w.z[a]);
        w.rho[a] = n[k] * rho0 * (1.0 + f);
        w.mass[a] *= 1.0 + f;
    }
    sim.restore_state(&st).unwrap();
    sim.rebuild_neighbours().unwrap();
}

/// dρ/dt (apparent) of every packed water particle with the δ-term of `linear`
/// form, velocities zero; and the packed points used.
fn delta_rate(sim: &Simulation, linear: bool) -> (Vec<f64>, PointSet<WaterPoint>) {
    let ctx = sim.cfg().ctx();
    let wp = WaterParams { delta_linear: linear, ..*sim.water_params().unwrap() };
    let mut pts = sim.water_points().unwrap().clone();
    let mut ghost = sim.water_ghosts().unwrap().clone();
    let nb = sim.neighbour_lists();
    let mut grad = Vec::new();
    if linear {
        density_gradient(&ctx, &mut pts, &mut ghost, &mut grad, &mut Vec::new(), &sim.cfg().walls.mirrors, &nb.ww);
    }
    let mut rate = vec![0.0; pts.pts.len()];
    let mut kgc = vec![[0.0; 3]; pts.pts.len()];
    let e = ContinuityIn { ctx: &ctx, wp: &wp, water: &pts, ghost: &ghost, ww: &nb.ww, relax_per_s: 0.0, cache: None, moments: None };
    water_continuity(&e, &mut rate, 1.0, &mut kgc, &mut Vec::new());
    (rate, pts)
}

/// Particles at least `margin` inside the block's edges.
fn interior(p: &WaterPoint, margin: f64) -> bool {
    p.x.abs() < 1.5 - margin && p.z.abs() < 1.5 - margin
}

#[test]
fn linear_form_leaves_a_quadratic_density_field_alone() {
    let mut sim = block(false, 0.0);
    let h = sim.cfg().kernel.h;
    // 1 % across the block, curved in both directions and across them
    set_density(&mut sim, |x, z| 1e-3 * (x * x + 0.5 * x * z - 0.7 * z * z + 0.3 * x), None);
    let (hydro, pts) = delta_rate(&sim, false);
    let (linear, _) = delta_rate(&sim, true);
    // two supports from the edges: both the particle's and its neighbours'
    // gradients see full, symmetric neighbourhoods
    let (mut worst_h, mut worst_l, mut count) = (0.0f64, 0.0f64, 0);
    for (k, p) in pts.pts.iter().enumerate() {
        if interior(p, 4.0 * h + 0.05) {
            worst_h = worst_h.max(hydro[k].abs());
            worst_l = worst_l.max(linear[k].abs());
            count += 1;
        }
    }
    eprintln!("quadratic field, {count} interior particles: |dρ/dt| hydrostatic form ≤ {worst_h:.3e}, linear form ≤ {worst_l:.3e} kg/(m³ s)");
    // the hydrostatic form diffuses the curvature: δ h c0 ∇²ρ̃ = 0.1 · 0.12 m · 40 m/s · 0.6 kg/m⁵ ≈ 0.29
    assert!(worst_h > 0.1, "the hydrostatic form should diffuse a curved field ({worst_h:.3e})");
    // the linear form's remainder is round-off on the lattice
    assert!(worst_l < 1e-9 * worst_h, "linear form diffuses a quadratic field: {worst_l:.3e} against {worst_h:.3e}");
}

#[test]
fn both_forms_damp_the_checkerboard_mode_alike() {
    let mut sim = block(false, 0.0);
    let dd = sim.cfg().spacing_m;
    let h = sim.cfg().kernel.h;
    let eps = 1e-3;
    let mode = move |x: f64, z: f64| {
        let (i, j) = ((x / dd).floor() as i64, (z / dd).floor() as i64);
        if (i + j) % 2 == 0 { eps } else { -eps }
    };
    set_density(&mut sim, mode, None);
    let (hydro, pts) = delta_rate(&sim, false);
    let (linear, _) = delta_rate(&sim, true);
    let rho0 = sim.water_params().unwrap().tait.rho0;
    let mut count = 0;
    for (k, p) in pts.pts.iter().enumerate() {
        if interior(p, 4.0 * h + 0.05) {
            let pert = p.rho_i / rho0 - 1.0;
            // opposite sign to the perturbation: the mode decays
            assert!(hydro[k] * pert < 0.0 && linear[k] * pert < 0.0, "the mode grows at ({:.2}, {:.2})", p.x, p.z);
            let ratio = linear[k] / hydro[k];
            assert!((ratio - 1.0).abs() < 1e-9, "linear/hydrostatic damping {ratio} at ({:.2}, {:.2})", p.x, p.z);
            count += 1;
        }
    }
    assert!(count > 100, "{count} interior particles");
}

#[test]
fn density_diffusion_conserves_water_across_porosity() {
    for linear in [false, true] {
        let mut sim = block(true, 9.81);
        set_density(&mut sim, |x, z| 2e-3 * (3.0 * x).sin() * (2.0 * z).cos(), Some(7));
        let (rate, pts) = delta_rate(&sim, linear);
        let n_min = pts.pts.iter().map(|p| p.n).fold(1.0, f64::min);
        assert!(n_min < 0.45, "the mixture's porosity should vary (min {n_min})");
        // Σ_a A_a dρ_a/dt is the rate of the water mass the densities stand for
        let (mut sum, mut abs) = (0.0, 0.0);
        for (k, p) in pts.pts.iter().enumerate() {
            sum += p.area * rate[k];
            abs += (p.area * rate[k]).abs();
        }
        eprintln!("linear {linear}: Σ A dρ/dt = {sum:.3e} against Σ |A dρ/dt| = {abs:.3e}");
        assert!(abs > 0.0 && sum.abs() < 1e-12 * abs, "δ-term creates water (linear form {linear}): {sum:.3e} of {abs:.3e}");
    }
}
