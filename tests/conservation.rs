//! Every pair force conserves momentum to round-off.
//!
//! Each test builds a small scene (a few hundred particles) far from every
//! wall (open edges, or in r–z a block well away from the axis), so there are
//! no ghosts: every neighbour of every particle is a real particle and the
//! pair terms must cancel exactly in Σ m a. Velocities, positions, densities
//! and stresses are randomised (seeded), so the artificial viscosity, laminar
//! viscosity, artificial pressure and the kernel gradient correction are all
//! active and non-uniform. Then one force pass is evaluated with the solver's
//! own pass functions on the solver's own packed points, and the residual
//! |Σ m a − Σ m g| is compared with Σ |m a − m g| (or Σ |J| for impulses).
//!
//! Tolerance: 1e-12 relative. Each particle sums ~30 pair terms, each of them
//! exact to a few ulp (1e-16), and the global sum adds a few hundred of those;
//! the round-off floor is ~1e-14 · Σ|m a|. A pair term that is not
//! antisymmetric (say, a mean density taken from one side only, or a
//! one-sided gradient correction) leaves residuals of order 1e-3–1e-1, so the
//! margin between the floor and a real error is many decades wide.
//!
//! Not pairwise, on purpose, and so not tested here: inside the soil the
//! water pressure term takes out the hydrostatic background p̂ and applies
//! its exact gradient (`water_rates.rs`, the `wph` field of a water point,
//! w p̂), which gives each mixture particle a net force −A χ ∇(w p̂) that is
//! balanced by gravity, not by its neighbours. The water–water test therefore
//! uses free water (χ = 0, no soil); the mixture tests take that background
//! out of the packed points (wph = 0) before summing.

mod common;

use common::Lcg;
use mudline::physics::darcy_drag::{drag_kick, soil_motion_at_particles, water_motion_at_particles, DragChange, DragPairs, DragRefine, DragVelocities, Relative, SoilMotion};
use mudline::physics::points::{PointSet, SoilPoint, WaterPoint};
use mudline::physics::soil_rates::{soil_forces, SoilForcesIn, SoilForcesOut};
use mudline::physics::water_rates::{water_forces, WaterForcesIn, WaterForcesOut};
use mudline::{Scene, Simulation};

const TOL: f64 = 1e-12;

/// Which phases the scene has.
#[derive(Clone, Copy, PartialEq)]
enum Phases {
    Water,
    Soil,
    Both,
}

/// A block of particles in the middle of a large open domain (plane strain),
/// or in an r–z domain at r ∈ [3, 5] m, 12 h from the axis (no axis ghosts).
fn scene_text(phases: Phases, axisymmetric: bool, permeability: f64) -> String {
    let (geometry, x0, x1, left, bx) = if axisymmetric {
        ("axisymmetric", 0.0, 8.0, "axis", [3.0, 5.0])
    } else {
        ("plane_strain", -4.0, 4.0, "open", [-1.0, 1.0])
    };
    let mut s = format!(
        r#"
[simulation]
geometry = "{geometry}"
spacing_m = 0.1
end_time_s = 1.0
gravity_m_s2 = 9.81
[domain]
x_min_m = {x0}
x_max_m = {x1}
z_min_m = -4.0
z_max_m = 4.0
left = "{left}"
right = "open"
bottom = "open"
top = "open"
"#
    );
    if phases != Phases::Soil {
        s += &format!(
            r#"
[water]
sound_speed_m_s = 40.0
viscosity_pa_s = 0.05
artificial_viscosity = 0.05
artificial_viscosity_beta = 1.0
artificial_pressure = 0.2
reference_level_m = 1.0
[[water.regions]]
x_m = [{}, {}]
z_m = [-1.0, 1.0]
"#,
            bx[0], bx[1]
        );
    }
    if phases != Phases::Water {
        // in the mixture scene the soil fills the lower 1.5 m of the water block
        let ztop = if phases == Phases::Both { 0.5 } else { 1.0 };
        s += &format!(
            r#"
[soil]
grain_density_kg_m3 = 2650.0
porosity = 0.4
youngs_modulus_pa = 5.0e6
poisson_ratio = 0.3
friction_angle_deg = 30.0
dilatancy_angle_deg = 0.0
permeability_m_s = {permeability}
artificial_viscosity = 0.1
artificial_viscosity_beta = 1.0
[[soil.regions]]
x_m = [{}, {}]
z_m = [-1.0, {ztop}]
"#,
            bx[0], bx[1]
        );
    }
    s
}

/// The scene with randomised state, packed by the solver (`restore_state`
/// sorts, packs, computes porosity, pressure and gradient corrections).
fn randomised(phases: Phases, axisymmetric: bool, permeability: f64, seed: u64) -> Simulation {
    let scene = Scene::from_toml(&scene_text(phases, axisymmetric, permeability)).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let dd = sim.cfg().spacing_m;
    let mut rng = Lcg(seed);
    let mut st = sim.save_state();
    if let Some(w) = &mut st.water {
        for a in 0..w.len() {
            w.x[a] += rng.sym(0.25 * dd);
            w.z[a] += rng.sym(0.25 * dd);
            w.vx[a] = rng.sym(1.0);
            w.vz[a] = rng.sym(1.0);
            // ±2 %: pressures of both signs (artificial pressure acts on p < 0)
            w.rho[a] *= 1.0 + rng.sym(0.02);
        }
    }
    if let Some(s) = &mut st.soil {
        for i in 0..s.len() {
            s.x[i] += rng.sym(0.25 * dd);
            s.z[i] += rng.sym(0.25 * dd);
            s.vx[i] = rng.sym(1.0);
            s.vz[i] = rng.sym(1.0);
            s.porosity[i] += rng.sym(0.05);
            s.sxx[i] = -1e4 + rng.sym(2e4);
            s.szz[i] = -1e4 + rng.sym(2e4);
            s.sxz[i] = rng.sym(1e4);
            s.shh[i] = -1e4 + rng.sym(2e4);
        }
    }
    sim.restore_state(&st).unwrap();
    sim.rebuild_neighbours().unwrap();
    assert_eq!(sim.ghost_count(), 0, "test scene must have no ghost particles");
    sim
}

/// Accelerations of one force pass.
struct Acc {
    ax: Vec<f64>,
    az: Vec<f64>,
    drag: Vec<f64>,
}

