//! The FMU state as bytes (`fmi2SerializeFMUstate`), and the checks a
//! simulation state passes before an instance takes it (`fmi2SetFMUstate`).
//!
//! Byte form, little endian:
//!
//! ```text
//! offset        size  content
//! 0             8     STATE_MAGIC
//! 8             4     STATE_FORMAT (u32)
//! 12            4     GUID length g (u32)
//! 16            g     GUID (UTF-8)
//! 16 + g        8     payload length p (u64)
//! 24 + g        p     payload: the state in postcard's format
//! 24 + g + p    4     CRC-32 (IEEE) of all the bytes before it
//! ```
//!
//! The checksum catches bytes damaged in storage or transit. It cannot catch
//! a well-formed state that does not fit the instance (another run's state,
//! another scene's, or bytes edited and sealed again), so a decoded state is
//! also checked against the simulation it is restored into
//! ([`check_sim_state`]): every array as long as its phase, ids a
//! permutation, every index (cells, ghosts, neighbour lists) in range, every
//! number finite and in the range the solver keeps it in, the constant
//! per-particle values and the bodies those of the instance's scene. What
//! passes cannot make the solver index out of range or loop without end.

use crate::neighbours::{Neighbours, GHOST};
use crate::particles::{Soil, Water};
use crate::physics::walls::NONE;
use crate::sim::{NeighbourState, SimState, Simulation};
use crate::structures::{Body, Motion, Polygon};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Serialized FMU states start with this tag.
pub const STATE_MAGIC: &[u8; 8] = b"MUDLFMU\x03";
/// Version of the byte form and of the payload's layout.
pub const STATE_FORMAT: u32 = 4;

