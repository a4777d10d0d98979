//! Bad input and bad states: errors that name what is wrong, exact state
//! save/restore, and runs that go wrong stopping with a diagnosis instead of
//! carrying NaN.
//!
//! - Scene errors (`SceneError`) name the key (dotted path, or the line for
//!   parse errors) and say what is allowed: unknown key, negative spacing,
//!   porosity 1.2, a missing or empty region list.
//! - `save_state` / `restore_state` continue bit-identically (same
//!   simulation, and a fresh simulation of the same scene, as the FMU does).
//! - A NaN injected into a particle, or a setup that blows up, stops with a
//!   `StepError` naming the phase and a particle; every step that returns Ok
//!   leaves a finite state.

mod common;

use mudline::sim::Phase;
use mudline::{Scene, SceneError, Simulation, StepError};

fn hydrostatic_text() -> String {
    std::fs::read_to_string(common::scene_path("hydrostatic.toml")).unwrap()
}

/// The text with `from` replaced once (which must occur).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "scene text lacks `{from}`");
    text.replacen(from, to, 1)
}

fn scene_error(text: &str) -> SceneError {
    match Scene::from_toml(text) {
        Ok(_) => panic!("scene accepted"),
        Err(e) => e,
    }
}

#[test]
fn unknown_key_names_the_key_its_line_and_the_allowed_keys() {
    let text = edit(&hydrostatic_text(), "cfl = 0.3 ", "cfl = 0.3\nspacing = 0.1 ");
    let line = 1 + text[..text.find("spacing = 0.1").unwrap()].matches('\n').count();
    let e = scene_error(&text);
    assert_eq!(e.key, format!("line {line}"), "{e}");
    assert!(e.message.contains("unknown field `spacing`"), "{e}");
    assert!(e.message.contains("`spacing_m`"), "the message lists the allowed keys: {e}");
}

#[test]
fn negative_spacing_names_the_key_and_the_range() {
    let e = scene_error(&edit(&hydrostatic_text(), "spacing_m = 0.1 ", "spacing_m = -0.4 "));
    assert_eq!(e.key, "simulation.spacing_m", "{e}");
    assert!(e.message.contains("-0.4") && e.message.contains("> 0"), "{e}");
    // and Simulation::new on an edited Scene checks the same
    let mut scene = common::scene("hydrostatic.toml");
    scene.simulation.spacing_m = -0.4;
    let e = Simulation::new(scene).err().expect("negative spacing accepted");
    assert_eq!(e.key, "simulation.spacing_m", "{e}");
}

#[test]
fn porosity_above_one_names_the_key_and_the_range() {
    let e = scene_error(&edit(&hydrostatic_text(), "porosity = 0.4 ", "porosity = 1.2 "));
    assert_eq!(e.key, "soil.porosity", "{e}");
    assert!(e.message.contains("1.2") && e.message.contains("(0, 1)"), "{e}");
}

#[test]
fn zero_drag_substeps_names_the_key_and_the_range() {
    let e = scene_error(&edit(&hydrostatic_text(), "porosity = 0.4 ", "porosity = 0.4\ndrag_substeps = 0 "));
    assert_eq!(e.key, "soil.drag_substeps", "{e}");
    assert!(e.message.contains("[1, 64]"), "{e}");
}

#[test]
fn local_damping_of_one_names_the_key_and_the_range() {
    let e = scene_error(&edit(&hydrostatic_text(), "porosity = 0.4 ", "porosity = 0.4\nlocal_damping = 1.0 "));
    assert_eq!(e.key, "soil.local_damping", "{e}");
    assert!(e.message.contains("[0, 1)"), "{e}");
}

