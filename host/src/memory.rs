//! What the machine can give a run, read before anything large is allocated: every input
//! that sets a size (a scenario's fills, a checkpoint's counts, a measured map's grid,
//! `meniscus bench`'s box) is estimated against it and refused past it, naming the key and
//! the estimate.
//!
//! Two figures: the memory a run keeps resident, against `MemAvailable` of `/proc/meminfo`;
//! and the memory it lends without touching (the pair lists' generous storage, resident
//! only as far as the lists fill it), against what the kernel will hand out at all (`MemTotal`
//! plus `SwapTotal`, the heuristic overcommit's bound). Where `/proc/meminfo` cannot be read
//! (not Linux) nothing is refused. `MENISCUS_MEMORY_LIMIT` (bytes) replaces both figures, for
//! tests and for a user who wants a run to stay below a bound of their own.

/// The environment variable that replaces the machine's figures (bytes).
pub const LIMIT_VAR: &str = "MENISCUS_MEMORY_LIMIT";

fn limit() -> Option<u64> {
    std::env::var(LIMIT_VAR).ok()?.trim().parse().ok()
}

fn meminfo(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The memory available to a new process, in bytes (`MemAvailable`), if known.
pub fn available() -> Option<u64> {
    limit().or_else(|| meminfo("MemAvailable:"))
}

/// The most the kernel will hand out, resident or not (`MemTotal + SwapTotal`), if known.
pub fn addressable() -> Option<u64> {
    limit().or_else(|| Some(meminfo("MemTotal:")? + meminfo("SwapTotal:").unwrap_or(0)))
}

/// Bytes in GiB, for messages.
pub fn gib(bytes: f64) -> f64 {
    bytes / (1u64 << 30) as f64
}

/// `None` if `resident` bytes fit in [`available`] and `resident + lent` in
/// [`addressable`]; else what is missing, as "about X GiB ..., more than the Y GiB ...".
pub fn shortfall(resident: f64, lent: f64) -> Option<String> {
    if let Some(a) = available() {
        if resident > a as f64 {
            return Some(format!(
                "about {:.1} GiB, more than the {:.1} GiB of memory available",
                gib(resident),
                gib(a as f64)
            ));
        }
    }
    if let Some(a) = addressable() {
        if resident + lent > a as f64 {
            return Some(format!(
                "about {:.1} GiB ({:.1} GiB of it lent to the pair lists), more than the {:.1} \
                 GiB of memory and swap of this machine",
                gib(resident + lent),
                gib(lent),
                gib(a as f64)
            ));
        }
    }
    None
}