/// The byte form of `value` for an FMU with this GUID.
pub fn to_bytes<T: Serialize>(value: &T, guid: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    out.extend_from_slice(STATE_MAGIC);
    out.extend_from_slice(&STATE_FORMAT.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    let at = out.len();
    out.extend_from_slice(&0u64.to_le_bytes());
    let mut out = postcard::to_extend(value, out).map_err(|e| format!("cannot encode the state: {e}"))?;
    let plen = (out.len() - at - 8) as u64;
    out[at..at + 8].copy_from_slice(&plen.to_le_bytes());
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Reads bytes written by [`to_bytes`] for this GUID; the error says what is wrong.
pub fn from_bytes<T: DeserializeOwned>(bytes: &[u8], guid: &str) -> Result<T, String> {
    let take = |at: usize, n: usize| -> Result<&[u8], String> {
        at.checked_add(n)
            .and_then(|end| bytes.get(at..end))
            .ok_or_else(|| format!("the state is truncated ({} bytes)", bytes.len()))
    };
    if take(0, 8)? != STATE_MAGIC {
        return Err("the bytes are not a serialized state of this FMU".into());
    }
    let u32_at = |at: usize| -> Result<u32, String> { Ok(u32::from_le_bytes(take(at, 4)?.try_into().expect("4 bytes"))) };
    let format = u32_at(8)?;
    if format != STATE_FORMAT {
        return Err(format!("state format {format}; this FMU reads format {STATE_FORMAT}"));
    }
    let glen = u32_at(12)? as usize;
    let g = take(16, glen)?;
    if g != guid.as_bytes() {
        return Err(format!("the state was written by an FMU with GUID {}, this one is {guid}", String::from_utf8_lossy(g)));
    }
    let at = 16 + glen;
    let plen = u64::from_le_bytes(take(at, 8)?.try_into().expect("8 bytes"));
    let want = (at as u64 + 8).checked_add(plen).and_then(|n| n.checked_add(4));
    if want != Some(bytes.len() as u64) {
        let shown = want.map(|n| n.to_string()).unwrap_or_else(|| "(overflow)".into());
        return Err(format!("size {} does not match the recorded length {shown}", bytes.len()));
    }
    let body = bytes.len() - 4;
    let stored = u32::from_le_bytes(bytes[body..].try_into().expect("4 bytes"));
    let crc = crc32fast::hash(&bytes[..body]);
    if crc != stored {
        return Err(format!(
            "checksum mismatch (CRC-32 {crc:08x}, recorded {stored:08x}): the bytes were changed after fmi2SerializeFMUstate"
        ));
    }
    let payload = &bytes[at + 8..body];
    match postcard::take_from_bytes::<T>(payload) {
        Ok((v, [])) => Ok(v),
        Ok((_, rest)) => Err(format!("cannot decode the state: {} bytes left over", rest.len())),
        Err(e) => Err(format!("cannot decode the state: {e}")),
    }
}

/// Checks that `st` can be restored into `sim` (built from the same scene and
/// parameters): structure, index ranges, values, and the scene's constants.
/// The error names the first thing that is wrong.
pub fn check_sim_state(st: &SimState, sim: &Simulation) -> Result<(), String> {
    let d = &sim.scene().domain;
    let box_ok = |x: f64, z: f64| x >= d.x_min_m && x <= d.x_max_m && z >= d.z_min_m && z <= d.z_max_m;
    // The step's own check stops a run whose water moves faster than 10 cf; no
    // particle or body of a state it passed moves faster.
    let c0 = sim.water_params().map(|w| w.tait.c0).unwrap_or(0.0);
    let vmax = 10.0 * c0.max(soil_wave_speed(sim));
    let fin = |what: &str, v: &[f64]| -> Result<(), String> {
        match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(format!("{what}[{i}] = {} is not finite", v[i])),
            None => Ok(()),
        }
    };

    // `r` holds every particle of the scene (a run that lost particles through
    // an open edge is not reused, see Instance::set_fmu_state); the state holds
    // those that have not left
    let (nw, ns) = (sim.water().map(Water::len), sim.soil().map(Soil::len));
    for (k, (_, m)) in st.left_domain.iter().enumerate() {
        if !(m.is_finite() && *m >= 0.0) {
            return Err(format!("left_domain[{k}]: mass {m} kg must be finite and ≥ 0"));
        }
    }
    let kept = |n: Option<usize>, gone: u64| n.map(|n| n as u64 + gone);
    if kept(st.water.as_ref().map(Water::len), st.left_domain[0].0) != nw.map(|n| n as u64)
        || kept(st.soil.as_ref().map(Soil::len), st.left_domain[1].0) != ns.map(|n| n as u64)
    {
        return Err(format!(
            "the state has {} water and {} soil particles ({} and {} left the domain); this instance's scene has {} and {}",
            count(st.water.as_ref().map(Water::len)),
            count(st.soil.as_ref().map(Soil::len)),
            st.left_domain[0].0,
            st.left_domain[1].0,
            count(nw),
            count(ns)
        ));
    }
    if st.bodies.len() != sim.bodies().len() {
        return Err(format!("the state has {} bodies; this instance's scene has {}", st.bodies.len(), sim.bodies().len()));
    }
    let nbodies = st.bodies.len() as u32;

    if let (Some(w), Some(rw)) = (&st.water, sim.water()) {
        let Water {
            id,
            x,
            z,
            vx,
            vz,
            rho,
            mass,
            kgc,
            ax,
            az,
            porosity,
            pressure,
            soil_sum,
            coupling_g,
            mixture,
            ghost_force,
            ghost_body,
            drag_total,
        } = w;
        let n = x.len();
        let scalars: [(&str, &Vec<f64>); 13] = [
            ("x", x),
            ("z", z),
            ("vx", vx),
            ("vz", vz),
            ("rho", rho),
            ("mass", mass),
            ("ax", ax),
            ("az", az),
            ("porosity", porosity),
            ("pressure", pressure),
            ("soil_sum", soil_sum),
            ("mixture", mixture),
            ("drag_total", drag_total),
        ];
        for (name, v) in scalars {
            same_len("water", name, v.len(), n)?;
            fin(&format!("water.{name}"), v)?;
        }
        same_len("water", "id", id.len(), n)?;
        same_len("water", "kgc", kgc.len(), n)?;
        same_len("water", "coupling_g", coupling_g.len(), n)?;
        same_len("water", "ghost_force", ghost_force.len(), n)?;
        same_len("water", "ghost_body", ghost_body.len(), n)?;
        fin("water.kgc", kgc.as_flattened())?;
        fin("water.coupling_g", coupling_g.as_flattened())?;
        fin("water.ghost_force", ghost_force.as_flattened())?;
        distinct_ids("water", id, rw.len())?;
        let by_id = index_by_id(&rw.id);
        let rho0 = sim.water_params().map(|p| p.tait.rho0).unwrap_or(1.0);
        for a in 0..n {
            if !box_ok(x[a], z[a]) {
                return Err(format!("water particle {} at ({}, {}) m is outside the domain", id[a], x[a], z[a]));
            }
            if !(vx[a].abs() <= vmax && vz[a].abs() <= vmax) {
                return Err(format!("water particle {} moves at ({}, {}) m/s, faster than {vmax} m/s", id[a], vx[a], vz[a]));
            }
            let ratio = rho[a] / (porosity[a] * rho0);
            if !(porosity[a] > 0.0 && porosity[a] <= 1.0 && ratio > 0.5 && ratio < 1.5) {
                return Err(format!(
                    "water particle {}: porosity {} and density ratio ρ̃/ρ̃0 = {ratio} (allowed (0, 1] and 0.5–1.5)",
                    id[a], porosity[a]
                ));
            }
            if !(mixture[a] >= 0.0 && mixture[a] <= 1.0) {
                return Err(format!("water particle {}: mixture fraction {} outside [0, 1]", id[a], mixture[a]));
            }
            if kgc[a].iter().any(|m| m.abs() > KGC_MAX) {
                return Err(format!("water particle {}: gradient correction {:?} beyond ±{KGC_MAX}", id[a], kgc[a]));
            }
            if ghost_body[a] != NONE && ghost_body[a] >= nbodies {
                return Err(format!("water particle {}: ghost body {} of {nbodies} bodies", id[a], ghost_body[a]));
            }
            let want = rw.mass[by_id[id[a] as usize]];
            if !close(mass[a], want) {
                return Err(format!("water particle {}: mass {} kg, the scene gives {want} kg", id[a], mass[a]));
            }
        }
    }

    if let (Some(s), Some(rs)) = (&st.soil, sim.soil()) {
        let Soil {
            id,
            x,
            z,
            vx,
            vz,
            mass,
            kgc,
            porosity,
            sxx,
            szz,
            sxz,
            shh,
            youngs,
            cohesion,
            plastic_strain,
            excess_pore_pressure,
            ax,
            az,
            dn,
            dsxx,
            dszz,
            dsxz,
            dshh,
            lambda_dot,
            water_sum,
            drag_total,
        } = s;
        let n = x.len();
        // undrained soil carries an excess pore pressure per particle, the others none
        same_len("soil", "excess_pore_pressure", excess_pore_pressure.len(), if rs.excess_pore_pressure.is_empty() { 0 } else { n })?;
        fin("soil.excess_pore_pressure", excess_pore_pressure)?;
        let scalars: [(&str, &Vec<f64>); 23] = [
            ("x", x),
            ("z", z),
            ("vx", vx),
            ("vz", vz),
            ("mass", mass),
            ("porosity", porosity),
            ("sxx", sxx),
            ("szz", szz),
            ("sxz", sxz),
            ("shh", shh),
            ("youngs", youngs),
            ("cohesion", cohesion),
            ("plastic_strain", plastic_strain),
            ("ax", ax),
            ("az", az),
            ("dn", dn),
            ("dsxx", dsxx),
            ("dszz", dszz),
            ("dsxz", dsxz),
            ("dshh", dshh),
            ("lambda_dot", lambda_dot),
            ("water_sum", water_sum),
            ("drag_total", drag_total),
        ];
        for (name, v) in scalars {
            same_len("soil", name, v.len(), n)?;
            fin(&format!("soil.{name}"), v)?;
        }
        same_len("soil", "id", id.len(), n)?;
        same_len("soil", "kgc", kgc.len(), n)?;
        fin("soil.kgc", kgc.as_flattened())?;
        distinct_ids("soil", id, rs.len())?;
        let by_id = index_by_id(&rs.id);
        for i in 0..n {
            let k = by_id[id[i] as usize];
            if !box_ok(x[i], z[i]) {
                return Err(format!("soil particle {} at ({}, {}) m is outside the domain", id[i], x[i], z[i]));
            }
            if !(vx[i].abs() <= vmax && vz[i].abs() <= vmax) {
                return Err(format!("soil particle {} moves at ({}, {}) m/s, faster than {vmax} m/s", id[i], vx[i], vz[i]));
            }
            // the step's check keeps the porosity in (0.01, 0.99)
            if !(porosity[i] > 0.01 && porosity[i] < 0.99) {
                return Err(format!("soil particle {}: porosity {} outside (0.01, 0.99)", id[i], porosity[i]));
            }
            if !(close(mass[i], rs.mass[k]) && close(youngs[i], rs.youngs[k]) && close(cohesion[i], rs.cohesion[k])) {
                return Err(format!(
                    "soil particle {}: mass {} kg, E {} Pa, c {} Pa; the scene gives {} kg, {} Pa, {} Pa",
                    id[i], mass[i], youngs[i], cohesion[i], rs.mass[k], rs.youngs[k], rs.cohesion[k]
                ));
            }
            // a strain of STRESS_MAX_PER_E is far past anything the soil can take
            let smax = STRESS_MAX_PER_E * youngs[i].abs();
            if [sxx[i], szz[i], sxz[i], shh[i]].iter().any(|v| v.abs() > smax) {
                return Err(format!(
                    "soil particle {}: stress ({}, {}, {}, {}) Pa beyond ±{smax:e} Pa ({STRESS_MAX_PER_E} E)",
                    id[i], sxx[i], szz[i], sxz[i], shh[i]
                ));
            }
            if !(plastic_strain[i] >= 0.0) {
                return Err(format!("soil particle {}: plastic strain {} < 0", id[i], plastic_strain[i]));
            }
            if kgc[i].iter().any(|m| m.abs() > KGC_MAX) {
                return Err(format!("soil particle {}: gradient correction {:?} beyond ±{KGC_MAX}", id[i], kgc[i]));
            }
        }
    }

    let nparticles = nw.unwrap_or(0) + ns.unwrap_or(0);
    for (k, (b, rb)) in st.bodies.iter().zip(sim.bodies()).enumerate() {
        check_body(k, b, rb, vmax, nparticles, sim)?;
    }

    for (name, v) in [("time_s", st.time_s), ("dt_prev_s", st.dt_prev_s), ("dt_cfl_s", st.dt_cfl_s)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{name} = {v}: must be finite and ≥ 0"));
        }
    }
    // a part of the time run so far
    if !(st.pe_diffusion_pending_s >= 0.0 && st.pe_diffusion_pending_s <= st.time_s) {
        return Err(format!(
            "pe_diffusion_pending_s = {} s: must be between 0 and the state's time_s = {} s",
            st.pe_diffusion_pending_s, st.time_s
        ));
    }
    if let Some(dt_max) = largest_cfl_step(sim) {
        if st.dt_cfl_s > dt_max {
            return Err(format!("dt_cfl_s = {} s: the scene's CFL step is at most {dt_max} s", st.dt_cfl_s));
        }
    }
    if st.dt_prev_s > st.dt_cfl_s {
        return Err(format!("dt_prev_s = {} s exceeds the CFL step dt_cfl_s = {} s it was limited by", st.dt_prev_s, st.dt_cfl_s));
    }
    check_neighbours(st, sim)
}

