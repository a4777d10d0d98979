//! Particle snapshots as VTK XML unstructured grids (`.vtu`, one vertex cell
//! per particle), one file per phase and snapshot, plus one ParaView
//! collection (`water.pvd`, `soil.pvd`) per phase listing the files with their
//! simulated times. ParaView and meshio both read `.vtu`; ParaView reads the
//! `.pvd` as a time series.
//!
//! Points are (x, 0, z) — (r, 0, z) in axisymmetric scenes — so z stays up.
//! Fields per particle (SI units; the unit is in the name where not obvious):
//! - both phases: `id`, `velocity_m_s` (3-vector), `pressure_Pa` (pore water
//!   pressure p̃; at soil particles the Shepard interpolation of the water,
//!   or in drained and undrained soil the still water's plus the particle's
//!   excess),
//!   `excess_pore_pressure_Pa` (p̃ minus the still-water pressure from
//!   `water.reference_level_m`, [`crate::probes::hydrostatic_pa`]),
//!   `porosity`, `apparent_density_kg_m3` (n ρ̃f for water, (1 − n) ρ̃s for soil);
//! - water: `intrinsic_density_kg_m3` (ρ̃ = ρ / n);
//! - soil: effective stress components (tension positive, method.md) named
//!   `sigma_eff_xx_Pa`, `_zz`, `_xz`, `_yy` (out of plane) in plane strain and
//!   `_rr`, `_zz`, `_rz`, `_tt` (hoop) in axisymmetric scenes; invariants
//!   `p_eff_Pa` = −I1/3 (compression positive) and `q_Pa` = √(3 J2);
//!   `plastic_strain` (equivalent plastic strain).
//!
//! The files are written directly: VTK XML version 1.0, little-endian,
//! `header_type="UInt64"`, every array inline as `format="binary"` (base64 of
//! a u64 byte count followed by the little-endian values). Cells are one
//! vertex (VTK type 1) per point, with Int64 connectivity and offsets.

use super::OutputError;
use crate::physics::drucker_prager::invariants;
use crate::probes::{hydrostatic_pa, water_at};
use crate::scene::Geometry;
use crate::sim::Simulation;
use base64::Engine as _;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes snapshots into one directory and keeps the `.pvd` indexes current.
pub struct SnapshotWriter {
    dir: PathBuf,
    water: Vec<(f64, String)>,
    soil: Vec<(f64, String)>,
}

impl SnapshotWriter {
    /// Snapshots go to `dir` (created if missing).
    pub fn new(dir: &Path) -> Result<Self, OutputError> {
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        Ok(Self { dir: dir.to_path_buf(), water: Vec::new(), soil: Vec::new() })
    }

    /// Number of snapshots written so far.
    pub fn count(&self) -> usize {
        self.water.len().max(self.soil.len())
    }

    /// Writes the current particles of every phase present and rewrites the
    /// indexes (so they stay valid if the run stops later).
    pub fn write(&mut self, sim: &Simulation) -> Result<(), OutputError> {
        let k = self.count();
        let t = sim.time_s();
        if let Some(piece) = water_piece(sim) {
            let name = format!("water_{k:05}.vtu");
            export(&piece, &self.dir.join(&name), t)?;
            self.water.push((t, name));
            write_pvd(&self.dir.join("water.pvd"), &self.water)?;
        }
        if let Some(piece) = soil_piece(sim) {
            let name = format!("soil_{k:05}.vtu");
            export(&piece, &self.dir.join(&name), t)?;
            self.soil.push((t, name));
            write_pvd(&self.dir.join("soil.pvd"), &self.soil)?;
        }
        Ok(())
    }
}

/// Values of one point-data array.
enum Values {
    F64(Vec<f64>),
    U32(Vec<u32>),
}

/// A named point-data array with 1 or 3 components per point.
struct Array {
    name: String,
    components: usize,
    values: Values,
}

/// The points (x, 0, z) and point data of one phase at one time.
struct Piece {
    points: Vec<f64>,
    data: Vec<Array>,
}

impl Piece {
    fn len(&self) -> usize {
        self.points.len() / 3
    }
}