fn water_pass(sim: &Simulation, water: &PointSet<WaterPoint>, soil: Option<(&PointSet<SoilPoint>, &PointSet<SoilPoint>)>) -> Acc {
    let n = water.pts.len();
    let (mut ax, mut az, mut drag) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut bf, mut bo) = (vec![[0.0; 2]; n], vec![0u32; n]);
    let ctx = sim.cfg().ctx();
    let wp = sim.water_params().unwrap();
    let ghost = sim.water_ghosts().unwrap();
    let nb = sim.neighbour_lists();
    water_forces(&WaterForcesIn { ctx: &ctx, wp, water, ghost, soil: soil.map(|x| (x, &nb.ws)), mirrors: &sim.cfg().walls.mirrors, ww: &nb.ww }, WaterForcesOut { ax: &mut ax, az: &mut az, drag_total: &mut drag, body_force: &mut bf, body_of: &mut bo }, Some(&mut Default::default()));
    Acc { ax, az, drag }
}

fn soil_pass(sim: &Simulation, soil: &PointSet<SoilPoint>, water: Option<(&PointSet<WaterPoint>, &PointSet<WaterPoint>)>) -> Acc {
    let n = soil.pts.len();
    let (mut ax, mut az, mut drag) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let ctx = sim.cfg().ctx();
    let sp = sim.soil_params().unwrap();
    let ghost = sim.soil_ghosts().unwrap();
    let shh = &sim.soil().unwrap().shh;
    let nb = sim.neighbour_lists();
    soil_forces(&SoilForcesIn { ctx: &ctx, sp, soil, ghost, shh, excess: &[], ss: &nb.ss, water: water.map(|x| (x, &nb.sw)) }, SoilForcesOut { ax: &mut ax, az: &mut az, drag_total: &mut drag, pairs: &mut Vec::new() });
    Acc { ax, az, drag }
}

/// Both phases' points of a two-phase `sim` and both force passes on them as
/// the solver's state has them (water, soil, water pass, soil pass).
fn both_passes(sim: &Simulation) -> (&PointSet<WaterPoint>, &PointSet<SoilPoint>, Acc, Acc) {
    let (w, s) = (sim.water_points().unwrap(), sim.soil_points().unwrap());
    let (wg, sg) = (sim.water_ghosts().unwrap(), sim.soil_ghosts().unwrap());
    let aw = water_pass(sim, w, Some((s, sg)));
    let as_ = soil_pass(sim, s, Some((w, wg)));
    (w, s, aw, as_)
}

/// (Σ m a_x, Σ m a_z, Σ |m a|) of the pair terms: gravity taken out of a_z and,
/// in r–z, the hoop terms (not pair terms) out of the x sums by skipping x.
fn momentum_rate(masses: &[f64], acc: &Acc, g: f64) -> (f64, f64, f64) {
    let (mut sx, mut sz, mut abs) = (0.0, 0.0, 0.0);
    for (k, &m) in masses.iter().enumerate() {
        let (fx, fz) = (m * acc.ax[k], m * (acc.az[k] + g));
        sx += fx;
        sz += fz;
        abs += fx.abs() + fz.abs();
    }
    (sx, sz, abs)
}

fn check(what: &str, rate: (f64, f64, f64), check_x: bool) {
    let (sx, sz, abs) = rate;
    assert!(abs > 0.0, "{what}: no force at all");
    let rx = sx.abs() / abs;
    let rz = sz.abs() / abs;
    eprintln!("{what}: |Σ m a_x|/Σ|m a| = {rx:.2e}, |Σ m a_z|/Σ|m a| = {rz:.2e} (Σ|m a| = {abs:.3e})");
    assert!(rz < TOL, "{what}: z-momentum of the pair terms not conserved: {rz:.3e}");
    if check_x {
        assert!(rx < TOL, "{what}: x-momentum of the pair terms not conserved: {rx:.3e}");
    }
}

fn masses_w(p: &PointSet<WaterPoint>) -> Vec<f64> {
    p.pts.iter().map(|p| p.m).collect()
}
fn masses_s(p: &PointSet<SoilPoint>) -> Vec<f64> {
    p.pts.iter().map(|p| p.m).collect()
}

/// (a) Water–water: pressure (with artificial pressure), Monaghan artificial
/// viscosity and laminar viscosity, in free water (χ = 0).
fn water_water(axisymmetric: bool) {
    let sim = randomised(Phases::Water, axisymmetric, 1e-4, 11);
    let pts = sim.water_points().unwrap();
    assert!(pts.pts.iter().all(|p| p.wph == 0.0 && p.chi == 0.0), "free water has no hydrostatic background");
    assert!(pts.pts.iter().any(|p| p.p < 0.0) && pts.pts.iter().any(|p| p.ap > 0.0), "artificial pressure must be active");
    let acc = water_pass(&sim, pts, None);
    let g = sim.cfg().gravity;
    // r–z: the x component carries the hoop term p/(ρ r), not a pair term
    check("water–water", momentum_rate(&masses_w(pts), &acc, g), !axisymmetric);
}

#[test]
fn water_pair_forces_conserve_momentum() {
    water_water(false);
}

#[test]
fn water_pair_forces_conserve_z_momentum_axisymmetric() {
    water_water(true);
}

/// (b) Soil–soil: effective stress divergence (volume form with T = w σ') and
/// artificial viscosity, random non-uniform stresses.
fn soil_soil(axisymmetric: bool) {
    let sim = randomised(Phases::Soil, axisymmetric, 1e-4, 23);
    let pts = sim.soil_points().unwrap();
    let acc = soil_pass(&sim, pts, None);
    // r–z: the x component carries the hoop term −σ'θθ/(ρ r)
    check("soil–soil", momentum_rate(&masses_s(pts), &acc, sim.cfg().gravity), !axisymmetric);
}

#[test]
fn soil_pair_forces_conserve_momentum() {
    soil_soil(false);
}

#[test]
fn soil_pair_forces_conserve_z_momentum_axisymmetric() {
    soil_soil(true);
}