/// The largest CFL step the scene can have [s]: C h over the slowest sound
/// speed of its water, c0 (ρ̃/ρ̃0)³ ≥ c0/8 within the step's density check
/// (0.5–1.5); None without water.
pub fn largest_cfl_step(sim: &Simulation) -> Option<f64> {
    let c0 = sim.water_params().map(|w| w.tait.c0)?;
    (c0 > 0.0).then(|| 8.0 * sim.cfg().cfl * sim.cfg().kernel.h / c0)
}

/// Entries of the gradient correction beyond this are not from
/// `gradient_correction::correction_from` (it inverts only matrices whose
/// eigenvalues are ≥ 0.6, so its entries stay within 1/0.6).
const KGC_MAX: f64 = 10.0;

/// Stresses beyond this many Young's moduli are refused (a strain of 1000).
const STRESS_MAX_PER_E: f64 = 1000.0;

fn count(n: Option<usize>) -> String {
    n.map(|n| n.to_string()).unwrap_or_else(|| "no".into())
}

fn same_len(phase: &str, name: &str, len: usize, n: usize) -> Result<(), String> {
    if len == n {
        Ok(())
    } else {
        Err(format!("{phase}.{name} has {len} entries, the phase has {n} particles"))
    }
}

/// Equal up to rounding (a rebuilt simulation computes the same constants).
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Ids distinct and below the scene's particle count `n`.
fn distinct_ids(phase: &str, id: &[u32], n: usize) -> Result<(), String> {
    let mut seen = vec![false; n];
    for (k, &i) in id.iter().enumerate() {
        match seen.get_mut(i as usize) {
            Some(s) if !*s => *s = true,
            Some(_) => return Err(format!("{phase}.id[{k}] = {i} appears twice")),
            None => return Err(format!("{phase}.id[{k}] = {i}: the phase has only {n} particles")),
        }
    }
    Ok(())
}

