//! Issue 22, item 5: a corrupted FMU state is refused with fmi2Error, or is
//! taken and then steps without a panic or a hang; never fmi2Fatal.
//!
//! The state of a short sand run (Δd 0.5 m) is serialized, then a seeded
//! sample of 8-byte windows of its payload is overwritten with hostile values
//! (1e30, NaN, −1, ±∞, huge integers, random bits, a flipped byte). Each
//! corrupted state goes through fmi2DeSerializeFMUstate, fmi2SetFMUstate,
//! fmi2DoStep and fmi2GetReal in a worker thread with a deadline. Run once
//! with the bytes as corrupted (the checksum must refuse every one) and once
//! re-sealed (the checksum recomputed, as for a state edited on purpose or a
//! state of another run), where the structural checks must hold.
//!
//! `FMU_CORRUPT_SAMPLES=N` changes the sample size (default 300).

mod fmu_support;

use fmu_support::{payload_range, reseal, Fmu, Lcg};
use mudline::fmi::machine::{Call, Status};
use std::sync::mpsc;
use std::time::Duration;

const SPACING: f64 = 0.5;
const H: f64 = 0.02;
/// Longest time one attempt (deserialize, set, one step, get) may take.
const DEADLINE: Duration = Duration::from_secs(20);

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Outcome {
    RefusedDeserialize,
    RefusedSet,
    StepError,
    StepOk,
    NanWithOk,
    Fatal,
    Panic,
}

fn samples() -> usize {
    std::env::var("FMU_CORRUPT_SAMPLES").ok().and_then(|s| s.parse().ok()).unwrap_or(300)
}

/// A hostile value for an 8-byte window.
fn hostile(rng: &mut Lcg, old: [u8; 8]) -> [u8; 8] {
    match rng.below(10) {
        0 => 1e30f64.to_le_bytes(),
        1 => f64::NAN.to_le_bytes(),
        2 => (-1.0f64).to_le_bytes(),
        3 => f64::INFINITY.to_le_bytes(),
        4 => u64::MAX.to_le_bytes(),
        5 => (u32::MAX as u64 | 1 << 40).to_le_bytes(),
        6 => rng.u64().to_le_bytes(),
        7 => (-1e30f64).to_le_bytes(),
        8 => (f64::from_le_bytes(old) * (1.0 + rng.unit())).to_le_bytes(),
        _ => {
            let mut v = old;
            v[rng.below(8)] ^= 1 << rng.below(8);
            v
        }
    }
}

/// The state bytes after two steps, the instance's time, and the outputs there.
fn saved(f: &mut Fmu) -> (Vec<u8>, f64) {
    assert_eq!(f.init(SPACING), Status::Ok, "{:#?}", f.log);
    let mut t = 0.0;
    for _ in 0..2 {
        assert_eq!(f.step(t, H), Status::Ok, "{:#?}", f.log);
        t += H;
    }
    let st = f.inst.get_fmu_state();
    (f.inst.serialize_fmu_state(&st).unwrap(), t)
}

/// One attempt, in the instance's thread: deserialize, set, step, read.
fn attempt(f: &mut Fmu, bytes: &[u8], good: &[u8]) -> Outcome {
    let st = match f.inst.deserialize_fmu_state(bytes) {
        Ok(s) => s,
        Err(_) => return Outcome::RefusedDeserialize,
    };
    let s = f.call(Call::SetFmuState, |i| i.set_fmu_state(&st));
    let out = match s {
        Status::Fatal => Outcome::Fatal,
        Status::Error => Outcome::RefusedSet,
        _ if f.inst.state() != mudline::fmi::machine::State::StepComplete => Outcome::StepError,
        _ => {
            let t = f.inst.last_successful_time();
            match f.step(t, H) {
                Status::Fatal => Outcome::Fatal,
                Status::Ok | Status::Warning => {
                    if f.outputs().iter().all(|x| x.is_finite()) {
                        Outcome::StepOk
                    } else {
                        Outcome::NanWithOk
                    }
                }
                _ => Outcome::StepError,
            }
        }
    };
    // back to the good state for the next attempt
    let st = f.inst.deserialize_fmu_state(good).expect("the good state");
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Ok, "{:#?}", f.log);
    f.log.clear();
    out
}

