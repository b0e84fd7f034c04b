//! A mutation fuzzer for the BVH reader: `cargo run --release --example fuzz_bvh -- SECONDS`.
//!
//! Starting from the sample clips, it applies random byte edits, token splices and
//! truncations, and checks for every input that the reader returns (never panics or
//! hangs) and that whatever parses also survives write -> parse unchanged (names and
//! their encoding included). Runs until
//! the time budget is spent; exits non-zero on the first failure, printing the input.

use kinemath::bvh::{self, WriteOptions};
use std::time::{Duration, Instant};

#[path = "../tests/support/mod.rs"]
mod support;
use support::XorShift;

const TOKENS: &[&[u8]] = &[
    b"{",
    b"}",
    b" ",
    b"\n",
    b"\r",
    b"\t",
    b"ROOT",
    b"JOINT",
    b"End Site",
    b"OFFSET",
    b"CHANNELS",
    b"MOTION",
    b"Frames:",
    b"Frame Time:",
    b"Xrotation",
    b"Yposition",
    b"-0",
    b"1e308",
    b"1E-05",
    b"nan",
    b"6",
    b"0",
    b"7",
    b"\xff",
    b"\xe9",
    b"\xc3\xa9",
    b"mixamorig:Hips",
    b"Bip01 L Thigh",
    b"Head_end",
    b"_end_2",
];

fn mutate(rng: &mut XorShift, seed: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..=rng.below(8) {
        let pos = rng.below(v.len() + 1);
        match rng.below(5) {
            0 if !v.is_empty() => {
                let p = pos.min(v.len() - 1);
                v[p] = rng.next_u64() as u8;
            }
            1 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                v.splice(pos..pos, t.iter().copied());
            }
            2 => {
                let end = (pos + rng.below(64)).min(v.len());
                v.drain(pos..end);
            }
            3 => v.truncate(pos),
            _ => {
                let a = rng.below(v.len() + 1);
                let b = (a + rng.below(256)).min(v.len());
                let chunk: Vec<u8> = v[a..b].to_vec();
                v.splice(pos.min(v.len())..pos.min(v.len()), chunk);
            }
        }
    }
    v
}

fn main() {
    let seconds: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(60);
    let dir = format!("{}/../../python/kinemath/data/bvh", env!("CARGO_MANIFEST_DIR"));
    let mut seeds = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("sample directory") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "bvh") {
            let mut data = std::fs::read(&path).expect("sample file");
            data.truncate(16 * 1024); // small seeds keep the rate high
            seeds.push(data);
        }
    }
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let (mut runs, mut parsed) = (0u64, 0u64);
    while Instant::now() < deadline {
        for _ in 0..256 {
            let seed = rng.below(seeds.len());
            let input = mutate(&mut rng, &seeds[seed]);
            let result = std::panic::catch_unwind(|| {
                if let Ok(b) = bvh::parse(&input) {
                    let again = bvh::parse(&bvh::write_bytes(&b, &WriteOptions::default()));
                    assert!(again.as_ref().is_ok_and(|a| a.joints == b.joints
                        && a.name_encoding == b.name_encoding
                        && a.motion
                            .iter()
                            .zip(&b.motion)
                            .all(|(x, y)| x.to_bits() == y.to_bits())));
                    true
                } else {
                    false
                }
            });
            match result {
                Ok(ok) => parsed += ok as u64,
                Err(_) => {
                    eprintln!(
                        "failure on input ({} bytes):\n{}",
                        input.len(),
                        String::from_utf8_lossy(&input)
                    );
                    std::process::exit(1);
                }
            }
            runs += 1;
        }
    }
    println!(
        "fuzz_bvh: {runs} inputs in {seconds} s, {parsed} parsed and round-tripped, no failure"
    );
}
