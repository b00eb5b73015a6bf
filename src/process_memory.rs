//! This process's memory as the kernel reports it (Linux `/proc/self/status`; `None` elsewhere),
//! for the benchmark figures and the soak lines.

/// A `kB` field of `/proc/self/status` (`VmRSS`, `VmHWM`, …), KiB.
fn status_kib(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()
}

/// Resident memory now (`VmRSS`), KiB.
pub fn resident_kib() -> Option<u64> {
    status_kib("VmRSS")
}

/// Peak resident memory so far (`VmHWM`), KiB.
pub fn peak_kib() -> Option<u64> {
    status_kib("VmHWM")
}

/// Resident memory now, MB (MiB).
pub fn resident_mb() -> Option<f64> {
    resident_kib().map(|k| k as f64 / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_fields_on_linux() {
        if cfg!(target_os = "linux") {
            let (now, peak) = (resident_kib().unwrap(), peak_kib().unwrap());
            assert!(now > 0 && peak >= now, "{now} {peak}");
        }
    }
}