#[test]
fn missing_or_empty_regions_name_the_key() {
    let text = hydrostatic_text();
    // no [[soil.regions]] table at all: a parse error naming the field and the line of [soil]
    let i = text.find("[[soil.regions]]").unwrap();
    let j = i + text[i..].find("[[probes]]").unwrap();
    let without = format!("{}{}", &text[..i], &text[j..]);
    let soil_line = 1 + without[..without.find("[soil]").unwrap()].matches('\n').count();
    let e = scene_error(&without);
    assert!(e.message.contains("missing field `regions`"), "{e}");
    assert_eq!(e.key, format!("line {soil_line}"), "{e}");
    // an empty list: a range error naming the key
    let mut scene = common::scene("hydrostatic.toml");
    scene.soil.as_mut().unwrap().regions.clear();
    let e = scene.validate().err().expect("empty regions accepted");
    assert_eq!(e.key, "soil.regions", "{e}");
    assert!(e.message.contains("at least one region"), "{e}");
    // the file name is part of the error read from a file
    let e = Scene::from_file(std::path::Path::new("/nonexistent/scene.toml")).err().unwrap();
    assert!(e.to_string().starts_with("/nonexistent/scene.toml: file: cannot read"), "{e}");
}

/// Everything that evolves, as bit patterns, for exact comparison.
fn fingerprint(sim: &Simulation) -> Vec<u64> {
    let st = sim.save_state();
    let mut v = vec![st.time_s.to_bits(), st.step, st.dt_prev_s.to_bits(), st.pe_diffusion_pending_s.to_bits(), st.wall_crossings];
    if let Some(w) = &st.water {
        v.extend(w.id.iter().map(|&i| i as u64));
        for a in [&w.x, &w.z, &w.vx, &w.vz, &w.rho, &w.mass, &w.pressure] {
            v.extend(a.iter().map(|x| x.to_bits()));
        }
    }
    if let Some(s) = &st.soil {
        v.extend(s.id.iter().map(|&i| i as u64));
        for a in [&s.x, &s.z, &s.vx, &s.vz, &s.porosity, &s.sxx, &s.szz, &s.sxz, &s.shh, &s.plastic_strain, &s.excess_pore_pressure] {
            v.extend(a.iter().map(|x| x.to_bits()));
        }
    }
    for b in &st.bodies {
        v.extend([b.offset_m[0], b.offset_m[1], b.velocity_m_s[0], b.velocity_m_s[1], b.force_soil_n[1], b.force_water_n[1]].map(f64::to_bits));
    }
    v
}

/// Spudcan in sand at Δd = 0.5 m (both phases, a moving ghost-walled body
/// in frictional contact): 1,500 steps (the spudcan 0.3 m down, in contact),
/// save, 200 more steps; restore and run the 200 steps again, in the same
/// simulation and in a fresh one; every state value must match bit for bit.
#[test]
fn save_and_restore_continue_bit_identically() {
    let mut scene = common::scene("spudcan_sand.toml");
    scene.simulation.spacing_m = 0.5;
    let mut sim = Simulation::new(scene.clone()).unwrap();
    for _ in 0..1500 {
        sim.step(None).unwrap();
    }
    assert!(sim.bodies()[0].contact_count > 0, "the spudcan should be in contact by now");
    let saved = sim.save_state();
    let run = |sim: &mut Simulation| {
        for _ in 0..200 {
            sim.step(None).unwrap();
        }
        fingerprint(sim)
    };
    let first = run(&mut sim);
    sim.restore_state(&saved).unwrap();
    let again = run(&mut sim);
    assert!(first == again, "restored run differs from the original");
    let mut fresh = Simulation::new(scene).unwrap();
    fresh.restore_state(&saved).unwrap();
    let other = run(&mut fresh);
    assert!(first == other, "run restored into a fresh simulation differs from the original");
    // a state of another scene is refused
    let dam = Simulation::new(common::scene("dam_break.toml")).unwrap();
    let e = sim.restore_state(&dam.save_state()).err().expect("foreign state accepted");
    assert_eq!(e, StepError::DifferentScene, "{e}");
}