/// Index of each id in a valid id array.
fn index_by_id(id: &[u32]) -> Vec<usize> {
    let mut at = vec![0; id.len()];
    for (k, &i) in id.iter().enumerate() {
        at[i as usize] = k;
    }
    at
}

/// Largest P-wave speed of the scene's soil at its initial porosity [m/s].
fn soil_wave_speed(sim: &Simulation) -> f64 {
    let (Some(s), Some(p)) = (sim.soil(), sim.soil_params()) else { return 0.0 };
    let nu = p.dp.poisson;
    let rho = (1.0 - sim.scene().soil.as_ref().map(|s| s.porosity).unwrap_or(0.5)) * p.grain_density;
    let e = s.youngs.iter().fold(0.0_f64, |a, &b| a.max(b));
    let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    if m.is_finite() && rho > 0.0 {
        (m / rho).sqrt()
    } else {
        0.0
    }
}

fn same_polygon(a: &Polygon, b: &Polygon) -> bool {
    a.vertices == b.vertices && a.open_edge == b.open_edge && a.bbox == b.bbox
}

fn finite_motion(m: &Motion) -> bool {
    match m {
        Motion::Fixed => true,
        Motion::Velocity { table } => !table.is_empty() && table.as_flattened().iter().all(|v| v.is_finite()),
        Motion::Load { table, gain, mass_kg, damping_n_s_m, max_speed_m_s, .. } => {
            !table.is_empty()
                && table.as_flattened().iter().all(|v| v.is_finite())
                && gain.is_finite()
                && mass_kg.is_finite()
                && *mass_kg > 0.0
                && damping_n_s_m.is_finite()
                && *damping_n_s_m >= 0.0
                && max_speed_m_s.is_finite()
                && *max_speed_m_s >= 0.0
        }
    }
}

