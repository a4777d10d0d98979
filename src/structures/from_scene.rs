//! The rigid bodies a scene declares, as the step moves them.

use super::body::SpudcanDims;
use super::{spudcan_profile, Body, Motion, Polygon};
use crate::scene::{BodySection, Geometry, MotionSection, Scene, ShapeSection};

/// The polygon of a body's shape section.
pub fn body_polygon(shape: &ShapeSection, axisymmetric: bool) -> Polygon {
    let points = match shape {
        ShapeSection::Polygon { points_m } => points_m.clone(),
        ShapeSection::Spudcan { diameter_m, underside_height_m, widest_height_m, upper_height_m, leg_radius_m, leg_length_m, tip_z_m } => {
            spudcan_profile(*diameter_m, *underside_height_m, *widest_height_m, *upper_height_m, *leg_radius_m, *leg_length_m, *tip_z_m)
        }
    };
    Polygon::new(&points, axisymmetric)
}

/// The rigid bodies of a scene, at rest at their initial positions.
pub fn bodies_of(scene: &Scene) -> Vec<Body> {
    let axi = scene.simulation.geometry == Geometry::Axisymmetric;
    scene.bodies.iter().map(|b| body(b, axi)).collect()
}

fn body(b: &BodySection, axi: bool) -> Body {
    let shape = body_polygon(&b.shape, axi);
    let spudcan = match &b.shape {
        ShapeSection::Polygon { .. } => None,
        ShapeSection::Spudcan { diameter_m, underside_height_m, tip_z_m, .. } => {
            Some(SpudcanDims { diameter_m: *diameter_m, tip_z0_m: *tip_z_m, underside_height_m: *underside_height_m })
        }
    };
    let width = shape.bbox[2] - shape.bbox[0];
    let projected = if axi { std::f64::consts::PI * shape.bbox[2] * shape.bbox[2] } else { width };
    let motion = match &b.motion {
        MotionSection::Fixed {} => Motion::Fixed,
        MotionSection::Velocity { table } => Motion::Velocity { table: table.clone() },
        MotionSection::Load { table, method, gain, mass_kg, damping_n_s_m, max_speed_m_s } => Motion::Load {
            table: table.clone(),
            method: *method,
            gain: *gain,
            mass_kg: *mass_kg,
            damping_n_s_m: *damping_n_s_m,
            max_speed_m_s: *max_speed_m_s,
        },
    };
    Body {
        name: b.name.clone(),
        shape,
        offset_m: [0.0, 0.0],
        velocity_m_s: [0.0, 0.0],
        motion,
        soil_friction: b.soil_friction,
        water_friction: b.water_friction,
        contacts_soil: b.contacts_soil,
        contacts_water: b.contacts_water,
        // 0 means Δd/2
        contact_distance_m: b.contact_distance_m.unwrap_or(0.0),
        ghost_walls: b.ghost_walls,
        contact_damping: b.contact_damping,
        stick: b.stick,
        normal: b.normal,
        projected_area_m2: projected,
        spudcan,
        force_soil_n: [0.0, 0.0],
        force_water_n: [0.0, 0.0],
        contact_mass_kg: 0.0,
        near_mass_kg: 0.0,
        added_mass_kg: 0.0,
        contact_count: 0,
        impulse_ns: [0.0, 0.0],
        impulse_time_s: 0.0,
    }
}
