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

use super::OutputError;
use crate::physics::drucker_prager::invariants;
use crate::probes::{hydrostatic_pa, water_at};
use crate::scene::Geometry;
use crate::sim::Simulation;
use std::io::Write;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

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
            export(piece, &self.dir.join(&name), t)?;
            self.water.push((t, name));
            write_pvd(&self.dir.join("water.pvd"), &self.water)?;
        }
        if let Some(piece) = soil_piece(sim) {
            let name = format!("soil_{k:05}.vtu");
            export(piece, &self.dir.join(&name), t)?;
            self.soil.push((t, name));
            write_pvd(&self.dir.join("soil.pvd"), &self.soil)?;
        }
        Ok(())
    }
}

fn export(piece: UnstructuredGridPiece, path: &Path, t: f64) -> Result<(), OutputError> {
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: format!("mudline t = {t} s"),
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    vtk.export(path).map_err(|e| OutputError::Format(format!("{}: cannot write VTK: {e}", path.display())))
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

/// Vertex cells and (x, 0, z) points for n particles.
fn points_and_cells(x: &[f64], z: &[f64]) -> (Vec<f64>, Cells) {
    let n = x.len();
    let mut pts = Vec::with_capacity(3 * n);
    for i in 0..n {
        pts.extend_from_slice(&[x[i], 0.0, z[i]]);
    }
    let cells = Cells {
        cell_verts: VertexNumbers::XML { connectivity: (0..n as u64).collect(), offsets: (1..=n as u64).collect() },
        types: vec![CellType::Vertex; n],
    };
    (pts, cells)
}

fn scalar(name: &str, v: Vec<f64>) -> Attribute {
    Attribute::scalars(name, 1).with_data(v)
}

fn vector(name: &str, vx: &[f64], vz: &[f64]) -> Attribute {
    let mut v = Vec::with_capacity(3 * vx.len());
    for i in 0..vx.len() {
        v.extend_from_slice(&[vx[i], 0.0, vz[i]]);
    }
    Attribute::vectors(name).with_data(v)
}

fn water_piece(sim: &Simulation) -> Option<UnstructuredGridPiece> {
    let w = sim.state.water.as_ref()?;
    let n = w.len();
    let (points, cells) = points_and_cells(&w.x, &w.z);
    let excess: Vec<f64> = (0..n).map(|a| w.pressure[a] - hydrostatic_pa(sim, w.z[a])).collect();
    let intrinsic: Vec<f64> =
        (0..n).map(|a| if w.porosity[a] > 0.0 { w.rho[a] / w.porosity[a] } else { f64::NAN }).collect();
    let point = vec![
        Attribute::scalars("id", 1).with_data(w.id.clone()),
        vector("velocity_m_s", &w.vx, &w.vz),
        scalar("pressure_Pa", w.pressure.clone()),
        scalar("excess_pore_pressure_Pa", excess),
        scalar("porosity", w.porosity.clone()),
        scalar("apparent_density_kg_m3", w.rho.clone()),
        scalar("intrinsic_density_kg_m3", intrinsic),
    ];
    Some(UnstructuredGridPiece { points: points.into(), cells, data: Attributes { point, cell: Vec::new() } })
}

fn soil_piece(sim: &Simulation) -> Option<UnstructuredGridPiece> {
    let s = sim.state.soil.as_ref()?;
    let n = s.len();
    let (points, cells) = points_and_cells(&s.x, &s.z);
    let grain = sim.cfg.soil.as_ref().map(|p| p.grain_density).unwrap_or(f64::NAN);
    let apparent: Vec<f64> = s.porosity.iter().map(|&p| (1.0 - p) * grain).collect();
    // Pore pressure at the soil particles: Shepard interpolation of the water
    // (coupled), the still water's plus the particle's own excess (drained,
    // undrained).
    let w = sim.state.water.as_ref();
    let single = sim.cfg.soil.is_some_and(|p| p.drainage.single_phase());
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
        let inv = invariants(&[s.sxx[i], s.szz[i], s.sxz[i], s.shh[i]]);
        p_eff.push(-inv.i1 / 3.0);
        q.push(3f64.sqrt() * inv.sqrt_j2);
    }
    let names = match sim.cfg.geometry {
        Geometry::PlaneStrain => ["sigma_eff_xx_Pa", "sigma_eff_zz_Pa", "sigma_eff_xz_Pa", "sigma_eff_yy_Pa"],
        Geometry::Axisymmetric => ["sigma_eff_rr_Pa", "sigma_eff_zz_Pa", "sigma_eff_rz_Pa", "sigma_eff_tt_Pa"],
    };
    let point = vec![
        Attribute::scalars("id", 1).with_data(s.id.clone()),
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
    Some(UnstructuredGridPiece { points: points.into(), cells, data: Attributes { point, cell: Vec::new() } })
}