/// The undrained clay at Δd = 0.5 m, whose pore-pressure diffusion runs every
/// `undrained_diffusion_every` steps over the time since it last ran: saved
/// between two runs of it, restored, and stepped past the next two, in the same
/// simulation and in a fresh one; every state value matches bit for bit.
#[test]
fn undrained_clay_save_and_restore_continue_bit_identically() {
    let mut scene = common::scene("spudcan_clay.toml");
    scene.simulation.spacing_m = 0.5;
    let mut sim = Simulation::new(scene.clone()).unwrap();
    let every = sim.soil_params().unwrap().undrained_diffusion_every;
    assert!(every > 1, "the clay's diffusion runs every {every} steps");
    for _ in 0..(3 * every + every / 2) {
        sim.step(None).unwrap();
    }
    let saved = sim.save_state();
    assert!(saved.pe_diffusion_pending_s > 0.0, "saved between two runs of the diffusion");
    let run = |sim: &mut Simulation| {
        for _ in 0..2 * every {
            sim.step(None).unwrap();
        }
        fingerprint(sim)
    };
    let first = run(&mut sim);
    sim.restore_state(&saved).unwrap();
    assert!(run(&mut sim) == first, "restored run differs from the original");
    let mut fresh = Simulation::new(scene).unwrap();
    fresh.restore_state(&saved).unwrap();
    assert!(run(&mut fresh) == first, "run restored into a fresh simulation differs from the original");
}

/// Every value a step leaves behind is finite (the solver's promise: a step
/// that returns Ok carries no NaN).
fn assert_finite(sim: &Simulation) {
    if let Some(w) = sim.water() {
        for a in 0..w.len() {
            let ok = [w.x[a], w.z[a], w.vx[a], w.vz[a], w.rho[a], w.pressure[a]].iter().all(|v| v.is_finite());
            assert!(ok, "step {} returned Ok with water particle {} non-finite", sim.steps(), w.id[a]);
        }
    }
    if let Some(s) = sim.soil() {
        for i in 0..s.len() {
            let ok = [s.x[i], s.z[i], s.vx[i], s.vz[i], s.sxx[i], s.szz[i], s.sxz[i], s.shh[i], s.porosity[i]].iter().all(|v| v.is_finite());
            assert!(ok, "step {} returned Ok with soil particle {} non-finite", sim.steps(), s.id[i]);
        }
    }
}

/// Steps until an error (at most `max` steps), checking every Ok state.
fn run_to_error(sim: &mut Simulation, max: u64) -> StepError {
    for _ in 0..max {
        match sim.step(None) {
            Ok(_) => assert_finite(sim),
            Err(e) => return e,
        }
    }
    panic!("no error within {max} steps")
}

/// The particle an `Unstable` error names, if it is of `phase`.
fn named(e: &StepError, phase: Phase) -> Option<u32> {
    match e {
        StepError::Unstable { phase: p, particle, .. } if *p == phase => Some(*particle),
        _ => None,
    }
}

/// Ids of the particles of one phase within one kernel support (2h) of (x, z).
fn ids_near(sim: &Simulation, water: bool, x: f64, z: f64) -> Vec<u32> {
    let r = 2.0 * sim.scene().smoothing_length_m();
    let (ids, xs, zs) = match water {
        true => {
            let w = sim.water().unwrap();
            (&w.id, &w.x, &w.z)
        }
        false => {
            let s = sim.soil().unwrap();
            (&s.id, &s.x, &s.z)
        }
    };
    (0..ids.len()).filter(|&k| (xs[k] - x).hypot(zs[k] - z) <= r).map(|k| ids[k]).collect()
}