/// The base64 text of a binary inline array: a u64 byte count, then the bytes.
fn encode(bytes: &[u8]) -> String {
    let mut raw = Vec::with_capacity(8 + bytes.len());
    raw.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    raw.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(raw)
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn data_array(out: &mut String, vtk_type: &str, name: Option<&str>, components: usize, bytes: &[u8]) {
    // (NumberOfComponents defaults to 1; left out for scalars, which meshio then reads as 1-D arrays)
    let name = name.map(|n| format!(" Name=\"{n}\"")).unwrap_or_default();
    let comps = if components > 1 { format!(" NumberOfComponents=\"{components}\"") } else { String::new() };
    let _ = writeln!(out, "        <DataArray type=\"{vtk_type}\"{name}{comps} format=\"binary\">{}</DataArray>", encode(bytes));
}

/// The `.vtu` text of a piece (VTK XML unstructured grid, one vertex cell per point).
fn vtu_text(piece: &Piece, t: f64) -> String {
    let n = piece.len();
    let mut s = String::with_capacity(64 * n * (piece.data.len() + 3));
    s.push_str("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(s, "<!-- mudline t = {t} s -->");
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    s.push_str("      <PointData>\n");
    for a in &piece.data {
        match &a.values {
            Values::F64(v) => data_array(&mut s, "Float64", Some(&a.name), a.components, &f64_bytes(v)),
            Values::U32(v) => {
                let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
                data_array(&mut s, "UInt32", Some(&a.name), a.components, &bytes)
            }
        }
    }
    s.push_str("      </PointData>\n");
    s.push_str("      <Points>\n");
    data_array(&mut s, "Float64", None, 3, &f64_bytes(&piece.points));
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    let connectivity: Vec<u8> = (0..n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let offsets: Vec<u8> = (1..=n as i64).flat_map(|i| i.to_le_bytes()).collect();
    data_array(&mut s, "Int64", Some("connectivity"), 1, &connectivity);
    data_array(&mut s, "Int64", Some("offsets"), 1, &offsets);
    data_array(&mut s, "UInt8", Some("types"), 1, &vec![1u8; n]);
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

fn export(piece: &Piece, path: &Path, t: f64) -> Result<(), OutputError> {
    std::fs::write(path, vtu_text(piece, t)).map_err(|e| OutputError::io(path, e))
}

fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<(), OutputError> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (t, f) in entries {
        s.push_str(&format!("    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    let mut f = std::fs::File::create(path).map_err(|e| OutputError::io(path, e))?;
    f.write_all(s.as_bytes()).map_err(|e| OutputError::io(path, e))
}

/// (x, 0, z) points for n particles.
fn points(x: &[f64], z: &[f64]) -> Vec<f64> {
    let mut pts = Vec::with_capacity(3 * x.len());
    for i in 0..x.len() {
        pts.extend_from_slice(&[x[i], 0.0, z[i]]);
    }
    pts
}

fn ids(v: &[u32]) -> Array {
    Array { name: "id".into(), components: 1, values: Values::U32(v.to_vec()) }
}

fn scalar(name: &str, v: Vec<f64>) -> Array {
    Array { name: name.into(), components: 1, values: Values::F64(v) }
}

fn vector(name: &str, vx: &[f64], vz: &[f64]) -> Array {
    let mut v = Vec::with_capacity(3 * vx.len());
    for i in 0..vx.len() {
        v.extend_from_slice(&[vx[i], 0.0, vz[i]]);
    }
    Array { name: name.into(), components: 3, values: Values::F64(v) }
}

fn water_piece(sim: &Simulation) -> Option<Piece> {
    let w = sim.water()?;
    let n = w.len();
    let excess: Vec<f64> = (0..n).map(|a| w.pressure[a] - hydrostatic_pa(sim, w.z[a])).collect();
    let intrinsic: Vec<f64> =
        (0..n).map(|a| if w.porosity[a] > 0.0 { w.rho[a] / w.porosity[a] } else { f64::NAN }).collect();
    let data = vec![
        ids(&w.id),
        vector("velocity_m_s", &w.vx, &w.vz),
        scalar("pressure_Pa", w.pressure.clone()),
        scalar("excess_pore_pressure_Pa", excess),
        scalar("porosity", w.porosity.clone()),
        scalar("apparent_density_kg_m3", w.rho.clone()),
        scalar("intrinsic_density_kg_m3", intrinsic),
    ];
    Some(Piece { points: points(&w.x, &w.z), data })
}

fn soil_piece(sim: &Simulation) -> Option<Piece> {
    let s = sim.soil()?;
    let n = s.len();
    let grain = sim.soil_params().map(|p| p.grain_density).unwrap_or(f64::NAN);
    let apparent: Vec<f64> = s.porosity.iter().map(|&p| (1.0 - p) * grain).collect();
    // Pore pressure at the soil particles: Shepard interpolation of the water
    // (coupled), the still water's plus the particle's own excess (drained,
    // undrained).
    let w = sim.water();
    let single = sim.soil_params().is_some_and(|p| p.drainage.single_phase());
    let own_excess = |i: usize| s.excess_pore_pressure.get(i).copied().unwrap_or(0.0);
    let pressure: Vec<f64> = (0..n)
        .map(|i| {
            if single {
                hydrostatic_pa(sim, s.z[i]) + own_excess(i)
            } else {
                water_at(sim, s.x[i], s.z[i], |a| w.map(|w| w.pressure[a]).unwrap_or(f64::NAN))
            }
        })
        .collect();
    let excess: Vec<f64> = (0..n)
        .map(|i| {
            if single {
                own_excess(i)
            } else {
                water_at(sim, s.x[i], s.z[i], |a| w.map(|w| w.pressure[a] - hydrostatic_pa(sim, w.z[a])).unwrap_or(f64::NAN))
            }
        })
        .collect();
    let (mut p_eff, mut q) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let inv = invariants(&crate::tensor::Sym3 { xx: s.sxx[i], zz: s.szz[i], xz: s.sxz[i], hh: s.shh[i] });
        p_eff.push(-inv.i1 / 3.0);
        q.push(3f64.sqrt() * inv.sqrt_j2);
    }
    let names = match sim.cfg().geometry {
        Geometry::PlaneStrain => ["sigma_eff_xx_Pa", "sigma_eff_zz_Pa", "sigma_eff_xz_Pa", "sigma_eff_yy_Pa"],
        Geometry::Axisymmetric => ["sigma_eff_rr_Pa", "sigma_eff_zz_Pa", "sigma_eff_rz_Pa", "sigma_eff_tt_Pa"],
    };
    let data = vec![
        ids(&s.id),
        vector("velocity_m_s", &s.vx, &s.vz),
        scalar("pressure_Pa", pressure),
        scalar("excess_pore_pressure_Pa", excess),
        scalar("porosity", s.porosity.clone()),
        scalar("apparent_density_kg_m3", apparent),
        scalar(names[0], s.sxx.clone()),
        scalar(names[1], s.szz.clone()),
        scalar(names[2], s.sxz.clone()),
        scalar(names[3], s.shh.clone()),
        scalar("p_eff_Pa", p_eff),
        scalar("q_Pa", q),
        scalar("plastic_strain", s.plastic_strain.clone()),
    ];
    Some(Piece { points: points(&s.x, &s.z), data })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes of every `<DataArray …>BASE64</DataArray>` with its opening tag.
    fn arrays(text: &str) -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        let mut rest = text;
        while let Some(i) = rest.find("<DataArray ") {
            let open_end = i + rest[i..].find('>').unwrap();
            let close = open_end + rest[open_end..].find("</DataArray>").unwrap();
            let raw = base64::engine::general_purpose::STANDARD.decode(rest[open_end + 1..close].trim()).unwrap();
            let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
            assert_eq!(raw.len(), 8 + len, "the u64 header counts the bytes after it");
            out.push((rest[i..open_end].to_string(), raw[8..].to_vec()));
            rest = &rest[close..];
        }
        out
    }

    #[test]
    fn vtu_holds_points_cells_and_fields_as_written() {
        let piece = Piece {
            points: points(&[0.5, 1.5], &[2.0, -1.25]),
            data: vec![ids(&[7, 9]), scalar("pressure_Pa", vec![1.0e5, -3.5]), vector("velocity_m_s", &[0.1, 0.2], &[-0.3, 0.4])],
        };
        let text = vtu_text(&piece, 0.25);
        assert!(text.starts_with("<?xml version=\"1.0\"?>\n"));
        assert!(text.contains("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"));
        assert!(text.contains("<Piece NumberOfPoints=\"2\" NumberOfCells=\"2\">"));
        let a = arrays(&text);
        let f64s = |b: &[u8]| b.chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        let i64s = |b: &[u8]| b.chunks(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        let names: Vec<&str> = a.iter().map(|(tag, _)| tag.as_str()).collect();
        assert_eq!(a.len(), 7, "{names:?}");
        assert!(a[0].0.contains("type=\"UInt32\" Name=\"id\" format=\"binary\""), "{}", a[0].0);
        assert_eq!(a[0].1, [7u32.to_le_bytes(), 9u32.to_le_bytes()].concat());
        assert!(a[1].0.contains("Name=\"pressure_Pa\""));
        assert_eq!(f64s(&a[1].1), vec![1.0e5, -3.5]);
        assert!(a[2].0.contains("Name=\"velocity_m_s\" NumberOfComponents=\"3\""));
        assert_eq!(f64s(&a[2].1), vec![0.1, 0.0, -0.3, 0.2, 0.0, 0.4]);
        assert!(a[3].0.contains("type=\"Float64\" NumberOfComponents=\"3\""), "points: {}", a[3].0);
        assert_eq!(f64s(&a[3].1), vec![0.5, 0.0, 2.0, 1.5, 0.0, -1.25]);
        assert!(a[4].0.contains("Name=\"connectivity\""));
        assert_eq!(i64s(&a[4].1), vec![0, 1]);
        assert!(a[5].0.contains("Name=\"offsets\""));
        assert_eq!(i64s(&a[5].1), vec![1, 2]);
        assert!(a[6].0.contains("type=\"UInt8\" Name=\"types\""));
        assert_eq!(a[6].1, vec![1, 1], "VTK_VERTEX");
        let p = text.find("<Points>").unwrap();
        assert!(text.find("</PointData>").unwrap() < p && p < text.find("<Cells>").unwrap());
    }
}
