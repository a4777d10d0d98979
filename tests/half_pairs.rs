//! The half-pair sweep (`mudline::half_pairs`) that the water passes use:
//! every real pair within the support is visited exactly once, and a run is
//! bitwise the same on one thread and on two (the row phases fix the order
//! of every addition, not the thread pool).

use mudline::half_pairs::{sweep_phase, Rows};
use mudline::{Scene, Simulation};

/// The dam break scene at Δd = 0.04 m (1,250 particles; free-slip tank walls,
/// so the lists hold ghosts too) on its own pool of `threads`.
fn tank(threads: usize) -> Simulation {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/dam_break.toml");
    let mut scene = Scene::from_file(&path).unwrap();
    scene.simulation.spacing_m = 0.04;
    scene.simulation.threads = Some(threads);
    Simulation::new(scene).unwrap()
}

#[test]
fn every_real_pair_is_visited_once() {
    let mut sim = tank(2);
    // let the column move, so the lists are not a lattice's
    for _ in 0..300 {
        sim.step(None).unwrap();
    }
    sim.rebuild_neighbours().unwrap();
    let pts = sim.water_points().unwrap();
    let ghost = sim.water_ghosts().unwrap();
    let ww = &sim.neighbour_lists().ww;
    let r2max = sim.cfg().kernel.support_sq;
    let n = pts.pts.len();

    // the full lists: real neighbours within the support, without the particle itself
    let mut full = vec![0u32; n];
    for (a, c) in full.iter_mut().enumerate() {
        let p = &pts.pts[a];
        ww.each(a, &pts.pts, &ghost.pts, [p.x, p.z], r2max, |j, is_ghost, _, _, _, _| {
            if !is_ghost && j != a {
                *c += 1;
            }
        });
    }
    let ghosts_full: u32 = (0..n)
        .map(|a| {
            let p = &pts.pts[a];
            let mut c = 0;
            ww.each(a, &pts.pts, &ghost.pts, [p.x, p.z], r2max, |_, is_ghost, _, _, _, _| c += is_ghost as u32);
            c
        })
        .sum();

    // the sweep: each visit counts once for a and once for b
    let mut seen = vec![0u32; n];
    let mut ghost_seen = vec![0u32; n];
    let rows = Rows { starts: &pts.idx.start, nx: sim.cfg().grid.nx };
    for parity in 0..2 {
        sweep_phase(rows, parity, (&mut seen[..], &mut ghost_seen[..]), &|range, base, acc: &mut (&mut [u32], &mut [u32])| {
            for a in range {
                let p = &pts.pts[a];
                ww.each_upper(a, &pts.pts, &ghost.pts, [p.x, p.z], r2max, |_, j, is_ghost, _, _, _, _| {
                    if is_ghost {
                        acc.1[a - base] += 1;
                    } else {
                        assert!(j > a, "upper neighbour {j} of {a} is not above it");
                        acc.0[a - base] += 1;
                        acc.0[j - base] += 1;
                    }
                });
            }
        });
    }
    let pairs: u32 = full.iter().sum();
    assert!(pairs > 10 * n as u32, "too few pairs to test ({pairs} for {n} particles)");
    assert!(ghosts_full > 0, "the scene should have ghost neighbours");
    assert_eq!(seen, full, "the sweep's pair count per particle differs from the full lists'");
    assert_eq!(ghost_seen.iter().sum::<u32>(), ghosts_full, "ghost pairs visited");
}

#[test]
fn one_and_two_threads_agree_bitwise() {
    let mut one = tank(1);
    let mut two = tank(2);
    for _ in 0..300 {
        one.step(None).unwrap();
        two.step(None).unwrap();
    }
    let (a, b) = (one.save_state(), two.save_state());
    let (wa, wb) = (a.water.as_ref().unwrap(), b.water.as_ref().unwrap());
    assert_eq!(a.time_s.to_bits(), b.time_s.to_bits(), "time");
    for (name, x, y) in [("x", &wa.x, &wb.x), ("z", &wa.z, &wb.z), ("vx", &wa.vx, &wb.vx), ("vz", &wa.vz, &wb.vz), ("rho", &wa.rho, &wb.rho)] {
        let differ = x.iter().zip(y.iter()).filter(|(p, q)| p.to_bits() != q.to_bits()).count();
        assert_eq!(differ, 0, "{name}: {differ} of {} values differ between 1 and 2 threads", x.len());
    }
}