/// Edits water particle `k` of a saved state of `sim` and runs one step of a
/// fresh simulation restored from it: the error, which must name a water
/// particle within a support of the edited one, and that particle's (id, z).
fn water_edited(sim: &Simulation, k: usize, edit: impl FnOnce(&mut mudline::particles::Water)) -> (StepError, u32, f64) {
    let mut st = sim.save_state();
    let w = st.water.as_mut().unwrap();
    let (id, x, z) = (w.id[k], w.x[k], w.z[k]);
    edit(w);
    let mut run = Simulation::new(sim.scene().clone()).unwrap();
    run.restore_state(&st).unwrap();
    let near = ids_near(&run, true, x, z);
    let e = run_to_error(&mut run, 1);
    let n = named(&e, Phase::Water).unwrap_or_else(|| panic!("no water particle named: {e}"));
    assert!(near.contains(&n), "names water particle {n}, not one within a support of particle {id}: {e}");
    (e, id, z)
}

/// A NaN velocity of one water particle: the first step stops with an error
/// naming a water particle within one support of it (the NaN reaches its
/// neighbours in that step's force pass).
#[test]
fn nan_in_a_water_velocity_stops_with_the_phase_and_particle() {
    let mut scene = common::scene("dam_break.toml");
    scene.simulation.spacing_m = 0.1;
    let sim = Simulation::new(scene).unwrap();
    let k = sim.water().unwrap().len() / 2;
    let (e, id, _) = water_edited(&sim, k, |w| w.vx[k] = f64::NAN);
    eprintln!("NaN in the velocity of water particle {id}: {e}");
    assert!(e.to_string().contains("NaN") && e.to_string().starts_with("unstable"), "{e}");
}

/// A NaN effective stress of one soil particle: the error should name the
/// soil and a particle within one support of it (the NaN spreads to the soil
/// neighbours' accelerations, then through the drag to the pore water).
#[test]
fn nan_in_a_soil_stress_stops_with_the_phase_and_particle() {
    let mut scene = common::scene("hydrostatic.toml");
    scene.simulation.spacing_m = 0.2;
    let mut sim = Simulation::new(scene).unwrap();
    let mut st = sim.save_state();
    let s = st.soil.as_mut().unwrap();
    let k = 30;
    let (id, x, z) = (s.id[k], s.x[k], s.z[k]);
    s.sxx[k] = f64::NAN;
    sim.restore_state(&st).unwrap();
    let near = ids_near(&sim, false, x, z);
    let e = run_to_error(&mut sim, 1);
    eprintln!("NaN in σ'xx of soil particle {id}: {e}");
    let n = named(&e, Phase::Soil).unwrap_or_else(|| panic!("no soil particle named: {e}"));
    assert!(near.contains(&n), "names soil particle {n}, not one within a support of particle {id}: {e}");
}

/// An out-of-range density in one pore-water particle of coupled soil stops
/// with advice for water at the soil: the drained model where the soil
/// drains freely (a smaller Courant number does not stop the mudline mode of
/// docs/method.md §2.12; the r–z column of `hydrostatic.toml` at k = 1 m/s,
/// Δd 0.1 m, stopped so at 8.74 s with free water at the mudline, and runs
/// its 10 s drained). The same in free water more than a support above the
/// mudline gets the general advice.
#[test]
fn unstable_water_at_coupled_soil_is_advised_the_drained_model() {
    let mut scene = common::scene("hydrostatic.toml");
    scene.simulation.spacing_m = 0.2;
    let sim = Simulation::new(scene).unwrap();
    let mudline = 2.0;
    let (pore, free) = {
        let w = sim.water().unwrap();
        let deep = (0..w.len()).find(|&a| w.z[a] < mudline - 0.5).expect("pore water");
        let top = (0..w.len()).max_by(|&a, &b| w.z[a].total_cmp(&w.z[b])).unwrap();
        (deep, top)
    };
    for (k, pore_water) in [(pore, true), (free, false)] {
        let (e, id, z) = water_edited(&sim, k, |w| w.rho[k] *= 1.8);
        eprintln!("water particle {id} at z = {z:.2} m compressed: {e}");
        let text = e.to_string();
        assert_eq!(text.contains("soil.drainage = \"drained\""), pore_water, "{e}");
        assert!(text.contains("simulation.cfl"), "{e}");
    }
}