/// A body: what the scene fixes must be the scene's, what moves must be in range.
fn check_body(k: usize, b: &Body, r: &Body, vmax: f64, nparticles: usize, sim: &Simulation) -> Result<(), String> {
    let fixed_same = b.name == r.name
        && same_polygon(&b.shape, &r.shape)
        && b.soil_friction == r.soil_friction
        && b.water_friction == r.water_friction
        && b.contacts_soil == r.contacts_soil
        && b.contacts_water == r.contacts_water
        && b.contact_distance_m == r.contact_distance_m
        && b.ghost_walls == r.ghost_walls
        && b.contact_damping == r.contact_damping
        && b.stick == r.stick
        && b.normal == r.normal
        && b.projected_area_m2 == r.projected_area_m2
        && match (&b.spudcan, &r.spudcan) {
            (None, None) => true,
            (Some(x), Some(y)) => {
                x.diameter_m == y.diameter_m && x.tip_z0_m == y.tip_z0_m && x.underside_height_m == y.underside_height_m
            }
            _ => false,
        };
    if !fixed_same {
        return Err(format!(
            "body {k} (`{}`): its shape or contact settings differ from the scene's body `{}`",
            b.name, r.name
        ));
    }
    if !finite_motion(&b.motion) {
        return Err(format!("body {k} (`{}`): its motion law has a non-finite or out-of-range value", b.name));
    }
    let d = &sim.scene().domain;
    let (wx, wz) = (d.x_max_m - d.x_min_m, d.z_max_m - d.z_min_m);
    let bb = b.shape.bbox;
    let (o, v) = (b.offset_m, b.velocity_m_s);
    // the shape moved by its offset stays within one domain size of the domain
    let placed = o.iter().all(|x| x.is_finite())
        && bb[0] + o[0] >= d.x_min_m - wx
        && bb[2] + o[0] <= d.x_max_m + wx
        && bb[1] + o[1] >= d.z_min_m - wz
        && bb[3] + o[1] <= d.z_max_m + wz;
    if !placed {
        return Err(format!("body {k} (`{}`): offset ({}, {}) m puts it outside the domain", b.name, o[0], o[1]));
    }
    if !(v[0].abs() <= vmax && v[1].abs() <= vmax) {
        return Err(format!("body {k} (`{}`): velocity ({}, {}) m/s, faster than {vmax} m/s", b.name, v[0], v[1]));
    }
    let finite = b.force_soil_n.iter().chain(&b.force_water_n).chain(&b.impulse_ns).all(|x| x.is_finite())
        && b.contact_mass_kg.is_finite()
        && b.contact_mass_kg >= 0.0
        && b.near_mass_kg.is_finite()
        && b.near_mass_kg >= 0.0
        && b.added_mass_kg.is_finite()
        && b.added_mass_kg >= 0.0
        && b.impulse_time_s.is_finite()
        && b.impulse_time_s >= 0.0;
    if !finite {
        return Err(format!("body {k} (`{}`): a force, mass or impulse is not finite (or negative)", b.name));
    }
    if b.contact_count > nparticles {
        return Err(format!("body {k} (`{}`): {} particles in contact of {nparticles}", b.name, b.contact_count));
    }
    Ok(())
}

