//! One bundle per phase: its state, its parameters, and the packed points and
//! mirrored ghosts the neighbour passes read.

use crate::particles::{Soil, Water};
use crate::physics::darcy_drag::volume_coefficient;
use crate::physics::drucker_prager::moduli;
use crate::physics::points::{Ctx, PointSet, SoilParams, SoilPoint, WaterParams, WaterPoint};
use rayon::prelude::*;

/// The water: particles, parameters, packed points and ghosts.
pub(super) struct WaterPhase {
    pub state: Water,
    pub params: WaterParams,
    pub pts: PointSet<WaterPoint>,
    pub ghost: PointSet<WaterPoint>,
}

/// The soil: particles, parameters, packed points and ghosts.
pub(super) struct SoilPhase {
    pub state: Soil,
    pub params: SoilParams,
    pub pts: PointSet<SoilPoint>,
    pub ghost: PointSet<SoilPoint>,
}

impl SoilPhase {
    /// Packed soil points from the state (interpolated pore pressure set later).
    pub fn pack(&mut self, ctx: &Ctx<'_>) {
        let (s, sp) = (&self.state, self.params);
        let rho_s = sp.grain_density;
        let poisson = sp.dp.poisson;
        // written in place (collecting built each record on the stack and copied it)
        self.pts.pts.resize(s.len(), SoilPoint::default());
        self.pts.pts.par_iter_mut().enumerate().with_min_len(512).for_each(|(i, out)| {
            let n = s.porosity[i];
            let rho = (1.0 - n) * rho_s;
            let wr = ctx.ring(s.x[i]);
            let (g, k) = moduli(s.youngs[i], poisson);
            // undrained soil carries total stress σ' − p_e I; drained and
            // undrained soil move with their pore water. c is the skeleton's
            // P-wave speed, the artificial viscosity's (the CFL step adds the
            // undrained Kf/n: with it in the viscosity, a viscous 9–12 % of the
            // clay spudcan's resistance at 0.5 m/s vanished at rest)
            let (sat, buoy) = sp.mixture(n, s.z[i]);
            let (sigma_xx, sigma_zz, c) = if sp.drainage.single_phase() {
                let pe = s.excess_pore_pressure.get(i).copied().unwrap_or(0.0);
                (s.sxx[i] - pe, s.szz[i] - pe, ((k + 4.0 * g / 3.0) / (rho * sat)).sqrt())
            } else {
                (s.sxx[i], s.szz[i], ((k + 4.0 * g / 3.0) / rho).sqrt())
            };
            *out = SoilPoint {
                x: s.x[i],
                z: s.z[i],
                vx: s.vx[i],
                vz: s.vz[i],
                m: s.mass[i],
                rho,
                n,
                w: wr,
                txx: wr * sigma_xx,
                tzz: wr * sigma_zz,
                txz: wr * s.sxz[i],
                area: s.mass[i] / (wr * rho),
                c,
                s_real: s.water_sum[i],
                p_bar: 0.0,
                sat,
                buoy,
                m11: s.kgc[i][0],
                m12: s.kgc[i][1],
                m22: s.kgc[i][2],
                src: i as u32,
                mirror: u32::MAX,
            };
        });
    }
}

impl WaterPhase {
    /// Packed water points from the state (porosity and pressure as last
    /// computed); `soil_permeability` [m/s] sets the drag's volume coefficient.
    pub fn pack(&mut self, ctx: &Ctx<'_>, soil_permeability: Option<f64>) {
        let wp = self.params;
        let g = ctx.gravity;
        let tait = wp.tait;
        let eps = wp.ap_eps;
        let k_vol = soil_permeability.map(|k| (k, wp.tait.rho0));
        // the pores' hydrostatic background, where there are pores
        let background = soil_permeability.map(|_| wp.background(g));
        let axisymmetric = ctx.axisymmetric;
        let Water { x, z, vx, vz, mass, rho, porosity, pressure, soil_sum, coupling_g, mixture, kgc, .. } = &self.state;
        // written in place (collecting built each 216-byte record on the
        // stack and copied it with memmove)
        self.pts.pts.resize(x.len(), WaterPoint::default());
        self.pts.pts.par_iter_mut().enumerate().with_min_len(1024).for_each(|(a, out)| {
            let n = porosity[a];
            let rho = rho[a];
            let rho_i = rho / n;
            let p = pressure[a];
            let wr = ctx.ring(x[a]);
            let c = tait.sound_speed(rho_i);
            *out = WaterPoint {
                x: x[a],
                z: z[a],
                vx: vx[a],
                vz: vz[a],
                m: mass[a],
                rho,
                rho_i,
                p,
                p_shepard: p,
                n,
                pw: wr * p,
                ap: if p < 0.0 { eps * wr * p.abs() } else { 0.0 },
                w: wr,
                c,
                area: mass[a] / (wr * rho),
                inv_rho: 1.0 / rho,
                hyd: rho_i * g / (c * c),
                gx: 0.0,
                gz: 0.0,
                k_drag: k_vol.map(|(k, rho0)| volume_coefficient(n, rho0, g, k)).unwrap_or(0.0),
                s_real: soil_sum[a],
                chi: mixture[a],
                // (plane strain reads it only where χ > 0)
                wph: match background {
                    Some(bg) if axisymmetric || mixture[a] > 0.0 => wr * bg.pressure(z[a]),
                    _ => 0.0,
                },
                g11: coupling_g[a][0],
                g12: coupling_g[a][1],
                g22: coupling_g[a][2],
                m11: kgc[a][0],
                m12: kgc[a][1],
                m22: kgc[a][2],
                src: a as u32,
                mirror: u32::MAX,
            };
        });
    }
}