/// An unstable setup: the dam break with the artificial pressure at ε = 1
/// (five times the paper's 0.2; `water.artificial_pressure` documents that
/// at a free-surface tip it feeds the tension it answers). It must stop
/// within 2,000 steps (Δd = 0.1 m) with an "unstable" error naming a water
/// particle, its velocity and density, and leave a finite state after every
/// step before that. (A Courant number of 1.0, the largest the scene
/// accepts, runs stably for 5,000 steps in the hydrostatic and
/// consolidation scenes: not an unstable setup here.)
#[test]
fn blow_up_stops_with_a_diagnosis() {
    let mut scene = common::scene("dam_break.toml");
    scene.simulation.spacing_m = 0.1;
    scene.water.as_mut().unwrap().artificial_pressure = 1.0;
    let mut sim = Simulation::new(scene).unwrap();
    let e = run_to_error(&mut sim, 2000);
    eprintln!("blow-up after {} steps: {e}", sim.steps());
    let n = named(&e, Phase::Water).unwrap_or_else(|| panic!("no water particle named: {e}"));
    assert!(sim.water().unwrap().id.contains(&n));
    assert!(e.to_string().starts_with("unstable at t = "), "{e}");
    assert!(e.to_string().contains("velocity") && e.to_string().contains("density"), "{e}");
}

/// The step guard: `simulation.max_steps` stops a run with an error naming the key.
#[test]
fn max_steps_stops_with_the_key() {
    let mut scene = common::scene("dam_break.toml");
    scene.simulation.spacing_m = 0.1;
    scene.simulation.max_steps = Some(5);
    let mut sim = Simulation::new(scene).unwrap();
    let e = run_to_error(&mut sim, 10);
    assert_eq!(sim.steps(), 5);
    assert!(matches!(e, StepError::StepLimit { max_steps: 5, .. }), "{e}");
    assert!(e.to_string().contains("simulation.max_steps = 5"), "{e}");
}

#[test]
fn free_water_spacing_ratio_names_the_key_and_the_range() {
    let with = |v: &str| edit(&hydrostatic_text(), "reference_level_m = 3.0 ", &format!("reference_level_m = 3.0\nfree_water_spacing_ratio = {v} "));
    let e = scene_error(&with("1.5"));
    assert_eq!(e.key, "water.free_water_spacing_ratio", "{e}");
    assert!(e.message.contains("1.5") && e.message.contains("[0.25, 1]"), "{e}");
    let e = scene_error(&edit(&with("0.5"), "delta_sph = 0.1 ", "delta_sph = 0.1\npacking_relaxation = 0.01 "));
    assert_eq!(e.key, "water.packing_relaxation", "{e}");
}

/// Wall particles for a body's water need a fixed, ghost-walled body in plane
/// strain; otherwise the scene is refused with the key and the reason.
#[test]
fn water_wall_particles_names_the_key_and_what_it_needs() {
    let text = std::fs::read_to_string(common::scene_path("utube.toml")).unwrap();
    assert!(Scene::from_toml(&text).is_ok());
    let e = scene_error(&edit(&text, "ghost_walls = true ", "ghost_walls = false "));
    assert_eq!(e.key, "bodies[0].water_wall_particles", "{e}");
    assert!(e.message.contains("ghost_walls = true"), "{e}");
    let e = scene_error(&edit(&text, "[bodies.motion]\nkind = \"fixed\"", "[bodies.motion]\nkind = \"velocity\"\ntable = [[0.0, 0.0, 0.0]]"));
    assert_eq!(e.key, "bodies[0].water_wall_particles", "{e}");
    assert!(e.message.contains("fixed"), "{e}");
}