/// Runs the sample in a worker thread; fails on a panic, a hang, fmi2Fatal or a NaN with fmi2OK.
fn campaign(sealed: bool, seed: u64) -> std::collections::HashMap<Outcome, usize> {
    let n = samples();
    let (tx, rx) = mpsc::channel::<(usize, Outcome)>();
    let worker = std::thread::spawn(move || {
        let mut f = Fmu::new(if sealed { "corrupt_sealed" } else { "corrupt_raw" });
        let (good, _) = saved(&mut f);
        let range = payload_range(&good);
        let mut rng = Lcg(seed);
        for k in 0..n {
            let mut bytes = good.clone();
            let at = range.start + rng.below(range.len() - 8);
            let old: [u8; 8] = bytes[at..at + 8].try_into().unwrap();
            let mut new = hostile(&mut rng, old);
            while new == old {
                new = hostile(&mut rng, old);
            }
            bytes[at..at + 8].copy_from_slice(&new);
            if sealed {
                reseal(&mut bytes);
            }
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| attempt(&mut f, &bytes, &good)));
            let out = r.unwrap_or(Outcome::Panic);
            if out == Outcome::Panic {
                f = Fmu::new("corrupt_after_panic");
                let _ = saved(&mut f);
            }
            if tx.send((at - range.start, out)).is_err() {
                return;
            }
            let _ = k;
        }
    });
    let mut counts = std::collections::HashMap::new();
    for k in 0..n {
        match rx.recv_timeout(DEADLINE) {
            Ok((at, out)) => {
                assert!(
                    !matches!(out, Outcome::Panic | Outcome::Fatal | Outcome::NanWithOk),
                    "attempt {k}: payload offset {at}: {out:?}"
                );
                *counts.entry(out).or_insert(0) += 1;
            }
            Err(_) => panic!("attempt {k} did not finish within {DEADLINE:?} (hang); so far {counts:?}"),
        }
    }
    worker.join().expect("worker");
    eprintln!("{} corruptions (sealed = {sealed}): {counts:?}", n);
    counts
}

#[test]
fn corrupted_bytes_are_refused_by_the_checksum() {
    let c = campaign(false, 0x5eed_0001);
    assert_eq!(c.get(&Outcome::RefusedDeserialize).copied().unwrap_or(0), samples(), "{c:?}");
}

#[test]
fn resealed_corruptions_are_refused_or_step_safely() {
    let c = campaign(true, 0x5eed_0002);
    let refused = c.get(&Outcome::RefusedDeserialize).copied().unwrap_or(0) + c.get(&Outcome::RefusedSet).copied().unwrap_or(0);
    assert!(refused > 0, "{c:?}");
}

/// Byte offsets in the payload of the spudcan's widest vertex (D/2, tip + Lb)
/// of the sand scene, as two consecutive f64.
fn vertex_offsets(bytes: &[u8]) -> Vec<usize> {
    let mut pat = 3.0f64.to_le_bytes().to_vec();
    pat.extend_from_slice(&(7.0f64 + 0.54).to_le_bytes());
    let r = payload_range(bytes);
    (r.start..r.end - 16).filter(|&i| bytes[i..i + 16] == pat[..]).collect()
}

#[test]
fn a_far_polygon_vertex_is_refused_not_a_hang() {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut f = Fmu::new("vertex");
        let (good, _) = saved(&mut f);
        let at = vertex_offsets(&good);
        assert!(!at.is_empty(), "the spudcan's vertex is in the state");
        let mut outcomes = Vec::new();
        for a in at {
            let mut bytes = good.clone();
            bytes[a..a + 8].copy_from_slice(&1e30f64.to_le_bytes());
            reseal(&mut bytes);
            let out = attempt(&mut f, &bytes, &good);
            let refused = f.log.iter().any(|l| l.contains("shape or contact settings differ"));
            outcomes.push((out, refused));
        }
        let _ = tx.send((outcomes, f.log.clone()));
    });
    let (outcomes, log) = rx.recv_timeout(DEADLINE).expect("a state with a vertex at 1e30 m hangs fmi2DoStep");
    for (out, _) in &outcomes {
        assert_eq!(*out, Outcome::RefusedSet, "{outcomes:?} {log:#?}");
    }
}

/// A well-sealed state whose recorded spacing is not the one its particles
/// were built with (as a state of another run of the scene would be): the
/// instance builds the scene at that spacing, and the counts differ.
#[test]
fn a_sealed_state_of_other_counts_is_refused() {
    let mut f = Fmu::new("counts");
    let (good, _) = saved(&mut f);
    // the set parameters: a map of one entry, spacing (vr 2) = SPACING
    let mut pat = vec![1u8, 2u8];
    pat.extend_from_slice(&SPACING.to_le_bytes());
    let r = payload_range(&good);
    let at: Vec<usize> = (r.start..r.end - pat.len()).filter(|&i| good[i..i + pat.len()] == pat[..]).collect();
    assert_eq!(at.len(), 1, "one spacing override in the state");
    let mut bytes = good.clone();
    bytes[at[0] + 2..at[0] + 10].copy_from_slice(&0.4f64.to_le_bytes());
    reseal(&mut bytes);
    let st = f.inst.deserialize_fmu_state(&bytes).expect("well-formed");
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Error);
    assert!(f.logged("fmi2SetFMUstate: the state is refused: the state has"), "{:#?}", f.log);
    assert!(f.logged("this instance's scene has"), "{:#?}", f.log);
    // the instance is as it was: a good state is taken and steps on
    let st = f.inst.deserialize_fmu_state(&good).unwrap();
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Ok, "{:#?}", f.log);
    let t = f.inst.last_successful_time();
    assert_eq!(f.step(t, H), Status::Ok, "{:#?}", f.log);
}