/// Cell starts: one more than the cells, rising from 0 to the particle count.
fn check_cells(what: &str, start: &[u32], cells: usize, n: usize) -> Result<(), String> {
    if start.len() != cells + 1 {
        return Err(format!("{what} has {} entries for {cells} cells (want {})", start.len(), cells + 1));
    }
    if start[0] != 0 || start[cells] as usize != n {
        return Err(format!("{what} runs from {} to {}, not from 0 to {n}", start[0], start[cells]));
    }
    if let Some(c) = start.windows(2).position(|w| w[1] < w[0]) {
        return Err(format!("{what} falls at cell {c} ({} → {})", start[c], start[c + 1]));
    }
    Ok(())
}

/// Each real particle sits in (or next to, after drifting less than a cell) the cell it was sorted into.
fn check_in_cells(what: &str, start: &[u32], x: &[f64], z: &[f64], sim: &Simulation) -> Result<(), String> {
    let g = &sim.cfg().grid;
    for c in 0..g.cell_count() {
        let (cx, cz) = (c % g.nx, c / g.nx);
        for i in start[c] as usize..start[c + 1] as usize {
            let (px, pz) = g.coords_clamped(x[i], z[i]);
            if px.abs_diff(cx) > 1 || pz.abs_diff(cz) > 1 {
                return Err(format!("{what}: particle {i} at ({}, {}) m is listed in cell ({cx}, {cz})", x[i], z[i]));
            }
        }
    }
    Ok(())
}

