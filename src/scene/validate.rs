//! Range checks of a parsed scene; every error names the key and the allowed range.

use super::*;

type R = Result<(), SceneError>;

fn finite(key: &str, v: f64) -> R {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SceneError::new(key, format!("= {v}: must be a finite number")))
    }
}

fn positive(key: &str, v: f64) -> R {
    finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(SceneError::new(key, format!("= {v}: must be > 0")))
    }
}

fn non_negative(key: &str, v: f64) -> R {
    finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(SceneError::new(key, format!("= {v}: must be ≥ 0")))
    }
}

/// lo ≤ v ≤ hi (inclusive flags say which ends are allowed).
fn range(key: &str, v: f64, lo: f64, lo_incl: bool, hi: f64, hi_incl: bool) -> R {
    finite(key, v)?;
    let ok_lo = if lo_incl { v >= lo } else { v > lo };
    let ok_hi = if hi_incl { v <= hi } else { v < hi };
    if ok_lo && ok_hi {
        Ok(())
    } else {
        let l = if lo_incl { '[' } else { '(' };
        let h = if hi_incl { ']' } else { ')' };
        Err(SceneError::new(key, format!("= {v}: must be in {l}{lo}, {hi}{h}")))
    }
}

fn table_times(key: &str, times: impl Iterator<Item = f64>) -> R {
    let mut prev = f64::NEG_INFINITY;
    let mut n = 0;
    for (i, t) in times.enumerate() {
        finite(&format!("{key}[{i}][0]"), t)?;
        if t < prev {
            return Err(SceneError::new(format!("{key}[{i}][0]"), format!("= {t}: times must not decrease")));
        }
        prev = t;
        n += 1;
    }
    if n == 0 {
        return Err(SceneError::new(key, "must have at least one row"));
    }
    Ok(())
}

impl Region {
    pub(crate) fn validate(&self, key: &str, d: &DomainSection) -> R {
        match (&self.x_m, &self.z_m, &self.polygon_m) {
            (Some(x), Some(z), None) => {
                for (k, r) in [("x_m", x), ("z_m", z)] {
                    finite(&format!("{key}.{k}[0]"), r[0])?;
                    finite(&format!("{key}.{k}[1]"), r[1])?;
                    if r[1] <= r[0] {
                        return Err(SceneError::new(format!("{key}.{k}"), format!("= {r:?}: needs min < max")));
                    }
                }
                if x[0] < d.x_min_m || x[1] > d.x_max_m || z[0] < d.z_min_m || z[1] > d.z_max_m {
                    return Err(SceneError::new(
                        key,
                        format!(
                            "rectangle x {x:?}, z {z:?} must lie inside the domain x [{}, {}], z [{}, {}]",
                            d.x_min_m, d.x_max_m, d.z_min_m, d.z_max_m
                        ),
                    ));
                }
            }
            (None, None, Some(p)) => {
                if p.len() < 3 {
                    return Err(SceneError::new(format!("{key}.polygon_m"), "needs at least 3 vertices"));
                }
                for (i, v) in p.iter().enumerate() {
                    range(&format!("{key}.polygon_m[{i}][0]"), v[0], d.x_min_m, true, d.x_max_m, true)?;
                    range(&format!("{key}.polygon_m[{i}][1]"), v[1], d.z_min_m, true, d.z_max_m, true)?;
                }
                if crate::structures::polygon_area(p).abs() <= 0.0 {
                    return Err(SceneError::new(format!("{key}.polygon_m"), "has zero area"));
                }
            }
            _ => {
                return Err(SceneError::new(
                    key,
                    "give either a rectangle (`x_m` and `z_m`) or a polygon (`polygon_m`), not both",
                ))
            }
        }
        if let Some(LevelSpec::Table(t)) = &self.hydrostatic_level_m {
            table_times(&format!("{key}.hydrostatic_level_m"), t.iter().map(|r| r[0]))?;
        }
        Ok(())
    }
}

