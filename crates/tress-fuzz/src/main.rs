//! `tress-fuzz TARGET --seconds N`: a mutation fuzzer on stable Rust for one loader (`graph`,
//! `hair`, `scene`, `params`, `csv`). It mutates the shipped files (byte edits, hard tokens,
//! structure-aware JSON edits), keeps accepted mutants as new seeds, and reports every case
//! that panics, gives a non-finite number, or takes longer than three seconds, saved under `--out`.
//! A case that kills the process (a stack overflow, an abort) is left in `--out` as
//! `current-TARGET`. Exit 0 when nothing was found, 1 otherwise. `scripts/fuzz` runs it.

mod mutate;
mod targets;

use mutate::Rng;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use targets::Outcome;

/// The longest a case may take before it counts as a finding (a hang in the making).
const SLOW: Duration = Duration::from_secs(3);

/// How many accepted mutants are kept as seeds.
const POOL: usize = 512;

/// The largest input a mutant may grow to (the loaders' own limits are far larger; this keeps
/// the cases fast).
const MAX_CASE_BYTES: usize = 1 << 20;

struct Args {
    target: String,
    seconds: f64,
    seed: u64,
    out: PathBuf,
    tress: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut args = Args {
        target: String::new(),
        seconds: 60.0,
        seed: 1,
        out: std::env::temp_dir().join("tress-fuzz"),
        tress: None,
    };
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--seconds" => {
                args.seconds = value("--seconds")?
                    .parse()
                    .map_err(|_| "--seconds: a number")?
            }
            "--seed" => args.seed = value("--seed")?.parse().map_err(|_| "--seed: an integer")?,
            "--out" => args.out = PathBuf::from(value("--out")?),
            "--tress" => args.tress = Some(PathBuf::from(value("--tress")?)),
            "-h" | "--help" => {
                return Err(
                    "usage: tress-fuzz graph|hair|scene|params|csv [--seconds N] \
                            [--seed S] [--out DIR] [--tress PATH (csv)]"
                        .into(),
                )
            }
            t if args.target.is_empty() && !t.starts_with('-') => args.target = t.to_string(),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if !["graph", "hair", "scene", "params", "csv"].contains(&args.target.as_str()) {
        return Err("the target must be graph, hair, scene, params or csv".into());
    }
    if args.target == "csv" && args.tress.is_none() {
        return Err("the csv target runs `tress eval`: pass --tress PATH".into());
    }
    Ok(args)
}

