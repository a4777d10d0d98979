//! Whether a scene's simulation fits in memory, decided before it is built.
//!
//! Rust aborts the process when an allocation fails, and in an FMU the
//! process is the master's. So before building a simulation the FMU bounds
//! the particles the builder can fill (every lattice site of each region's
//! bounding box inside the domain, for water also the free water's own
//! lattice) times [`BYTES_PER_PARTICLE`], and refuses the build when that is
//! more than the process can still get: the address-space limit (`ulimit
//! -v`) less what is mapped, the memory the kernel reports available, and a
//! cgroup's memory limit, whichever is least (Linux; elsewhere no limit is
//! known and nothing is refused).

use crate::scene::{AxisPiece, Region, Scene};

/// Memory per particle of a running simulation at its peak [B]: the state,
/// packed points, ghosts, neighbour lists and scratch
/// (`Simulation::bytes_per_particle`: 750–950 B on the spudcan scenes), the
/// builder's temporaries and the allocator's slack. The resident set grew by
/// 0.8–1.2 kB per particle over building and 20 steps of the clay scene at
/// Δd 0.25 m and the sand scene at 0.125 m (13–14 k particles), so this
/// leaves room for a saved FMU state or two; a test keeps the
/// measured growth below this figure (tests/fmu_memory_peak.rs).
pub const BYTES_PER_PARTICLE: f64 = 2048.0;

/// An upper bound on the particles `scene::build_particles` fills.
pub fn particle_bound(scene: &Scene) -> f64 {
    let dd = scene.simulation.spacing_m;
    if !(dd > 0.0 && dd.is_finite()) {
        return f64::INFINITY;
    }
    let sites = |dd: f64, regions: &[Region]| -> f64 {
        // the fitted lattice's pieces that a region's bounding box reaches, whole
        let [px, pz] = crate::scene::lattice_axes(scene, dd);
        let within = |pieces: &[AxisPiece], lo: f64, hi: f64| -> f64 {
            pieces.iter().filter(|p| p.to_m > lo && p.from_m < hi).map(|p| p.count as f64).sum()
        };
        let all = within(&px, f64::NEG_INFINITY, f64::INFINITY) * within(&pz, f64::NEG_INFINITY, f64::INFINITY);
        let inside: f64 = regions
            .iter()
            .map(|r| {
                let b = region_bbox(r);
                within(&px, b[0], b[2]) * within(&pz, b[1], b[3])
            })
            .sum();
        inside.min(all)
    };
    let water = scene.water.as_ref().map_or(0.0, |w| {
        let own = w.free_water_spacing_ratio.map_or(0.0, |r| sites(r * dd, &w.regions));
        sites(dd, &w.regions) + own
    });
    let soil = scene.soil.as_ref().map_or(0.0, |s| sites(dd, &s.regions));
    water + soil
}

fn region_bbox(r: &Region) -> [f64; 4] {
    match (&r.x_m, &r.z_m, &r.polygon_m) {
        (Some(x), Some(z), _) => [x[0], z[0], x[1], z[1]],
        (_, _, Some(p)) => p.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, v| {
            [b[0].min(v[0]), b[1].min(v[1]), b[2].max(v[0]), b[3].max(v[1])]
        }),
        _ => [0.0; 4],
    }
}

/// What the process can still allocate [B] and which limit that is, if known.
pub fn available() -> Option<(f64, &'static str)> {
    let mut best: Option<(f64, &'static str)> = None;
    let mut take = |v: Option<f64>, what: &'static str| {
        if let Some(v) = v {
            if best.is_none_or(|b| v < b.0) {
                best = Some((v.max(0.0), what));
            }
        }
    };
    let status = std::fs::read_to_string("/proc/self/status").ok();
    let field = |text: &Option<String>, key: &str| -> Option<f64> {
        let line = text.as_ref()?.lines().find(|l| l.starts_with(key))?;
        Some(line.split_whitespace().nth(1)?.parse::<f64>().ok()? * 1024.0)
    };
    // the address-space limit counts every mapping, so what is left is the limit less VmSize
    let limits = std::fs::read_to_string("/proc/self/limits").ok();
    let as_limit = limits.as_ref().and_then(|t| {
        let line = t.lines().find(|l| l.starts_with("Max address space"))?;
        line.split_whitespace().nth(3)?.parse::<f64>().ok()
    });
    take(as_limit.zip(field(&status, "VmSize:")).map(|(l, used)| l - used), "the address-space limit (ulimit -v) less what the process has mapped");
    take(field(&std::fs::read_to_string("/proc/meminfo").ok(), "MemAvailable:"), "the memory the system has available (MemAvailable)");
    take(cgroup_headroom(), "the cgroup's memory limit less its usage");
    best
}

/// memory.max − memory.current of this process's cgroup (v2), if limited.
fn cgroup_headroom() -> Option<f64> {
    let cg = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = cg.lines().find_map(|l| l.strip_prefix("0::"))?;
    let dir = std::path::Path::new("/sys/fs/cgroup").join(path.trim_start_matches('/'));
    let max: f64 = std::fs::read_to_string(dir.join("memory.max")).ok()?.trim().parse().ok()?;
    let cur: f64 = std::fs::read_to_string(dir.join("memory.current")).ok()?.trim().parse().ok()?;
    Some(max - cur)
}

/// Refuses a scene whose simulation would not fit: the error names `spacing`,
/// the estimate, the limit and the spacing that would fit.
pub fn check_fits(scene: &Scene) -> Result<(), String> {
    let Some((limit, what)) = available() else { return Ok(()) };
    check_fits_in(scene, limit, what)
}

pub fn check_fits_in(scene: &Scene, limit: f64, what: &str) -> Result<(), String> {
    let n = particle_bound(scene);
    let need = n * BYTES_PER_PARTICLE;
    if need <= limit {
        return Ok(());
    }
    let dd = scene.simulation.spacing_m;
    // particles scale as 1/Δd²
    let fits = dd * (need / limit).sqrt() * 1.01;
    Err(format!(
        "spacing (scene key simulation.spacing_m) = {dd} m: the simulation would need about {} ({n:.3e} particles × \
         {BYTES_PER_PARTICLE} B), more than the {} this process can still allocate ({what}); a spacing of at least \
         {fits:.3} m fits",
        gb(need),
        gb(limit)
    ))
}

fn gb(b: f64) -> String {
    if b.is_finite() {
        format!("{:.2} GB", b / 1e9)
    } else {
        "unbounded memory".into()
    }
}