/// (c) Pore-pressure coupling alone, summed over both phases. The other pair
/// terms are switched off in copies of the packed points (zero velocities,
/// zero stress T and zero w p̃, w p̂, artificial pressure) while p̃ and the
/// interpolated p̄ that the coupling reads are kept, so each pass returns
/// exactly coupling − g.
fn coupling_only(axisymmetric: bool) {
    let sim = randomised(Phases::Both, axisymmetric, 1e-4, 37);
    let mut w = sim.water_points().unwrap().clone();
    let mut s = sim.soil_points().unwrap().clone();
    for p in &mut w.pts {
        (p.vx, p.vz, p.pw, p.wph, p.ap) = (0.0, 0.0, 0.0, 0.0, 0.0);
    }
    for p in &mut s.pts {
        (p.vx, p.vz, p.txx, p.tzz, p.txz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    }
    assert!(w.pts.iter().filter(|p| p.n < 1.0).count() > 100, "water inside the soil");
    let (wg, sg) = (sim.water_ghosts().unwrap(), sim.soil_ghosts().unwrap());
    let aw = water_pass(&sim, &w, Some((&s, sg)));
    let mut shh = sim.soil().unwrap().shh.clone();
    shh.iter_mut().for_each(|v| *v = 0.0);
    let n = s.pts.len();
    let (mut ax, mut az, mut drag) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let nb = sim.neighbour_lists();
    soil_forces(&SoilForcesIn { ctx: &sim.cfg().ctx(), sp: sim.soil_params().unwrap(), soil: &s, ghost: sg, shh: &shh, excess: &[], ss: &nb.ss, water: Some(((&w, wg), &nb.sw)) }, SoilForcesOut { ax: &mut ax, az: &mut az, drag_total: &mut drag, pairs: &mut Vec::new() });
    let as_ = Acc { ax, az, drag };
    let g = sim.cfg().gravity;
    let (wx, wz, wa) = momentum_rate(&masses_w(&w), &aw, g);
    let (sx, sz, sa) = momentum_rate(&masses_s(&s), &as_, g);
    // the soil's side must be non-trivial for the test to mean anything
    assert!(sa > 0.1 * wa, "soil coupling force {sa:.3e} vs water {wa:.3e}");
    check("pore-pressure coupling (water + soil)", (wx + sx, wz + sz, wa + sa), !axisymmetric);
}

#[test]
fn pore_pressure_coupling_conserves_momentum() {
    coupling_only(false);
}

#[test]
fn pore_pressure_coupling_conserves_z_momentum_axisymmetric() {
    coupling_only(true);
}

/// (a)–(c) together in a mixture: every force pass at once, the randomised
/// state as packed, with only the hydrostatic background p̂ taken out.
fn all_pairs_in_mixture(axisymmetric: bool) {
    let sim = randomised(Phases::Both, axisymmetric, 1e-4, 41);
    let mut w = sim.water_points().unwrap().clone();
    for p in &mut w.pts {
        p.wph = 0.0;
    }
    let s = sim.soil_points().unwrap();
    let (wg, sg) = (sim.water_ghosts().unwrap(), sim.soil_ghosts().unwrap());
    let aw = water_pass(&sim, &w, Some((s, sg)));
    let as_ = soil_pass(&sim, s, Some((&w, wg)));
    let g = sim.cfg().gravity;
    let (wx, wz, wa) = momentum_rate(&masses_w(&w), &aw, g);
    let (sx, sz, sa) = momentum_rate(&masses_s(s), &as_, g);
    check("all pair forces in a mixture (p̂ = 0)", (wx + sx, wz + sz, wa + sa), !axisymmetric);

    // Control: with the hydrostatic background left in, the same sums are far
    // from zero (the background is one-sided by design); this shows the check
    // sees a non-pairwise term when there is one.
    let aw = water_pass(&sim, sim.water_points().unwrap(), Some((s, sg)));
    let as_ = soil_pass(&sim, s, Some((sim.water_points().unwrap(), wg)));
    let (_, wz, wa) = momentum_rate(&masses_w(&w), &aw, g);
    let (_, sz, sa) = momentum_rate(&masses_s(s), &as_, g);
    let r = (wz + sz).abs() / (wa + sa);
    eprintln!("control with p̂ kept: |Σ m a_z|/Σ|m a| = {r:.2e}");
    assert!(r > 1e-6, "the hydrostatic background should leave a net force, residual {r:.3e}");
}

#[test]
fn all_pair_forces_in_mixture_conserve_momentum() {
    all_pairs_in_mixture(false);
}

#[test]
fn all_pair_forces_in_mixture_conserve_z_momentum_axisymmetric() {
    all_pairs_in_mixture(true);
}

/// (d) Semi-implicit drag: the velocity changes of one `drag_kick` over a kick
/// interval τ carry no net momentum, Σ m_s Δv_s + Σ m_w Δv_w = 0 relative to
/// Σ |m Δv|, in both components (pair impulses are equal and opposite in r–z
/// too, the pair weight w̄ being symmetric). Run with a sand-like k = 1e-4 m/s
/// and with the clay's k = 2e-7 m/s, where τ C/m ~ 1e4 (far past the explicit
/// limit), with random velocities of both phases; for both relative
/// velocities the drag can act on (raw pair, corrected, water slip, smoothed).
fn drag(axisymmetric: bool, permeability: f64) {
    use mudline::scene::DragVelocity as D;
    for form in [D::Particle, D::Corrected, D::WaterSlip, D::Smoothed] {
        drag_form(axisymmetric, permeability, form);
    }
}

fn drag_form(axisymmetric: bool, permeability: f64, form: mudline::scene::DragVelocity) {
    let sim = randomised(Phases::Both, axisymmetric, permeability, 53);
    let (w, s, aw, as_) = both_passes(&sim);
    let tau = 1e-3;
    let stiff = s.pts.iter().zip(&as_.drag).map(|(p, c)| tau * c / p.m).fold(0.0, f64::max);
    eprintln!("k = {permeability:e} m/s: max τ C_i/m_i = {stiff:.3e}");
    let mut rng = Lcg(7);
    let vs: Vec<[f64; 2]> = (0..s.pts.len()).map(|_| [rng.sym(1.0), rng.sym(1.0)]).collect();
    let vw: Vec<[f64; 2]> = (0..w.pts.len()).map(|_| [rng.sym(1.0), rng.sym(1.0)]).collect();
    let (svx, svz): (Vec<f64>, Vec<f64>) = vs.iter().map(|v| (v[0], v[1])).unzip();
    let (wvx, wvz): (Vec<f64>, Vec<f64>) = vw.iter().map(|v| (v[0], v[1])).unzip();
    let v = DragVelocities { soil_vx: &svx, soil_vz: &svz, water_vx: &wvx, water_vz: &wvz };
    let (mut ds0, mut ds1) = (vec![0.0; s.pts.len()], vec![0.0; s.pts.len()]);
    let (mut dw0, mut dw1) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
    let nb = sim.neighbour_lists();
    let (mut rs, mut rw) = (vec![[0.0; 2]; s.pts.len()], vec![[0.0; 2]; w.pts.len()]);
    soil_motion_at_particles(s, w, &v, &sim.cfg().ctx().kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: Some(&mut rs[..]), at_water: &mut rw });
    let mut ww = vec![[0.0; 2]; w.pts.len()];
    water_motion_at_particles(w, &v, &sim.cfg().ctx().kernel, &nb.ww, &mut ww);
    let rel = match form {
        mudline::scene::DragVelocity::Particle => Relative::Raw,
        mudline::scene::DragVelocity::Corrected => Relative::Corrected { at_soil: &rs[..], at_water: &rw[..] },
        mudline::scene::DragVelocity::WaterSlip => Relative::WaterSlip { at_water: &rw[..] },
        mudline::scene::DragVelocity::Smoothed => Relative::Smoothed { at_water: &rw[..], water_at_water: &ww[..] },
    };
    drag_kick(&DragPairs { ctx: &sim.cfg().ctx(), soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, rel);
    let (mut px, mut pz, mut abs) = (0.0, 0.0, 0.0);
    for (k, p) in s.pts.iter().enumerate() {
        px += p.m * ds0[k];
        pz += p.m * ds1[k];
        abs += (p.m * ds0[k]).abs() + (p.m * ds1[k]).abs();
    }
    for (k, p) in w.pts.iter().enumerate() {
        px += p.m * dw0[k];
        pz += p.m * dw1[k];
        abs += (p.m * dw0[k]).abs() + (p.m * dw1[k]).abs();
    }
    check(&format!("semi-implicit drag, k = {permeability:e} m/s, relative velocity {form:?}"), (px, pz, abs), true);
    // and the drag totals the kick relies on are the sums of the same pair coefficients
    let cs: f64 = as_.drag.iter().sum();
    let cw: f64 = aw.drag.iter().sum();
    assert!((cs - cw).abs() < TOL * cs, "Σ_i C_i = {cs:e} but Σ_a C_a = {cw:e}");
}

#[test]
fn drag_impulses_conserve_momentum() {
    drag(false, 1e-4);
}

#[test]
fn stiff_drag_impulses_conserve_momentum() {
    drag(false, 2e-7);
}

#[test]
fn drag_impulses_conserve_momentum_axisymmetric() {
    drag(true, 1e-4);
    drag(true, 2e-7);
}

/// (d″) The skeleton's non-affine motion under stiff drag (k = 2e-7 m/s): random
/// soil velocities, every water particle moving with the soil's smoothed
/// velocity at it. The `water_slip` form sees no relative motion and leaves
/// every velocity as it is (exactly); the `corrected` form's soil term instead
/// drags each soil particle towards its neighbours' mean: one update removes a
/// fifth of the soil's deviation from its smoothed field (measured 9.20 → 7.28
/// m/s, rms sum; asserted: at least a tenth), the locking measured in
/// docs/spudcan.md.
#[test]
fn water_slip_drag_leaves_the_skeletons_non_affine_motion_alone() {
    let sim = randomised(Phases::Both, false, 2e-7, 53);
    let (w, s, aw, as_) = both_passes(&sim);
    let tau = 1e-3;
    let nb = sim.neighbour_lists();
    let ctx = sim.cfg().ctx();
    let mut rng = Lcg(11);
    let (svx, svz): (Vec<f64>, Vec<f64>) = (0..s.pts.len()).map(|_| (rng.sym(1.0), rng.sym(1.0))).unzip();
    let (zx, zz) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
    let (mut rs, mut rw) = (vec![[0.0; 2]; s.pts.len()], vec![[0.0; 2]; w.pts.len()]);
    let v0 = DragVelocities { soil_vx: &svx, soil_vz: &svz, water_vx: &zx, water_vz: &zz };
    soil_motion_at_particles(s, w, &v0, &ctx.kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: Some(&mut rs[..]), at_water: &mut rw });
    // the water moves with the soil's smoothed velocity at it (ŝ depends on soil velocities only)
    let (wvx, wvz): (Vec<f64>, Vec<f64>) = rw.iter().map(|r| (r[0], r[1])).unzip();
    let v = DragVelocities { soil_vx: &svx, soil_vz: &svz, water_vx: &wvx, water_vz: &wvz };
    let deviation = |dx: &[f64], dz: &[f64]| -> f64 {
        (0..s.pts.len()).map(|i| (svx[i] + dx[i] - rs[i][0]).powi(2) + (svz[i] + dz[i] - rs[i][1]).powi(2)).sum::<f64>().sqrt()
    };
    let (mut ds0, mut ds1) = (vec![0.0; s.pts.len()], vec![0.0; s.pts.len()]);
    let (mut dw0, mut dw1) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
    drag_kick(&DragPairs { ctx: &ctx, soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, Relative::WaterSlip { at_water: &rw });
    let moved = ds0.iter().chain(&ds1).chain(&dw0).chain(&dw1).fold(0.0f64, |m, d| m.max(d.abs()));
    assert_eq!(moved, 0.0, "water_slip changed a velocity by {moved:e} m/s");
    let before = deviation(&vec![0.0; s.pts.len()], &vec![0.0; s.pts.len()]);
    drag_kick(&DragPairs { ctx: &ctx, soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, Relative::Corrected { at_soil: &rs, at_water: &rw });
    let after = deviation(&ds0, &ds1);
    eprintln!("soil deviation from its smoothed field: {before:.4e} → {after:.4e} m/s with the corrected form");
    assert!(after < 0.9 * before, "the corrected form should damp the soil's deviation: {before:e} → {after:e}");
}

/// (d‴) The `smoothed` form under stiff drag (k = 2e-7 m/s) sees a water
/// particle's own deviation only through the water's smoothed velocity:
/// everything at rest but one water particle a inside the soil, moving at ε.
/// `water_slip` drags a on the whole ε; `smoothed` on ŵ(x_a) = s_a ε, s_a =
/// A_a W(0) / Σ_b A_b W_ab its Shepard self-share, so a's velocity change is
/// exactly s_a times `water_slip`'s (round-off), and the momentum of the
/// update is zero. A uniform relative velocity (all water at U, soil at
/// rest) is dragged the same by both forms: that is Darcy's flux.
#[test]
fn smoothed_drag_sees_a_water_particles_own_slip_only_through_the_water_mean() {
    let sim = randomised(Phases::Both, false, 2e-7, 53);
    let (w, s, aw, as_) = both_passes(&sim);
    let (tau, nb, ctx) = (1e-3, sim.neighbour_lists(), sim.cfg().ctx());
    let kernel = ctx.kernel;
    // a water particle with drag, the one nearest the soil's centroid
    let (cx, cz) = (s.pts.iter().map(|p| p.x).sum::<f64>() / s.pts.len() as f64, s.pts.iter().map(|p| p.z).sum::<f64>() / s.pts.len() as f64);
    let a = (0..w.pts.len())
        .filter(|&b| w.pts[b].k_drag > 0.0)
        .min_by(|&b, &c| {
            let d = |k: usize| (w.pts[k].x - cx).hypot(w.pts[k].z - cz);
            d(b).total_cmp(&d(c))
        })
        .unwrap();
    let run = |wvx: &[f64], wvz: &[f64], smoothed: bool| {
        let zs = vec![0.0; s.pts.len()];
        let v = DragVelocities { soil_vx: &zs, soil_vz: &zs, water_vx: wvx, water_vz: wvz };
        let (mut rs, mut rw) = (vec![[0.0; 2]; s.pts.len()], vec![[0.0; 2]; w.pts.len()]);
        soil_motion_at_particles(s, w, &v, &kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: Some(&mut rs[..]), at_water: &mut rw });
        let mut ww = vec![[0.0; 2]; w.pts.len()];
        water_motion_at_particles(w, &v, &kernel, &nb.ww, &mut ww);
        let rel = if smoothed { Relative::Smoothed { at_water: &rw[..], water_at_water: &ww[..] } } else { Relative::WaterSlip { at_water: &rw[..] } };
        let (mut ds0, mut ds1) = (vec![0.0; s.pts.len()], vec![0.0; s.pts.len()]);
        let (mut dw0, mut dw1) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
        drag_kick(&DragPairs { ctx: &ctx, soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, rel);
        (ds0, ds1, dw0, dw1)
    };
    let (eps_x, eps_z) = (0.3, -0.2);
    let (mut wvx, mut wvz) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
    wvx[a] = eps_x;
    wvz[a] = eps_z;
    let (_, _, slip_x, slip_z) = run(&wvx, &wvz, false);
    let (ds0, ds1, sm_x, sm_z) = run(&wvx, &wvz, true);
    let pa = &w.pts[a];
    let (mut own, mut sum, mut listed) = (0.0, 0.0, false);
    nb.ww.each_real(a, &w.pts, [pa.x, pa.z], kernel.support_sq, |j, q, _, _, r2| {
        listed |= j == a;
        sum += q.area * kernel.w(r2.sqrt());
        if j == a {
            own = q.area * kernel.w(r2.sqrt());
        }
    });
    // the solver's ŵ counts the particle itself because a list within one set holds it
    assert!(listed, "water particle {a} is not in its own neighbour list");
    let share = own / sum;
    eprintln!("water particle {a}: self-share {share:.4}; Δv_a water_slip ({:.4e}, {:.4e}), smoothed ({:.4e}, {:.4e}) m/s", slip_x[a], slip_z[a], sm_x[a], sm_z[a]);
    assert!(share > 0.0 && share < 0.5 && slip_x[a] != 0.0, "degenerate setup: share {share}, Δv {}", slip_x[a]);
    for (sm, sl) in [(sm_x[a], slip_x[a]), (sm_z[a], slip_z[a])] {
        assert!((sm - share * sl).abs() <= 1e-12 * sl.abs(), "smoothed Δv_a {sm:e} is not {share} × water_slip's {sl:e}");
    }
    let p: f64 = s.pts.iter().enumerate().map(|(k, q)| q.m * ds0[k]).sum::<f64>() + w.pts.iter().enumerate().map(|(k, q)| q.m * sm_x[k]).sum::<f64>();
    let pz: f64 = s.pts.iter().enumerate().map(|(k, q)| q.m * ds1[k]).sum::<f64>() + w.pts.iter().enumerate().map(|(k, q)| q.m * sm_z[k]).sum::<f64>();
    let scale: f64 = w.pts.iter().enumerate().map(|(k, q)| (q.m * sm_x[k]).abs() + (q.m * sm_z[k]).abs()).sum();
    assert!(p.abs() < TOL * scale && pz.abs() < TOL * scale, "momentum of the smoothed update ({p:e}, {pz:e}) against {scale:e}");
    // a uniform relative velocity: both forms alike
    let (ux, uz) = (vec![0.3; w.pts.len()], vec![-0.2; w.pts.len()]);
    let (_, _, slip_x, _) = run(&ux, &uz, false);
    let (_, _, sm_x, _) = run(&ux, &uz, true);
    let worst = (0..w.pts.len()).map(|k| (sm_x[k] - slip_x[k]).abs() / slip_x[k].abs().max(1e-300)).filter(|r| r.is_finite()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "uniform relative velocity: the forms differ by {worst:e} (relative)");
}

/// (d′) The conjugate-gradient refinement of the stiff drag (k = 2e-7 m/s,
/// τ C/m ~ 1e4) on random velocities of both phases: it conserves momentum
/// to round-off, reaches its velocity tolerance, and its result satisfies the
/// backward-Euler system: the velocity change of each particle equals τ/m
/// times its drag force at the new velocities, to the tolerance (checked
/// against an independent pair sum below).
#[test]
fn refined_stiff_drag_conserves_momentum_and_solves_backward_euler() {
    for axisymmetric in [false, true] {
        let k = 2e-7;
        let sim = randomised(Phases::Both, axisymmetric, k, 59);
        let (w, s, aw, as_) = both_passes(&sim);
        let tau = 1e-3;
        let mut rng = Lcg(11);
        let (svx, svz): (Vec<f64>, Vec<f64>) = (0..s.pts.len()).map(|_| (rng.sym(1.0), rng.sym(1.0))).unzip();
        let (wvx, wvz): (Vec<f64>, Vec<f64>) = (0..w.pts.len()).map(|_| (rng.sym(1.0), rng.sym(1.0))).unzip();
        let v = DragVelocities { soil_vx: &svx, soil_vz: &svz, water_vx: &wvx, water_vz: &wvz };
        let (mut ds0, mut ds1) = (vec![0.0; s.pts.len()], vec![0.0; s.pts.len()]);
        let (mut dw0, mut dw1) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
        let nb = sim.neighbour_lists();
        let ctx = sim.cfg().ctx();
        drag_kick(&DragPairs { ctx: &ctx, soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, Relative::Raw);
        let tol = 1e-6;
        let mut refine = DragRefine::default();
        refine.solve(&DragPairs { ctx: &ctx, soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, tol, 2000);
        eprintln!(
            "refined drag (r–z {axisymmetric}): {} iterations, residual {:.2e} → {:.2e} m/s",
            refine.iterations, refine.residual_start_m_s, refine.residual_end_m_s
        );
        assert!(refine.residual_end_m_s <= tol, "residual {:.3e} m/s after {} iterations", refine.residual_end_m_s, refine.iterations);
        let (mut px, mut pz, mut abs) = (0.0, 0.0, 0.0);
        for (k, p) in s.pts.iter().enumerate() {
            (px, pz, abs) = (px + p.m * ds0[k], pz + p.m * ds1[k], abs + (p.m * ds0[k]).abs() + (p.m * ds1[k]).abs());
        }
        for (k, p) in w.pts.iter().enumerate() {
            (px, pz, abs) = (px + p.m * dw0[k], pz + p.m * dw1[k], abs + (p.m * dw0[k]).abs() + (p.m * dw1[k]).abs());
        }
        check("refined stiff drag", (px, pz, abs), true);
        // backward Euler, soil side: m_i Δv_i = τ Σ_a C_ia (v'_a − v'_i), pairs summed here from positions
        let kern = ctx.kernel;
        let mut worst: f64 = 0.0;
        for (i, si) in s.pts.iter().enumerate() {
            let (mut fx, mut fz) = (0.0, 0.0);
            for (a, pa) in w.pts.iter().enumerate() {
                let r2 = (si.x - pa.x).powi(2) + (si.z - pa.z).powi(2);
                if r2 < kern.support_sq && pa.k_drag > 0.0 {
                    let c = mudline::physics::darcy_drag::pair_coefficient(&ctx, si, pa, kern.w(r2.sqrt()));
                    fx += c * ((wvx[a] + dw0[a]) - (svx[i] + ds0[i]));
                    fz += c * ((wvz[a] + dw1[a]) - (svz[i] + ds1[i]));
                }
            }
            let (ex, ez) = (ds0[i] - tau * fx / si.m, ds1[i] - tau * fz / si.m);
            // the residual is measured after the Jacobi scaling m + τC_i, as the solver does
            let scale = si.m / (si.m + tau * as_.drag[i]);
            worst = worst.max(ex.abs().max(ez.abs()) * scale);
        }
        assert!(worst <= 10.0 * tol, "backward-Euler defect {worst:.3e} m/s (tolerance {:.1e})", 10.0 * tol);
    }
}

/// (Σ F_x, Σ F_z, Σ |F|) of the forces m (a_step − a_pass) on one phase.
/// The re-sort at the end of a step permutes the state arrays but not the
/// rates (`Water::reorder`, `Soil::reorder`), so after the step `ax`, `az`
/// are still in the order of the evaluation, the order of `a_pass`.
fn contact_part(m: &[f64], ax0: &[f64], az0: &[f64], ax1: &[f64], az1: &[f64]) -> (f64, f64, f64) {
    assert_eq!(ax0.len(), ax1.len());
    let (mut fx, mut fz, mut abs) = (0.0, 0.0, 0.0);
    for k in 0..m.len() {
        let (cx, cz) = (m[k] * (ax1[k] - ax0[k]), m[k] * (az1[k] - az0[k]));
        fx += cx;
        fz += cz;
        abs += cx.abs() + cz.abs();
    }
    (fx, fz, abs)
}

/// (e) Contact: the forces the solver's contact stage adds to the particles
/// and the force it books on the body sum to zero. The contact forces are
/// isolated as the difference between the accelerations of a real step
/// (forces + contact, at x_n) and a force pass evaluated on the same packed
/// state (identical inputs, deterministic per-particle sums, so the pass is
/// bit-identical to the step's own); the particle order of the step's rates is the evaluation's. A moving
/// body (velocity controlled, so friction acts against the sliding) with a
/// rough soil interface and a smooth water interface, no ghost walls (those
/// are covered by the pair tests: a ghost's reaction is the pair force).
///
/// Tolerance 1e-9 relative to Σ|F|: the subtraction (a_step − a_pass) loses
/// the digits of a_pass, ~1e-16 · |a_pass| / |F/m| with the penalty force
/// F = 2 m pen/Δt² ≫ m a_pass for any penetration above ~1e-7 d0.
#[test]
fn contact_forces_balance_the_body_force() {
    let text = scene_text(Phases::Both, false, 1e-4)
        + r#"
[[bodies]]
name = "block"
embedded = true
soil_friction = 0.5
water_friction = 0.0
[bodies.shape]
kind = "polygon"
points_m = [[-0.4, -0.3], [0.4, -0.3], [0.4, 0.3], [-0.4, 0.3]]
[bodies.motion]
kind = "velocity"
table = [[0.0, 0.3, -0.2]]
"#;
    let mut sim = Simulation::new(Scene::from_toml(&text).unwrap()).unwrap();
    // push particles towards the body so many start within the contact distance
    let dd = sim.cfg().spacing_m;
    let mut rng = Lcg(5);
    let mut st = sim.save_state();
    let pull = |x: &mut f64, z: &mut f64, rng: &mut Lcg| {
        if x.abs() < 0.7 && z.abs() < 0.6 {
            *x -= 0.3 * dd * x.signum() * rng.next();
            *z -= 0.3 * dd * z.signum() * rng.next();
        }
    };
    if let Some(w) = &mut st.water {
        for a in 0..w.len() {
            pull(&mut w.x[a], &mut w.z[a], &mut rng);
            w.vx[a] = rng.sym(0.5);
            w.vz[a] = rng.sym(0.5);
        }
    }
    if let Some(s) = &mut st.soil {
        for i in 0..s.len() {
            pull(&mut s.x[i], &mut s.z[i], &mut rng);
            s.vx[i] = rng.sym(0.5);
            s.vz[i] = rng.sym(0.5);
        }
    }
    sim.restore_state(&st).unwrap();
    assert_eq!(sim.ghost_count(), 0);

    let (_, _, aw, as_) = both_passes(&sim);
    let before = sim.save_state();
    sim.step(None).unwrap();
    let after = sim.save_state();

    let body = &after.bodies[0];
    assert!(body.contact_count > 10, "only {} particles in contact", body.contact_count);
    let (w0, w1) = (before.water.as_ref().unwrap(), after.water.as_ref().unwrap());
    let fw = contact_part(&w0.mass, &aw.ax, &aw.az, &w1.ax, &w1.az);
    let (s0, s1) = (before.soil.as_ref().unwrap(), after.soil.as_ref().unwrap());
    let fs = contact_part(&s0.mass, &as_.ax, &as_.az, &s1.ax, &s1.az);
    // each phase balances its own share of the body force
    for (what, f, b) in [("water", fw, body.force_water_n), ("soil", fs, body.force_soil_n)] {
        let r = ((f.0 + b[0]).abs() + (f.1 + b[1]).abs()) / f.2;
        assert!(f.2 > 0.0 && r < 1e-9, "{what}: contact forces {f:?} vs body share {b:?}: residual {r:.3e}");
    }
    let (fx, fz, abs) = (fw.0 + fs.0, fw.1 + fs.1, fw.2 + fs.2);
    let fb = body.force_n();
    let (rx, rz) = ((fx + fb[0]).abs() / abs, (fz + fb[1]).abs() / abs);
    eprintln!("contact: Σ F_particles = ({fx:.4e}, {fz:.4e}) N/m, body force = ({:.4e}, {:.4e}) N/m, residual {rx:.1e}, {rz:.1e}", fb[0], fb[1]);
    assert!(rx < 1e-9 && rz < 1e-9, "contact forces on particles and body do not balance: {rx:.3e}, {rz:.3e}");
}

/// (d″) A motion both phases share is not relative motion. Soil and pore water
/// on the same lattice sites (the scene as built, no randomising) moving with
/// one quadratic velocity field u(x) (shear, rotation and curvature): with the
/// corrected relative velocity the drag kick leaves every particle whose
/// kernel sees only the mixture as it is, to round-off (on a lattice the
/// interpolation error of a quadratic field is the same at every site, so it
/// cancels between the two ends of a pair). The raw pair form reads the
/// field's increments between the particles as slip and changes them by a
/// finite amount (the spurious viscosity of the `particle` form). Both with
/// the clay's stiff k = 2e-7 m/s; and a uniform relative velocity is dragged
/// the same by both forms.
#[test]
fn a_shared_motion_is_not_dragged() {
    let scene = Scene::from_toml(&scene_text(Phases::Both, false, 2e-7)).unwrap();
    let sim = Simulation::new(scene).unwrap();
    let (w, s, aw, as_) = both_passes(&sim);
    let h = sim.cfg().ctx().kernel.h;
    let nb = sim.neighbour_lists();
    // the mixture block is x ∈ [−1, 1], z ∈ [−1, 0.5]; a particle 4h inside has
    // all its pairs' ends, and their kernels, inside the mixture
    let inside = |x: f64, z: f64| x.abs() < 1.0 - 4.0 * h && z > -1.0 + 4.0 * h && z < 0.5 - 4.0 * h;
    let tau = 1e-3;
    let kick = |u: &dyn Fn(f64, f64) -> [f64; 2], uw: &dyn Fn(f64, f64) -> [f64; 2], corrected: bool| {
        let (svx, svz): (Vec<f64>, Vec<f64>) = s.pts.iter().map(|p| (u(p.x, p.z)[0], u(p.x, p.z)[1])).unzip();
        let (wvx, wvz): (Vec<f64>, Vec<f64>) = w.pts.iter().map(|p| (uw(p.x, p.z)[0], uw(p.x, p.z)[1])).unzip();
        let v = DragVelocities { soil_vx: &svx, soil_vz: &svz, water_vx: &wvx, water_vz: &wvz };
        let (mut rs, mut rw) = (vec![[0.0; 2]; s.pts.len()], vec![[0.0; 2]; w.pts.len()]);
        soil_motion_at_particles(s, w, &v, &sim.cfg().ctx().kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: Some(&mut rs[..]), at_water: &mut rw });
        let (mut ds0, mut ds1) = (vec![0.0; s.pts.len()], vec![0.0; s.pts.len()]);
        let (mut dw0, mut dw1) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
        let rel = if corrected { Relative::Corrected { at_soil: &rs[..], at_water: &rw[..] } } else { Relative::Raw };
        drag_kick(&DragPairs { ctx: &sim.cfg().ctx(), soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, rel);
        let inner_s: Vec<[f64; 2]> = s.pts.iter().enumerate().filter(|(_, p)| inside(p.x, p.z)).map(|(k, _)| [ds0[k], ds1[k]]).collect();
        let inner_w: Vec<[f64; 2]> = w.pts.iter().enumerate().filter(|(_, p)| inside(p.x, p.z)).map(|(k, _)| [dw0[k], dw1[k]]).collect();
        (inner_s, inner_w)
    };
    let max = |d: &[[f64; 2]]| d.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
    let u = |x: f64, z: f64| [0.5 + 0.3 * z - 0.2 * x + 0.4 * x * z - 0.3 * z * z, -0.1 + 0.6 * x + 0.1 * z + 0.5 * x * x - 0.2 * x * z];
    let (cs, cw) = kick(&u, &u, true);
    let (rs, rw) = kick(&u, &u, false);
    assert!(cs.len() >= 50 && cw.len() >= 50, "only {} / {} interior particles", cs.len(), cw.len());
    let (c, r) = (max(&cs).max(max(&cw)), max(&rs).max(max(&rw)));
    eprintln!("shared quadratic motion, largest drag Δv 4h inside: corrected {c:.2e} m/s, raw pairs {r:.2e} m/s");
    assert!(c < 1e-12, "the corrected drag changes a shared motion by {c:.3e} m/s");
    assert!(r > 1e-3, "the raw pair drag should read the shared motion's increments as slip, Δv = {r:.3e} m/s");
    // a uniform relative velocity (water 1 m/s faster in x, on the shared field): the same
    // velocity changes from both forms
    let uw = |x: f64, z: f64| [u(x, z)[0] + 1.0, u(x, z)[1]];
    let ((cs, cw), (rs, rw)) = (kick(&u, &uw, true), kick(&u, &uw, false));
    let uniform = |a: &[[f64; 2]], b: &[[f64; 2]]| a.iter().zip(b).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(0.0, f64::max);
    let (raw_s, raw_w) = kick(&|_, _| [0.0, 0.0], &|_, _| [1.0, 0.0], false);
    let d = uniform(&cs, &raw_s).max(uniform(&cw, &raw_w));
    eprintln!("uniform slip on a shared motion: corrected form differs from the pure-slip kick by {d:.2e} m/s (|Δv| up to {:.3} m/s); raw form by {:.2e}", max(&cs).max(max(&cw)), uniform(&rs, &raw_s).max(uniform(&rw, &raw_w)));
    assert!(d < 1e-12 * max(&cs).max(max(&cw)).max(1.0), "the corrected drag of a uniform slip depends on the shared motion: {d:.3e} m/s");
}

/// (d‴) The corrected drag under stiff coupling (clay k = 2e-7 m/s, τ C/m up
/// to ~1e4) on random velocities of both phases, applied 200 times in a row
/// without any other force: it only dissipates (the kinetic energy never
/// rises from one kick to the next), no speed grows past the largest initial
/// one, and the water's slip relative to the soil motion falls.
#[test]
fn stiff_corrected_drag_is_stable_and_dissipative() {
    for axisymmetric in [false, true] {
        let sim = randomised(Phases::Both, axisymmetric, 2e-7, 61);
        let (w, s, aw, as_) = both_passes(&sim);
        let nb = sim.neighbour_lists();
        let ctx = sim.cfg().ctx();
        let tau = 1e-3;
        let stiff = s.pts.iter().zip(&as_.drag).map(|(p, c)| tau * c / p.m).fold(0.0, f64::max);
        let mut rng = Lcg(13);
        let (mut svx, mut svz): (Vec<f64>, Vec<f64>) = (0..s.pts.len()).map(|_| (rng.sym(1.0), rng.sym(1.0))).unzip();
        let (mut wvx, mut wvz): (Vec<f64>, Vec<f64>) = (0..w.pts.len()).map(|_| (rng.sym(1.0), rng.sym(1.0))).unzip();
        let energy = |svx: &[f64], svz: &[f64], wvx: &[f64], wvz: &[f64]| {
            s.pts.iter().enumerate().map(|(k, p)| p.m * (svx[k] * svx[k] + svz[k] * svz[k])).sum::<f64>()
                + w.pts.iter().enumerate().map(|(k, p)| p.m * (wvx[k] * wvx[k] + wvz[k] * wvz[k])).sum::<f64>()
        };
        let vmax0 = svx.iter().chain(&svz).chain(&wvx).chain(&wvz).fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut rs, mut rw) = (vec![[0.0; 2]; s.pts.len()], vec![[0.0; 2]; w.pts.len()]);
        let (mut ds0, mut ds1) = (vec![0.0; s.pts.len()], vec![0.0; s.pts.len()]);
        let (mut dw0, mut dw1) = (vec![0.0; w.pts.len()], vec![0.0; w.pts.len()]);
        let mut e = energy(&svx, &svz, &wvx, &wvz);
        let (e0, mut slip0, mut slip) = (e, 0.0, 0.0);
        for k in 0..200 {
            let v = DragVelocities { soil_vx: &svx, soil_vz: &svz, water_vx: &wvx, water_vz: &wvz };
            soil_motion_at_particles(s, w, &v, &ctx.kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: Some(&mut rs[..]), at_water: &mut rw });
            // rms slip: water velocity relative to the soil motion at it
            slip = (wvx.iter().zip(&wvz).zip(&rw).map(|((x, z), r)| (x - r[0]).powi(2) + (z - r[1]).powi(2)).sum::<f64>() / w.pts.len() as f64).sqrt();
            if k == 0 {
                slip0 = slip;
            }
            drag_kick(&DragPairs { ctx: &ctx, soil: s, water: w, soil_drag_total: &as_.drag, water_drag_total: &aw.drag, v: &v, sw: &nb.sw, ws: &nb.ws }, tau, DragChange { soil: (&mut ds0, &mut ds1), water: (&mut dw0, &mut dw1) }, Relative::Corrected { at_soil: &rs, at_water: &rw });
            for i in 0..s.pts.len() {
                svx[i] += ds0[i];
                svz[i] += ds1[i];
            }
            for a in 0..w.pts.len() {
                wvx[a] += dw0[a];
                wvz[a] += dw1[a];
            }
            let e1 = energy(&svx, &svz, &wvx, &wvz);
            assert!(e1 <= e * (1.0 + 1e-12), "kick {k}: kinetic energy rose from {e:.6e} to {e1:.6e}");
            e = e1;
            let vmax = svx.iter().chain(&svz).chain(&wvx).chain(&wvz).fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(vmax <= vmax0 * (1.0 + 1e-12), "kick {k}: a speed grew to {vmax:.4} m/s (largest initial {vmax0:.4})");
        }
        eprintln!(
            "corrected stiff drag (r–z {axisymmetric}, max τ C/m = {stiff:.2e}): 200 kicks, energy {:.3} of the start, rms slip {slip0:.3e} → {slip:.3e} m/s",
            e / e0
        );
        assert!(stiff > 1e3, "not stiff: τ C/m = {stiff:.3e}");
        // (measured: the rms of v_a − ŝ(x_a) falls 9× in 200 kicks on these random
        // fields, whose soil part is itself rough at the particle scale; the exact
        // removal of a uniform slip is checked in `a_shared_motion_is_not_dragged`)
        assert!(slip < slip0, "the slip grew from {slip0:.3e} to {slip:.3e} m/s");
    }
}