static PANIC: Mutex<Option<String>> = Mutex::new(None);

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("tress-fuzz: {e}");
            std::process::exit(2);
        }
    };
    std::panic::set_hook(Box::new(|info| {
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        *PANIC.lock().unwrap_or_else(|e| e.into_inner()) = Some(format!("panic: {msg}{at}"));
    }));
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("tress-fuzz: {}: {e}", args.out.display());
        std::process::exit(2);
    }
    let seeds = targets::corpus(&args.target);
    if seeds.is_empty() {
        eprintln!("tress-fuzz: no seed files for {}", args.target);
        std::process::exit(2);
    }
    let json = matches!(args.target.as_str(), "graph" | "scene" | "params");
    // Mutants come from accepted inputs (the seeds that load, then accepted mutants), so a
    // run explores past the parsers; the bad seeds are still run once each.
    let mut pool: Vec<Vec<u8>> = Vec::new();
    let mut rng = Rng::new(args.seed);
    let current = args.out.join(format!("current-{}", args.target));
    let work = args.out.join(format!("work-{}", args.target));
    let _ = std::fs::create_dir_all(&work);
    let deadline = Instant::now() + Duration::from_secs_f64(args.seconds);
    let (mut cases, mut accepted, mut refused) = (0u64, 0u64, 0u64);
    let mut found: BTreeSet<String> = BTreeSet::new();
    let mut slowest = Duration::ZERO;
    let start = Instant::now();
    while Instant::now() < deadline {
        // The seeds themselves first, then mutants of the pool.
        let mut data = if (cases as usize) < seeds.len() {
            seeds[cases as usize].clone()
        } else {
            let parents = if pool.is_empty() { &seeds } else { &pool };
            let mut d = rng.pick(parents).clone();
            let other = rng.pick(parents).clone();
            for _ in 0..1 + rng.below(4) {
                if json && !rng.one_in(5) {
                    if let Some(m) = mutate::json(&mut rng, &d) {
                        d = m;
                        continue;
                    }
                }
                mutate::bytes(&mut rng, &mut d, &other);
            }
            d.truncate(MAX_CASE_BYTES);
            d
        };
        if args.target == "csv" && rng.one_in(64) {
            // Long lines: the reader must stay linear.
            let line = if rng.one_in(2) {
                ",".repeat(1 << 18)
            } else {
                "1,".repeat(1 << 17)
            };
            data.extend_from_slice(line.as_bytes());
        }
        let _ = std::fs::write(&current, &data);
        let t0 = Instant::now();
        let outcome = if args.target == "csv" {
            let tress = args.tress.as_ref().expect("checked in parse_args");
            targets::csv_case(tress, &work, &data, cases)
        } else {
            match std::panic::catch_unwind(|| targets::run(&args.target, &data, cases)) {
                Ok(o) => o,
                Err(_) => Outcome::Finding(
                    PANIC
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .take()
                        .unwrap_or_else(|| "panic".into()),
                ),
            }
        };
        let took = t0.elapsed();
        slowest = slowest.max(took);
        let outcome = match outcome {
            Outcome::Finding(f) => Outcome::Finding(f),
            // The csv target's child processes include process start-up.
            _ if took > SLOW && args.target != "csv" => {
                Outcome::Finding(format!("slow: {:.2} s", took.as_secs_f64()))
            }
            o => o,
        };
        cases += 1;
        match outcome {
            Outcome::Accepted => {
                accepted += 1;
                if pool.len() < POOL {
                    pool.push(data);
                } else {
                    let i = rng.below(POOL);
                    pool[i] = data;
                }
            }
            Outcome::Refused => {
                refused += 1;
                // Some refused mutants are kept too: near-misses are good parents.
                if rng.one_in(16) && pool.len() < POOL {
                    pool.push(data);
                }
            }
            Outcome::Finding(what) => {
                let key = what.lines().next().unwrap_or("").to_string();
                if found.insert(key.clone()) {
                    let file =
                        args.out
                            .join(format!("{}-finding-{}.bin", args.target, found.len()));
                    let _ = std::fs::write(&file, &data);
                    eprintln!(
                        "FINDING [{}] {what}\n  saved as {}",
                        args.target,
                        file.display()
                    );
                }
            }
        }
    }
    let _ = std::fs::remove_file(&current);
    let _ = std::fs::remove_dir_all(&work);
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{}: {cases} cases in {secs:.0} s ({:.0}/s): {accepted} accepted, {refused} refused, {} \
         findings; slowest case {:.3} s",
        args.target,
        cases as f64 / secs.max(1e-9),
        found.len(),
        slowest.as_secs_f64()
    );
    std::process::exit(if found.is_empty() { 0 } else { 1 });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every seed, and every case a past run found (kept under `regressions/<target>/`), is
    /// accepted or refused — none is a finding any more.
    #[test]
    fn seeds_and_past_findings_pass() {
        for target in ["graph", "hair", "scene", "params"] {
            let mut cases = targets::corpus(target);
            assert!(!cases.is_empty(), "{target} has seeds");
            let dir = targets::root()
                .join("crates/tress-fuzz/regressions")
                .join(target);
            if let Ok(entries) = std::fs::read_dir(&dir) {
                for e in entries.flatten() {
                    cases.push(std::fs::read(e.path()).unwrap());
                }
            }
            for (i, c) in cases.iter().enumerate() {
                if let Outcome::Finding(f) = targets::run(target, c, i as u64 * 16) {
                    panic!("{target} case {i}: {f}");
                }
            }
        }
    }

    #[test]
    fn mutations_are_reproducible_from_the_seed() {
        let seed = targets::corpus("graph").remove(0);
        let run = |s: u64| {
            let mut rng = Rng::new(s);
            let mut d = seed.clone();
            for _ in 0..20 {
                mutate::bytes(&mut rng, &mut d, &seed);
            }
            d
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        assert_ne!(run(7), seed);
    }
}