/// Ghosts as (source, mirror): a real particle (or a wall particle) and a mirror of the walls.
fn check_ghosts(what: &str, ghosts: &[[u32; 2]], n_real: usize, water: bool, sim: &Simulation) -> Result<(), String> {
    let walls = &sim.cfg().walls;
    for (k, &[src, m]) in ghosts.iter().enumerate() {
        if m as usize >= walls.mirrors.len() {
            return Err(format!("{what}[{k}]: mirror {m} of {}", walls.mirrors.len()));
        }
        let wall = walls.is_wall_particle(m);
        let sources = if wall { walls.wall_particles.len() } else { n_real };
        if (wall && !water) || src as usize >= sources {
            return Err(format!("{what}[{k}]: source {src} of {sources}{}", if wall { " wall particles" } else { "" }));
        }
    }
    Ok(())
}

/// The points a neighbour list points into: the real ones' positions (as
/// many as there are real points) and the number of ghosts.
#[derive(Clone, Copy)]
struct ListTarget<'a> {
    pos: (&'a [f64], &'a [f64]),
    ghosts: usize,
}

/// A neighbour list of `n` query points at `pos` into `target`: entries in
/// range (real ones first, ascending), the half-pair offsets those entries
/// give, and real pairs no farther apart than the list's reach plus what both
/// could have drifted since it was built.
fn check_list(what: &str, l: &Neighbours, n: usize, pos: (&[f64], &[f64]), target: ListTarget, reach: f64) -> Result<(), String> {
    let ListTarget { pos: target, ghosts: ghost } = target;
    let real = target.0.len();
    if n == 0 {
        let empty = l.count.is_empty() && l.count_real.is_empty() && l.entries.is_empty() && l.upper.len() <= 1;
        return if empty { Ok(()) } else { Err(format!("{what}: entries for a phase with no particles")) };
    }
    if l.count.len() != n || l.count_real.len() != n || l.upper.len() != n + 1 {
        return Err(format!(
            "{what}: {} counts, {} real counts, {} offsets for {n} particles",
            l.count.len(),
            l.count_real.len(),
            l.upper.len()
        ));
    }
    if l.entries.len() as u128 != n as u128 * l.stride as u128 {
        return Err(format!("{what}: {} entries for {n} particles × stride {}", l.entries.len(), l.stride));
    }
    let r2 = reach * reach;
    let mut total = 0u64;
    for i in 0..n {
        let (c, cr) = (l.count[i] as usize, l.count_real[i] as usize);
        if cr > c || c > l.stride {
            return Err(format!("{what}: particle {i} has {cr} real of {c} entries, stride {}", l.stride));
        }
        let e = &l.entries[i * l.stride..i * l.stride + c];
        for (k, &j) in e[..cr].iter().enumerate() {
            if j as usize >= real || (k > 0 && j <= e[k - 1]) {
                return Err(format!("{what}: particle {i}: real entry {j} (of {real}) out of range or order"));
            }
            let (dx, dz) = (pos.0[i] - target.0[j as usize], pos.1[i] - target.1[j as usize]);
            if dx * dx + dz * dz > r2 {
                return Err(format!("{what}: particle {i} lists {j}, {} m away (reach {reach} m)", (dx * dx + dz * dz).sqrt()));
            }
        }
        if let Some(&j) = e[cr..].iter().find(|&&j| j & GHOST == 0 || (j & !GHOST) as usize >= ghost) {
            return Err(format!("{what}: particle {i}: ghost entry {:#x} (of {ghost} ghosts) out of range", j));
        }
        let above = e[..cr].partition_point(|&j| (j as usize) <= i);
        total += (c - above) as u64;
        if l.upper[i + 1] as u64 != total || l.upper[i] > l.upper[i + 1] {
            return Err(format!("{what}: half-pair offset {} of particle {i} does not follow from its entries", l.upper[i + 1]));
        }
    }
    if l.upper[0] != 0 {
        return Err(format!("{what}: half-pair offsets start at {}", l.upper[0]));
    }
    Ok(())
}