/// Free water on its own lattice (Δd_w = (2/3) Δd over n = 0.45 soil, the
/// U-tube's choice): a free particle away from the soil weighs ρ̃ Δd_w², 1.23 %
/// below a pore particle's n ρ̃ Δd² at the same ρ̃, the free lattice holds
/// (1/ratio)² as many sites per area, and no free site stands closer than
/// half its spacing to the soil. (The lattice is fitted to the regions: where
/// a region edge does not divide evenly by Δd_w, at x = 1.5 and 2.5 m and
/// z = 3.35 m here, the free sites' cells are a little narrower or wider than
/// Δd_w and weigh accordingly.)
#[test]
fn free_water_lattice_matches_the_pore_water_mass() {
    let mut scene = common::scene("utube.toml");
    scene.simulation.spacing_m = 0.1;
    let ratio = 2.0 / 3.0;
    scene.water.as_mut().unwrap().free_water_spacing_ratio = Some(ratio);
    let report = mudline::scene::build_report(&scene).unwrap();
    let [fx, fz] = report.free_water_lattice.expect("free water has its own lattice");
    let spacing = |pieces: &[mudline::scene::AxisPiece], v: f64| {
        pieces.iter().find(|p| v >= p.from_m && v < p.to_m).expect("a site inside the domain").spacing_m
    };
    let sim = Simulation::new(scene.clone()).unwrap();
    let w = sim.water().unwrap();
    let n0 = scene.soil.as_ref().unwrap().porosity;
    let (dd, dw) = (0.1, 0.1 * ratio);
    let (mut pore, mut free) = (0, 0);
    for a in 0..w.len() {
        // mass / intrinsic density: the site's mixture volume share
        let v = w.mass[a] / (w.rho[a] / w.porosity[a]);
        let in_soil = (1.5..2.5).contains(&w.x[a]) && w.z[a] < 1.0;
        if in_soil {
            pore += 1;
            assert!((v / (n0 * dd * dd) - 1.0).abs() < 1e-9 || w.porosity[a] > n0 + 1e-6, "pore particle {a}: {v}");
        } else {
            free += 1;
            let (cx, cz) = (spacing(&fx, w.x[a]), spacing(&fz, w.z[a]));
            let gap = (1.5 - w.x[a]).max(w.x[a] - 2.5).max(w.z[a] - 1.0);
            assert!(gap >= 0.5 * cx.min(cz) - 1e-9, "free site {a} at ({}, {}) is {gap} m from the soil", w.x[a], w.z[a]);
            // the ratio's mass error against the pore particles, plus the n_a < 1 blend at the faces
            assert!(v <= cx * cz * (1.0 + 1e-9), "free particle {a}: {v} > its cell {cx} × {cz} m²");
        }
    }
    assert_eq!(pore, 100, "pore sites: the soil's 10 × 10 lattice");
    let free_area = 1.5 + 1.0 * (3.35 - 1.0) + 1.5 + 1.0 * (2.0 - 1.0); // channel either side of the block, plus the arms
    let expected = free_area / (dw * dw);
    assert!((free as f64 / expected - 1.0).abs() < 0.05, "{free} free sites against {expected:.0} for {free_area} m²");
    // free particles with no soil in reach, against a pore particle of the same ρ̃
    let expected_ratio = dw * dw / (n0 * dd * dd);
    assert!((expected_ratio - 1.0).abs() < 0.013, "the ratio's mass mismatch {expected_ratio}");
    let mut far = 0;
    for a in (0..w.len()).filter(|&a| w.porosity[a] == 1.0) {
        let rho_i = w.rho[a] / w.porosity[a];
        let ratio = w.mass[a] / (n0 * rho_i * dd * dd);
        let cell_ratio = spacing(&fx, w.x[a]) * spacing(&fz, w.z[a]) / (n0 * dd * dd);
        assert!((ratio - cell_ratio).abs() < 1e-9, "free particle {a}: mass ratio {ratio} against its cell's {cell_ratio}");
        far += 1;
    }
    assert!(far > free / 2, "only {far} of {free} free particles have no soil in reach");
}
