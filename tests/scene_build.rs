//! Scenes build what they say (issue 22, item 2).
//!
//! - The lattice is fitted to the regions: a region 2.05 m wide at Δd 0.1 m
//!   ends its last column half its spacing from the wall (it was 0.1 m), and
//!   at Δd 2.0 m the sand's mudline stays at 7 m (it was 6 m), with masses
//!   that fill the regions' areas exactly.
//! - Where every region divides evenly by Δd the sites are the plain lattice
//!   x_min + (i + ½)Δd bit for bit, as before the fitting.
//! - A body that covers soil at t = 0 is refused, naming it and the overlap,
//!   unless `embedded = true` (then the report counts what it removed); a
//!   body resting on a fitted region's edge keeps the row under it.
//! - Structure features under one spacing are reported.

mod common;

use mudline::scene::{build_particles, BuildReport, InitialParticles, Scene};

fn build(scene: &Scene) -> InitialParticles {
    build_particles(scene).unwrap_or_else(|e| panic!("{e}"))
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
}

fn min(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// The hydrostatic column, 2.05 m wide (domain and regions) at Δd 0.1 m.
fn column_2_05() -> Scene {
    let mut s = common::scene("hydrostatic.toml");
    assert_eq!(s.simulation.spacing_m, 0.1);
    s.domain.x_max_m = 2.05;
    for r in s.water.as_mut().unwrap().regions.iter_mut().chain(s.soil.as_mut().unwrap().regions.iter_mut()) {
        r.x_m = Some([0.0, 2.05]);
    }
    s
}

#[test]
fn a_region_that_does_not_divide_evenly_meets_its_walls_at_half_its_spacing() {
    let scene = column_2_05();
    let p = build(&scene);
    let r = &p.report.soil_regions[0];
    let sx = r.spacing_x_m;
    assert_eq!(sx[0], sx[1], "one spacing across the region: {sx:?}");
    let sx = sx[0];
    eprintln!("2.05 m at Δd 0.1 m: {} columns at {sx} m", (2.05 / sx).round());
    assert!((sx - 0.1).abs() <= 0.05 * 0.1, "fitted spacing {sx} m, Δd 0.1 m");
    let so = p.soil.as_ref().unwrap();
    // before the fitting the last column stood at 1.95 m, 0.1 m from the wall
    let (first, last) = (min(&so.x), max(&so.x));
    assert!((first - 0.5 * sx).abs() <= 1e-12, "first column at {first} m, half the spacing is {} m", 0.5 * sx);
    assert!((2.05 - last - 0.5 * sx).abs() <= 1e-12, "last column {} m from the wall, half the spacing is {} m", 2.05 - last, 0.5 * sx);
    let w = p.water.as_ref().unwrap();
    assert!((2.05 - max(&w.x) - 0.5 * sx).abs() <= 1e-12, "water's last column {} m from the wall", 2.05 - max(&w.x));
    // the particles' volumes are their cells: the soil's mass is (1 − n) ρs × area
    let ss = scene.soil.as_ref().unwrap();
    let mass: f64 = so.mass.iter().sum();
    let expected = (1.0 - ss.porosity) * ss.grain_density_kg_m3 * 2.05 * 2.0;
    assert!((mass / expected - 1.0).abs() <= 1e-12, "soil mass {mass} kg/m, the region holds {expected} kg/m");
    let sz = r.spacing_z_m[0];
    for k in 0..so.x.len() {
        let m = (1.0 - ss.porosity) * ss.grain_density_kg_m3 * sx * sz;
        assert!((so.mass[k] / m - 1.0).abs() <= 1e-12, "particle {k}: mass {} against its cell's {m}", so.mass[k]);
    }
    assert_eq!(r.particles, so.x.len());
    assert!((r.built_top_m - 2.0).abs() <= 1e-12 && (p.report.water_regions[0].built_top_m - 3.0).abs() <= 1e-12, "{:#?}", p.report);
}

#[test]
fn a_coarse_spacing_keeps_the_mudline_where_the_scene_says() {
    // the coupled sand: its water region reaches 10 m
    let mut scene = common::scene("spudcan_sand.toml");
    scene.set_drainage(mudline::scene::Drainage::Coupled).unwrap();
    scene.simulation.spacing_m = 2.0;
    let p = build(&scene);
    let rep = &p.report;
    eprintln!("{rep}");
    // it was 6 m: three rows of 2 m in 7 m of sand
    let mudline = rep.mudline_m.unwrap();
    assert!((mudline - 7.0).abs() <= 1e-12, "mudline {mudline} m, the scene says 7 m");
    // the simulation measures penetration from the same mudline (it took the top row + Δd/2: 7.125 m)
    let sim_mudline = mudline::Simulation::new(scene.clone()).unwrap().mudline_m().unwrap();
    assert!((sim_mudline - 7.0).abs() <= 1e-12, "the simulation's mudline {sim_mudline} m");
    let so = p.soil.as_ref().unwrap();
    let dz = rep.soil_regions[0].spacing_z_m;
    assert!((max(&so.z) + 0.5 * dz[1] - 7.0).abs() <= 1e-12 && (min(&so.z) - 0.5 * dz[0]).abs() <= 1e-12, "rows {:?} at {dz:?}", so.z);
    assert!((rep.water_regions[0].built_top_m - 10.0).abs() <= 1e-12, "water top {} m, the scene says 10 m", rep.water_regions[0].built_top_m);
    // ring masses 2π x Δx Δz sum to the cylinder's volume (midpoint rule, exact for x)
    let ss = scene.soil.as_ref().unwrap();
    let mass: f64 = so.mass.iter().sum();
    let expected = (1.0 - ss.porosity) * ss.grain_density_kg_m3 * std::f64::consts::PI * 12.0 * 12.0 * 7.0;
    assert!((mass / expected - 1.0).abs() <= 1e-12, "soil mass {mass:.6e} kg, the region holds {expected:.6e} kg");
    // geostatic from the scene's surface: σ'zz = −γ' (7 m − z) at the bottom row
    // (γ' with ρ̃f0; the compressed pore water is ~1 % denser there)
    let (k, z0) = so.z.iter().cloned().enumerate().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let gamma = scene.simulation.gravity_m_s2 * (1.0 - ss.porosity) * (ss.grain_density_kg_m3 - 1000.0);
    let geostatic = -gamma * (7.0 - z0);
    assert!((so.szz[k] / geostatic - 1.0).abs() <= 0.02, "σ'zz {} Pa at z = {z0} m, geostatic {geostatic} Pa", so.szz[k]);
}

/// Every site of a scene whose regions divide evenly lies on the plain
/// lattice x_min + (i + ½)Δd, bit for bit, with the plain lattice's mass.
#[test]
fn evenly_dividing_scenes_keep_the_plain_lattice() {
    let cases = [
        ("spudcan_sand.toml", vec![0.25, 0.5, 1.0]),
        ("spudcan_clay.toml", vec![0.25]),
        ("hydrostatic.toml", vec![0.05, 0.1, 0.2]),
        ("consolidation.toml", vec![0.25, 0.5, 1.0]),
        ("dam_break.toml", vec![0.01, 0.02, 0.04]),
    ];
    for (file, spacings) in cases {
        for dd in spacings {
            let mut scene = common::scene(file);
            scene.simulation.spacing_m = dd;
            let p = build(&scene);
            let (lx, lz) = (&p.report.lattice[0], &p.report.lattice[1]);
            assert!(lx.iter().chain(lz).all(|piece| piece.on_lattice()), "{file} at {dd} m: {lx:?} {lz:?}");
            let d = &scene.domain;
            let on = |v: f64, lo: f64| {
                let i = ((v - lo) / dd - 0.5).round();
                v == lo + (i + 0.5) * dd
            };
            let axi = scene.simulation.geometry == mudline::scene::Geometry::Axisymmetric;
            let ring = |x: f64| if axi { 2.0 * std::f64::consts::PI * x } else { 1.0 };
            if let Some(so) = &p.soil {
                let ss = scene.soil.as_ref().unwrap();
                for k in 0..so.x.len() {
                    assert!(on(so.x[k], d.x_min_m) && on(so.z[k], d.z_min_m), "{file} at {dd} m: soil site ({}, {})", so.x[k], so.z[k]);
                    assert_eq!(so.mass[k], (1.0 - ss.porosity) * ss.grain_density_kg_m3 * dd * dd * ring(so.x[k]));
                }
            }
            if let Some(w) = &p.water {
                let rho0 = scene.water.as_ref().unwrap().density_kg_m3;
                for k in 0..w.x.len() {
                    assert!(on(w.x[k], d.x_min_m) && on(w.z[k], d.z_min_m), "{file} at {dd} m: water site ({}, {})", w.x[k], w.z[k]);
                    assert_eq!(w.mass[k], rho0 * (dd * dd) * ring(w.x[k]));
                }
            }
        }
    }
}

/// The FMU's memory check bounds what the fitted builder fills.
#[test]
fn the_memory_bound_covers_the_fitted_lattice() {
    let mut cases = vec![column_2_05()];
    for (file, dd) in [("spudcan_sand.toml", 2.0), ("spudcan_sand.toml", 0.3), ("spudcan_clay.toml", 0.5), ("utube.toml", 0.04), ("utube.toml", 0.2)] {
        let mut s = common::scene(file);
        s.simulation.spacing_m = dd;
        cases.push(s);
    }
    for s in cases {
        let p = build(&s);
        let n = p.water.as_ref().map_or(0, |w| w.x.len()) + p.soil.as_ref().map_or(0, |s| s.x.len());
        let bound = mudline::fmi::memory::particle_bound(&s);
        assert!(bound >= n as f64, "Δd {} m: {n} particles built, bound {bound}", s.simulation.spacing_m);
    }
}

fn sand_with_tip_at(tip_z: f64) -> Scene {
    let mut s = common::scene("spudcan_sand.toml");
    s.simulation.spacing_m = 0.5;
    match &mut s.bodies[0].shape {
        mudline::scene::ShapeSection::Spudcan { tip_z_m, .. } => *tip_z_m = tip_z,
        _ => panic!("not a spudcan"),
    }
    s
}

#[test]
fn a_body_placed_in_the_soil_is_refused_naming_it_and_the_overlap() {
    // before: built silently without the soil the spudcan covers
    let e = build_particles(&sand_with_tip_at(6.0)).err().expect("a spudcan 1 m into the soil was accepted");
    assert_eq!(e.key, "bodies[0]", "{e}");
    assert!(e.message.contains("`spudcan` covers"), "{e}");
    assert!(e.message.contains("soil particle sites at t = 0"), "{e}");
    assert!(e.message.contains("inside it"), "{e}");
    assert!(e.message.contains("bodies[0].embedded = true"), "{e}");
    // the same through Simulation::new
    let e = mudline::Simulation::new(sand_with_tip_at(6.0)).err().expect("accepted");
    assert_eq!(e.key, "bodies[0]", "{e}");
    // on the mudline (the shipped scene): built, nothing removed; the coupled
    // sand's water sites inside the spudcan are left out, as water around a body
    let p = build(&sand_with_tip_at(7.0));
    assert_eq!(p.report.bodies[0].soil_removed, 0);
    let mut coupled = sand_with_tip_at(7.0);
    coupled.set_drainage(mudline::scene::Drainage::Coupled).unwrap();
    let p = build(&coupled);
    assert_eq!(p.report.bodies[0].soil_removed, 0);
    assert!(p.report.bodies[0].water_removed > 0, "the spudcan stands in water");
}

#[test]
fn an_embedded_body_states_the_particles_it_removed() {
    let mut s = sand_with_tip_at(6.0);
    s.bodies[0].embedded = true;
    let p = build(&s);
    let mut free = s.clone();
    free.bodies.clear();
    let all = build(&free).soil.unwrap().x.len();
    let b = &p.report.bodies[0];
    let kept = p.soil.as_ref().unwrap().x.len();
    assert!(b.soil_removed > 0 && kept + b.soil_removed == all, "removed {}, kept {kept}, without the body {all}", b.soil_removed);
    // the tip is 1 m into the sand: the deepest removed site lies well inside it
    assert!(b.deepest_soil_m < -0.3, "deepest removed site {} m from the surface", b.deepest_soil_m);
    assert!(p.report.to_string().contains(&format!("embedded: {} soil particles removed", b.soil_removed)), "{}", p.report);
}

/// The consolidation plate rests on the soil at z = 10 m; at Δd 0.35 m the
/// column's 10 m are 29 rows of 0.345 m, the top row 0.172 m under the plate,
/// inside the default contact distance Δd/2 = 0.175 m: the row stays.
#[test]
fn a_body_resting_on_a_fitted_edge_keeps_the_row_under_it() {
    let mut s = common::scene("consolidation.toml");
    s.simulation.spacing_m = 0.35;
    let p = build(&s);
    let r = &p.report.soil_regions[0];
    assert_eq!(p.report.bodies[0].soil_removed, 0);
    let rows = (10.0_f64 / 0.35).round() as usize;
    let cols = (20.0_f64 / 0.35).round() as usize;
    assert_eq!(r.particles, rows * cols, "{r:?}");
    assert!((r.built_top_m - 10.0).abs() <= 1e-12, "{r:?}");
}

fn features(r: &BuildReport) -> Vec<(&str, f64)> {
    r.thin_features.iter().map(|t| (t.feature.as_str(), t.size_m)).collect()
}

#[test]
fn features_thinner_than_the_spacing_are_reported() {
    let mut s = common::scene("spudcan_sand.toml");
    s.simulation.spacing_m = 1.0;
    let r = build(&s).report;
    let f = features(&r);
    eprintln!("{:#?}", r.warnings());
    assert!(f.iter().any(|(w, v)| w.contains("underside cone") && *v == 0.54), "{f:?}");
    assert!(f.iter().any(|(w, v)| w.contains("rim") && *v == 0.15), "{f:?}");
    assert!(r.warnings().iter().any(|w| w.contains("body `spudcan`: underside cone height") && w.contains("0.54 m") && w.contains("Δd = 1 m")), "{:?}", r.warnings());
    // at the scene's 0.25 m only the 0.15 m rim is under one spacing
    s.simulation.spacing_m = 0.25;
    let f = features(&build(&s).report).into_iter().map(|(w, _)| w.to_string()).collect::<Vec<_>>();
    assert_eq!(f.len(), 1, "{f:?}");
    assert!(f[0].contains("rim"), "{f:?}");
    // a polygon: the consolidation plate is 0.5 m thick
    let mut c = common::scene("consolidation.toml");
    c.simulation.spacing_m = 1.0;
    let f = features(&build(&c).report).into_iter().map(|(w, v)| (w.to_string(), v)).collect::<Vec<_>>();
    assert!(f.iter().any(|(w, v)| w.contains("thickness") && (*v - 0.5).abs() < 1e-12), "{f:?}");
    c.simulation.spacing_m = 0.5;
    assert!(build(&c).report.thin_features.is_empty());
}

#[test]
fn a_layer_under_one_and_a_half_spacings_is_reported() {
    let mut s = common::scene("hydrostatic.toml");
    // 0.15 m of free water over the soil at Δd 0.4 m: one row of 0.15 m
    s.simulation.spacing_m = 0.4;
    s.water.as_mut().unwrap().regions[0].z_m = Some([0.0, 2.15]);
    let r = build(&s).report;
    let w = r.warnings();
    assert!(w.iter().any(|w| w.starts_with("water.regions[0]: spacing along z")), "{w:?}");
}