fn check_neighbours(st: &SimState, sim: &Simulation) -> Result<(), String> {
    let nb: &NeighbourState = &st.nbr;
    let half_skin = 0.5 * sim.cfg().skin_m;
    if !(nb.drift_m >= 0.0 && nb.drift_m <= half_skin) {
        return Err(format!("nbr.drift_m = {}: the lists are rebuilt past {half_skin} m", nb.drift_m));
    }
    let cells = sim.cfg().grid.cell_count();
    let reach = sim.cfg().kernel.support() + sim.cfg().skin_m + 2.0 * nb.drift_m;
    let reach = reach * (1.0 + 1e-9);
    let none: (&[f64], &[f64]) = (&[], &[]);
    let (w, s) = (st.water.as_ref(), st.soil.as_ref());
    let wpos = w.map(|w| (&w.x[..], &w.z[..])).unwrap_or(none);
    let spos = s.map(|s| (&s.x[..], &s.z[..])).unwrap_or(none);
    let (nw, ns) = (wpos.0.len(), spos.0.len());
    let (gw, gs) = (nb.water_ghosts.len(), nb.soil_ghosts.len());
    if w.is_some() {
        check_cells("nbr.water_cells", &nb.water_cells, cells, nw)?;
        check_cells("nbr.water_ghost_cells", &nb.water_ghost_cells, cells, gw)?;
        check_in_cells("nbr.water_cells", &nb.water_cells, wpos.0, wpos.1, sim)?;
        check_ghosts("nbr.water_ghosts", &nb.water_ghosts, nw, true, sim)?;
    } else if !(nb.water_cells.is_empty() && nb.water_ghost_cells.is_empty() && nb.water_ghosts.is_empty()) {
        return Err("nbr: water cells or ghosts in a scene without water".into());
    }
    if s.is_some() {
        check_cells("nbr.soil_cells", &nb.soil_cells, cells, ns)?;
        check_cells("nbr.soil_ghost_cells", &nb.soil_ghost_cells, cells, gs)?;
        check_in_cells("nbr.soil_cells", &nb.soil_cells, spos.0, spos.1, sim)?;
        check_ghosts("nbr.soil_ghosts", &nb.soil_ghosts, ns, false, sim)?;
    } else if !(nb.soil_cells.is_empty() && nb.soil_ghost_cells.is_empty() && nb.soil_ghosts.is_empty()) {
        return Err("nbr: soil cells or ghosts in a scene without soil".into());
    }
    let both = w.is_some() && s.is_some();
    let (to_water, to_soil) = (ListTarget { pos: wpos, ghosts: gw }, ListTarget { pos: spos, ghosts: gs });
    check_list("nbr.ww", &nb.ww, nw, wpos, to_water, reach)?;
    check_list("nbr.ss", &nb.ss, ns, spos, to_soil, reach)?;
    check_list("nbr.ws", &nb.ws, if both { nw } else { 0 }, wpos, to_soil, reach)?;
    check_list("nbr.sw", &nb.sw, if both { ns } else { 0 }, spos, to_water, reach)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_trip_and_damage_is_caught() {
        let v: (Vec<f64>, String) = (vec![1.0, -2.5, 1e300], "sand".into());
        let b = to_bytes(&v, "{g}").unwrap();
        assert_eq!(from_bytes::<(Vec<f64>, String)>(&b, "{g}").unwrap(), v);
        assert!(from_bytes::<(Vec<f64>, String)>(&b, "{h}").unwrap_err().contains("GUID"));
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert!(from_bytes::<(Vec<f64>, String)>(&c, "{g}").is_err(), "byte {i} changed and accepted");
        }
        assert!(from_bytes::<(Vec<f64>, String)>(&b[..b.len() - 1], "{g}").is_err());
    }
}