/// Lattice sites a domain may hold at its spacing (a guard against a typo in
/// spacing_m, far above what fits in memory).
const MAX_LATTICE_SITES: f64 = 2.0e8;

impl Scene {
    /// The spacings Δd the domain allows, [least, greatest] [m]: at most
    /// [`MAX_LATTICE_SITES`] lattice sites, and at least 4h wide and high
    /// (h = smoothing_ratio × Δd).
    pub fn spacing_limits_m(&self) -> (f64, f64) {
        let d = &self.domain;
        let (w, h) = (d.x_max_m - d.x_min_m, d.z_max_m - d.z_min_m);
        ((w * h / MAX_LATTICE_SITES).sqrt(), w.min(h) / (4.0 * self.simulation.smoothing_ratio))
    }

    pub fn validate(&self) -> R {
        let s = &self.simulation;
        positive("simulation.spacing_m", s.spacing_m)?;
        range("simulation.smoothing_ratio", s.smoothing_ratio, 1.0, true, 2.0, true)?;
        positive("simulation.end_time_s", s.end_time_s)?;
        range("simulation.cfl", s.cfl, 0.0, false, 1.0, true)?;
        non_negative("simulation.gravity_m_s2", s.gravity_m_s2)?;
        if let Some(t) = s.threads {
            if t == 0 || t > 1024 {
                return Err(SceneError::new("simulation.threads", format!("= {t}: must be in [1, 1024]")));
            }
        }

        let d = &self.domain;
        for (k, v) in [("x_min_m", d.x_min_m), ("x_max_m", d.x_max_m), ("z_min_m", d.z_min_m), ("z_max_m", d.z_max_m)]
        {
            finite(&format!("domain.{k}"), v)?;
        }
        if d.x_max_m <= d.x_min_m || d.z_max_m <= d.z_min_m {
            return Err(SceneError::new("domain", "needs x_min_m < x_max_m and z_min_m < z_max_m"));
        }
        let (dd_min, dd_max) = self.spacing_limits_m();
        if s.spacing_m > dd_max {
            return Err(SceneError::new(
                "domain",
                format!("must be at least 4h = {} m wide and high for spacing_m = {}", 4.0 * self.smoothing_length_m(), s.spacing_m),
            ));
        }
        if s.spacing_m < dd_min {
            let cells = ((d.x_max_m - d.x_min_m) / s.spacing_m) * ((d.z_max_m - d.z_min_m) / s.spacing_m);
            return Err(SceneError::new(
                "simulation.spacing_m",
                format!("= {}: gives {cells:.3e} lattice sites in the domain; at most {MAX_LATTICE_SITES:e}", s.spacing_m),
            ));
        }
        for (k, w) in [("right", d.right), ("bottom", d.bottom), ("top", d.top)] {
            if w == WallKind::Axis {
                return Err(SceneError::new(format!("domain.{k}"), "`axis` is allowed only for domain.left"));
            }
        }
        match s.geometry {
            Geometry::Axisymmetric => {
                if d.left != WallKind::Axis {
                    return Err(SceneError::new("domain.left", "must be `axis` in an axisymmetric scene"));
                }
                if d.x_min_m != 0.0 {
                    return Err(SceneError::new("domain.x_min_m", "must be 0 (the axis) in an axisymmetric scene"));
                }
            }
            Geometry::PlaneStrain => {
                if d.left == WallKind::Axis {
                    return Err(SceneError::new("domain.left", "`axis` needs simulation.geometry = \"axisymmetric\""));
                }
            }
        }

        if self.water.is_none() && self.soil.is_none() {
            return Err(SceneError::new("scene", "declares no phase: give [water], [soil] or both"));
        }
        if let Some(w) = &self.water {
            positive("water.density_kg_m3", w.density_kg_m3)?;
            positive("water.sound_speed_m_s", w.sound_speed_m_s)?;
            non_negative("water.viscosity_pa_s", w.viscosity_pa_s)?;
            non_negative("water.vapour_pressure_pa", w.vapour_pressure_pa)?;
            if !(w.atmospheric_pressure_pa.is_finite() && w.atmospheric_pressure_pa > w.vapour_pressure_pa) {
                return Err(SceneError::new(
                    "water.atmospheric_pressure_pa",
                    format!("= {}: must be a finite number above water.vapour_pressure_pa ({} Pa)", w.atmospheric_pressure_pa, w.vapour_pressure_pa),
                ));
            }
            range("water.delta_sph", w.delta_sph, 0.0, true, 1.0, true)?;
            range("water.packing_relaxation", w.packing_relaxation, 0.0, true, 0.5, true)?;
            if let Some(dw) = w.free_water_spacing_ratio {
                range("water.free_water_spacing_ratio", dw, 0.25, true, 1.0, true)?;
                if dw != 1.0 && w.packing_relaxation > 0.0 {
                    return Err(SceneError::new(
                        "water.packing_relaxation",
                        "must be 0 when water.free_water_spacing_ratio is not 1: its target is the kernel coverage of one lattice",
                    ));
                }
            }
            non_negative("water.artificial_viscosity", w.artificial_viscosity)?;
            non_negative("water.artificial_viscosity_beta", w.artificial_viscosity_beta)?;
            range("water.artificial_pressure", w.artificial_pressure, 0.0, true, 1.0, true)?;
            finite("water.reference_level_m", w.reference_level_m)?;
            // drained and undrained soil need no water particles: the water section
            // may give only the still water's level and properties
            let single = self.soil.as_ref().is_some_and(|so| so.drainage.single_phase());
            if w.regions.is_empty() && !single {
                return Err(SceneError::new("water.regions", "must have at least one region"));
            }
            if single && !w.regions.is_empty() {
                // (free water particles against soil that carries its still pore water
                // as buoyancy: their interface needs the momentum-conserving total-stress
                // form; a one-sided wall coupling rang up, 4 → 55 mm/s rms in 1 s)
                return Err(SceneError::new(
                    "water.regions",
                    "must be empty (`regions = []`) with soil.drainage = \"drained\" or \"undrained\": the still water \
                     then stands around the soil and the bodies to water.reference_level_m; free water particles need \
                     soil.drainage = \"coupled\"",
                ));
            }
            for (i, r) in w.regions.iter().enumerate() {
                r.validate(&format!("water.regions[{i}]"), d)?;
            }
        }
        if let Some(so) = &self.soil {
            positive("soil.grain_density_kg_m3", so.grain_density_kg_m3)?;
            range("soil.porosity", so.porosity, 0.0, false, 1.0, false)?;
            positive("soil.youngs_modulus_pa", so.youngs_modulus_pa)?;
            non_negative("soil.youngs_modulus_gradient_pa_m", so.youngs_modulus_gradient_pa_m)?;
            range("soil.poisson_ratio", so.poisson_ratio, -1.0, false, 0.5, false)?;
            range("soil.friction_angle_deg", so.friction_angle_deg, 0.0, true, 90.0, false)?;
            range("soil.dilatancy_angle_deg", so.dilatancy_angle_deg, 0.0, true, so.friction_angle_deg.max(0.0), true)
                .map_err(|e| SceneError::new(e.key, format!("{} (0 ≤ ψ ≤ φ)", e.message)))?;
            non_negative("soil.cohesion_pa", so.cohesion_pa)?;
            non_negative("soil.cohesion_gradient_pa_m", so.cohesion_gradient_pa_m)?;
            range("soil.permeability_m_s", so.permeability_m_s, 0.0, false, 1.0, true)?;
            if let Some(k0) = so.k0 {
                range("soil.k0", k0, 0.0, true, 3.0, true)?;
            }
            range("soil.drag_iterations", so.drag_iterations as f64, 0.0, true, 1000.0, true)?;
            if so.drag_iterations > 0 && so.drag_velocity != super::DragVelocity::Particle {
                return Err(SceneError::new(
                    "soil.drag_iterations",
                    "must be 0 unless soil.drag_velocity = \"particle\": the refinement solves the pair system of raw particle velocities",
                ));
            }
            range("soil.drag_substeps", so.drag_substeps as f64, 1.0, true, 64.0, true)?;
            range("soil.drag_tolerance", so.drag_tolerance, 0.0, false, 1.0, true)?;
            if let Some(kf) = so.pore_fluid_bulk_modulus_pa {
                positive("soil.pore_fluid_bulk_modulus_pa", kf)?;
                if so.drainage != Drainage::Undrained {
                    return Err(SceneError::new(
                        "soil.pore_fluid_bulk_modulus_pa",
                        "is read only with soil.drainage = \"undrained\"",
                    ));
                }
            }
            if so.drainage == Drainage::Undrained && so.pore_fluid_bulk_modulus_pa.is_none() && self.water.is_none() {
                return Err(SceneError::new(
                    "soil.drainage",
                    "= \"undrained\" needs the pore fluid's stiffness: give soil.pore_fluid_bulk_modulus_pa or a [water] section",
                ));
            }
            if let (true, Some(w)) = (so.drainage.single_phase(), &self.water) {
                // the two single-phase models take the soil as saturated: below the still water
                for (i, r) in so.regions.iter().enumerate() {
                    if r.top() > w.reference_level_m + 1e-9 * s.spacing_m {
                        return Err(SceneError::new(
                            format!("soil.regions[{i}]"),
                            format!(
                                "reaches z = {} m, above water.reference_level_m = {} m: soil.drainage = \"{}\" takes the soil as saturated (below the still-water level)",
                                r.top(),
                                w.reference_level_m,
                                if so.drainage == Drainage::Drained { "drained" } else { "undrained" }
                            ),
                        ));
                    }
                }
            }
            range("soil.local_damping", so.local_damping, 0.0, true, 1.0, false)?;
            range("soil.undrained_diffusion", so.undrained_diffusion, 0.0, true, 0.1, true)?;
            non_negative("soil.artificial_viscosity", so.artificial_viscosity)?;
            non_negative("soil.artificial_viscosity_beta", so.artificial_viscosity_beta)?;
            if so.regions.is_empty() {
                return Err(SceneError::new("soil.regions", "must have at least one region"));
            }
            for (i, r) in so.regions.iter().enumerate() {
                r.validate(&format!("soil.regions[{i}]"), d)?;
                if r.hydrostatic_level_m.is_some() {
                    return Err(SceneError::new(
                        format!("soil.regions[{i}].hydrostatic_level_m"),
                        "belongs to water regions only",
                    ));
                }
            }
        }

        for (bi, b) in self.bodies.iter().enumerate() {
            let key = format!("bodies[{bi}]");
            if b.name.is_empty() {
                return Err(SceneError::new(format!("{key}.name"), "must not be empty"));
            }
            if self.bodies[..bi].iter().any(|o| o.name == b.name) {
                return Err(SceneError::new(format!("{key}.name"), format!("`{}` is used twice", b.name)));
            }
            match &b.shape {
                ShapeSection::Polygon { points_m } => {
                    if points_m.len() < 3 {
                        return Err(SceneError::new(format!("{key}.shape.points_m"), "needs at least 3 vertices"));
                    }
                    for (i, p) in points_m.iter().enumerate() {
                        finite(&format!("{key}.shape.points_m[{i}][0]"), p[0])?;
                        finite(&format!("{key}.shape.points_m[{i}][1]"), p[1])?;
                    }
                    if crate::structures::polygon_area(points_m) == 0.0 {
                        return Err(SceneError::new(format!("{key}.shape.points_m"), "has zero area"));
                    }
                }
                ShapeSection::Spudcan {
                    diameter_m,
                    underside_height_m,
                    widest_height_m,
                    upper_height_m,
                    leg_radius_m,
                    leg_length_m,
                    tip_z_m,
                } => {
                    if s.geometry != Geometry::Axisymmetric {
                        return Err(SceneError::new(
                            format!("{key}.shape"),
                            "a spudcan needs simulation.geometry = \"axisymmetric\"",
                        ));
                    }
                    positive(&format!("{key}.shape.diameter_m"), *diameter_m)?;
                    non_negative(&format!("{key}.shape.underside_height_m"), *underside_height_m)?;
                    non_negative(&format!("{key}.shape.widest_height_m"), *widest_height_m)?;
                    non_negative(&format!("{key}.shape.upper_height_m"), *upper_height_m)?;
                    range(&format!("{key}.shape.leg_radius_m"), *leg_radius_m, 0.0, false, 0.5 * diameter_m, true)?;
                    non_negative(&format!("{key}.shape.leg_length_m"), *leg_length_m)?;
                    finite(&format!("{key}.shape.tip_z_m"), *tip_z_m)?;
                    if underside_height_m + widest_height_m + upper_height_m <= 0.0 {
                        return Err(SceneError::new(format!("{key}.shape"), "has zero height"));
                    }
                    if 0.5 * diameter_m > d.x_max_m {
                        return Err(SceneError::new(
                            format!("{key}.shape.diameter_m"),
                            format!("= {diameter_m}: D/2 must not exceed domain.x_max_m = {}", d.x_max_m),
                        ));
                    }
                }
            }
            match &b.motion {
                MotionSection::Fixed {} => {}
                MotionSection::Velocity { table } => {
                    table_times(&format!("{key}.motion.table"), table.iter().map(|r| r[0]))?;
                    for (i, r) in table.iter().enumerate() {
                        finite(&format!("{key}.motion.table[{i}][1]"), r[1])?;
                        finite(&format!("{key}.motion.table[{i}][2]"), r[2])?;
                    }
                }
                MotionSection::Load { table, method, gain, mass_kg, damping_n_s_m, max_speed_m_s } => {
                    table_times(&format!("{key}.motion.table"), table.iter().map(|r| r[0]))?;
                    for (i, r) in table.iter().enumerate() {
                        finite(&format!("{key}.motion.table[{i}][1]"), r[1])?;
                    }
                    range(&format!("{key}.motion.gain"), *gain, 0.0, false, 2.0, false)?;
                    if *method == LoadMethod::Newton {
                        positive(&format!("{key}.motion.mass_kg"), *mass_kg)?;
                    } else {
                        non_negative(&format!("{key}.motion.mass_kg"), *mass_kg)?;
                    }
                    non_negative(&format!("{key}.motion.damping_n_s_m"), *damping_n_s_m)?;
                    positive(&format!("{key}.motion.max_speed_m_s"), *max_speed_m_s)?;
                }
            }
            non_negative(&format!("{key}.soil_friction"), b.soil_friction)?;
            non_negative(&format!("{key}.water_friction"), b.water_friction)?;
            if let Some(d0) = b.contact_distance_m {
                range(&format!("{key}.contact_distance_m"), d0, 0.0, false, 2.0 * s.spacing_m, true)?;
            }
            range(&format!("{key}.contact_damping"), b.contact_damping, 0.0, true, 1.0, false)?;
            if b.water_wall_particles {
                let why = if !b.ghost_walls {
                    Some("needs ghost_walls = true")
                } else if !matches!(b.motion, MotionSection::Fixed {}) {
                    Some("needs a fixed body (motion kind = \"fixed\")")
                } else if s.geometry == Geometry::Axisymmetric {
                    Some("is for plane strain only")
                } else if !b.contacts_water {
                    Some("needs contacts_water = true")
                } else {
                    None
                };
                if let Some(why) = why {
                    return Err(SceneError::new(format!("{key}.water_wall_particles"), why));
                }
            }
            if b.ghost_walls && !matches!(b.shape, ShapeSection::Spudcan { .. }) {
                if let ShapeSection::Polygon { points_m } = &b.shape {
                    let p = crate::structures::Polygon::new(points_m, false);
                    let v = &p.vertices;
                    let n = v.len();
                    let convex = (0..n).all(|i| {
                        let (a, c, q) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
                        (c[0] - a[0]) * (q[1] - c[1]) - (c[1] - a[1]) * (q[0] - c[0]) >= 0.0
                    });
                    if !convex {
                        return Err(SceneError::new(format!("{key}.ghost_walls"), "needs a convex polygon"));
                    }
                }
            }
        }

        for (pi, p) in self.probes.iter().enumerate() {
            let key = format!("probes[{pi}]");
            if p.name.is_empty() || p.name.contains(',') || p.name.contains('"') {
                return Err(SceneError::new(format!("{key}.name"), "must be non-empty without `,` or `\"`"));
            }
            if self.probes[..pi].iter().any(|o| o.name == p.name) {
                return Err(SceneError::new(format!("{key}.name"), format!("`{}` is used twice", p.name)));
            }
            let need = |phase: &str, present: bool| -> R {
                if present {
                    Ok(())
                } else {
                    Err(SceneError::new(key.clone(), format!("reads {phase}, which the scene does not declare")))
                }
            };
            let inside = |x: f64, z: f64| -> R {
                range(&format!("{key}.x_m"), x, d.x_min_m, true, d.x_max_m, true)?;
                range(&format!("{key}.z_m"), z, d.z_min_m, true, d.z_max_m, true)
            };
            let body = |name: &str| -> R {
                if self.body_index(name).is_some() {
                    Ok(())
                } else {
                    Err(SceneError::new(format!("{key}.body"), format!("`{name}` is not a body of this scene")))
                }
            };
            match &p.kind {
                ProbeKind::PorePressure { x_m, z_m } | ProbeKind::ExcessPorePressure { x_m, z_m } => {
                    need("water", self.water.is_some())?;
                    inside(*x_m, *z_m)?;
                }
                ProbeKind::EffectiveStress { x_m, z_m, .. } => {
                    need("soil", self.soil.is_some())?;
                    inside(*x_m, *z_m)?;
                }
                ProbeKind::Velocity { x_m, z_m, phase, .. } => {
                    match phase {
                        Phase::Soil => need("soil", self.soil.is_some())?,
                        Phase::Water => need("water", self.water.is_some())?,
                    }
                    inside(*x_m, *z_m)?;
                }
                ProbeKind::FreeSurfaceLevel { x_m } => {
                    need("water", self.water.is_some())?;
                    range(&format!("{key}.x_m"), *x_m, d.x_min_m, true, d.x_max_m, true)?;
                }
                ProbeKind::LevelDifference { x_left_m, x_right_m } => {
                    need("water", self.water.is_some())?;
                    range(&format!("{key}.x_left_m"), *x_left_m, d.x_min_m, true, d.x_max_m, true)?;
                    range(&format!("{key}.x_right_m"), *x_right_m, d.x_min_m, true, d.x_max_m, true)?;
                }
                ProbeKind::FrontPosition { below_z_m } => {
                    need("water", self.water.is_some())?;
                    if let Some(z) = below_z_m {
                        finite(&format!("{key}.below_z_m"), *z)?;
                    }
                }
                ProbeKind::BodyForce { body: b, .. }
                | ProbeKind::BodyStress { body: b }
                | ProbeKind::BodyDisplacement { body: b } => body(b)?,
                ProbeKind::Spudcan { body: b, .. } => {
                    body(b)?;
                    let bi = self.body_index(b).unwrap_or(0);
                    if !matches!(self.bodies[bi].shape, ShapeSection::Spudcan { .. }) {
                        return Err(SceneError::new(format!("{key}.body"), format!("`{b}` is not a spudcan")));
                    }
                }
                ProbeKind::MaxExcessPorePressure {} => need("water", self.water.is_some())?,
            }
        }

        positive("output.series_interval_s", self.output.series_interval_s)?;
        non_negative("output.snapshot_interval_s", self.output.snapshot_interval_s)?;
        Ok(())
    }
}
