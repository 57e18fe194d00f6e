//! Memory before allocation: `render` and `hair generate` estimate their peak memory from the
//! counts they were given (strands × points, image size) and refuse, with the estimate, a job
//! over `--max-memory` instead of dying in an allocation 55 s in.

use crate::error::{CliError, CliResult};

/// Peak bytes per point of a procedural groom while it is generated and written (measured:
/// 460 MB for 9.6 million points, the points, radii, tangents and the encoded file).
pub const GROOM_BYTES_PER_POINT: u64 = 48;

/// Parses a memory size: bytes, or a number with K, M, G or T (powers of 1024; `B`/`iB`
/// optional): `512M`, `8G`, `1.5GiB`.
pub fn parse_memory(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let lower = t.to_ascii_lowercase();
    let lower = lower
        .strip_suffix("ib")
        .or_else(|| lower.strip_suffix('b'))
        .unwrap_or(&lower);
    let (num, scale) = match lower.chars().last() {
        Some('k') => (&lower[..lower.len() - 1], 1u64 << 10),
        Some('m') => (&lower[..lower.len() - 1], 1 << 20),
        Some('g') => (&lower[..lower.len() - 1], 1 << 30),
        Some('t') => (&lower[..lower.len() - 1], 1 << 40),
        _ => (lower, 1),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a memory size (e.g. 8G, 512M)"))?;
    if !(v.is_finite() && v > 0.0 && v * (scale as f64) < 1.8e19) {
        return Err(format!("`{s}`: the size must be positive"));
    }
    Ok((v * scale as f64) as u64)
}

/// The memory a job may use unless `--max-memory` says otherwise: the machine's physical
/// memory (Linux `/proc/meminfo`), or 8 GiB where that cannot be read.
pub fn default_limit_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kb * 1024)
        })
        .unwrap_or(8 << 30)
}

/// Refuses a job whose estimate is over the limit; `what` describes the job in the message.
pub fn check(estimate_bytes: u64, max_memory: Option<u64>, what: &str) -> CliResult {
    let (limit, given) = match max_memory {
        Some(m) => (m, true),
        None => (default_limit_bytes(), false),
    };
    if estimate_bytes > limit {
        return Err(CliError::new(format!(
            "{what} needs about {} of memory (estimated before allocating), over the limit of {} \
             ({}); pass --max-memory {} (or more) to run it anyway",
            tress_io::human_bytes(estimate_bytes),
            tress_io::human_bytes(limit),
            if given {
                "--max-memory"
            } else {
                "this machine's memory"
            },
            ceil_gib(estimate_bytes)
        )));
    }
    Ok(())
}

/// A size rounded up to whole GiB, as `--max-memory` takes it.
fn ceil_gib(bytes: u64) -> String {
    format!("{}G", bytes.div_ceil(1 << 30).max(1))
}

/// The peak memory of generating `points` points of a procedural groom, bytes.
pub fn groom_bytes(points: u64) -> u64 {
    (32 << 20) + points.saturating_mul(GROOM_BYTES_PER_POINT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_memory("512M"), Ok(512 << 20));
        assert_eq!(parse_memory("8G"), Ok(8 << 30));
        assert_eq!(parse_memory("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_memory("4096"), Ok(4096));
        assert!(parse_memory("-1G").is_err());
        assert!(parse_memory("lots").is_err());
    }

    #[test]
    fn refusal_names_the_estimate_and_the_flag() {
        let e = check(28_800_000_000, Some(8 << 30), "hair generate").unwrap_err();
        assert!(e.message.contains("26.8 GiB"), "{}", e.message);
        assert!(e.message.contains("--max-memory 27G"), "{}", e.message);
        assert!(check(1 << 30, Some(8 << 30), "x").is_ok());
    }
}
