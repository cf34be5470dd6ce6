//! What fits this machine's memory: sizes that drive an allocation (tubes, sectors, voxels, records)
//! are checked against it before anything is allocated, so that an absurd value is refused in one line
//! naming its key instead of aborting the process.

/// Memory a run needs per sector, bytes: the 2,000-tube main job (24,000 sectors) resumed from its
/// checkpoint holds 192 MB, 8 KB per sector; twice that leaves room for the deposit's Rapier bodies
/// and a broken packing's contacts.
pub const BYTES_PER_SECTOR: u64 = 16 * 1024;

/// The memory assumed where /proc/meminfo cannot be read, bytes.
const ASSUMED_MEMORY: u64 = 8 << 30;

/// The memory this machine has available, bytes: `MemAvailable` of /proc/meminfo.
pub fn available() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
            let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kb * 1024)
        })
        .unwrap_or(ASSUMED_MEMORY)
}

/// Requires `count` `items` of `bytes_each` bytes each to fit the memory this machine has available;
/// the error names `name` (the key or flag that sets the count) and the largest count that fits.
pub fn fits(name: &str, count: u64, bytes_each: u64, items: &str) -> Result<(), String> {
    let memory = available();
    let largest = memory / bytes_each.max(1);
    if count <= largest {
        return Ok(());
    }
    let gb = |bytes: f64| bytes / 1e9;
    Err(format!(
        "{name}: {count} {items} need {:.3e} GB, more than the {:.1} GB this machine has available: at most {largest} fit",
        gb(count as f64 * bytes_each as f64),
        gb(memory as f64)
    ))
}
