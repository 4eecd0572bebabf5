//! How much memory this process may still allocate, and sizes in readable units.

use std::path::Path;

/// The memory this process can still use, in bytes: the smallest of the
/// cgroup's remaining allowance (v2 `memory.max − memory.current`, or v1
/// `memory.limit_in_bytes − memory.usage_in_bytes`) and the system's
/// `MemAvailable`, with what it is (for messages). `None` when none of these
/// can be read (not Linux, or `/proc` and `/sys` are not mounted).
#[must_use]
pub fn available_memory() -> Option<(u64, &'static str)> {
    let mut best: Option<(u64, &'static str)> = None;
    let mut consider = |bytes: Option<u64>, what: &'static str| {
        if let Some(b) = bytes {
            if best.is_none_or(|(m, _)| b < m) {
                best = Some((b, what));
            }
        }
    };
    consider(mem_available(), "the memory available (MemAvailable)");
    consider(
        cgroup_v2_room(),
        "the room left under the cgroup's memory.max",
    );
    consider(
        cgroup_v1_room(),
        "the room left under the cgroup's memory limit",
    );
    best
}

fn read_number(path: &Path) -> Option<u64> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line
        .trim_start_matches("MemAvailable:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kib.checked_mul(1024)
}

/// The cgroup path of this process for a controller (`""` for v2).
fn cgroup_path(controller: &str) -> Option<String> {
    let text = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    text.lines().find_map(|line| {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let matches = if controller.is_empty() {
            controllers.is_empty()
        } else {
            controllers.split(',').any(|c| c == controller)
        };
        matches.then(|| path.to_string())
    })
}

/// `limit − usage` of the innermost cgroup below `root` along `path` that
/// has a limit (`max` and absent files mean none); limits of every level
/// on the way count.
fn cgroup_room(root: &Path, path: &str, limit_file: &str, usage_file: &str) -> Option<u64> {
    let mut room: Option<u64> = None;
    let mut dir = root.to_path_buf();
    let levels = std::iter::once("").chain(path.split('/').filter(|s| !s.is_empty()));
    for level in levels {
        if !level.is_empty() {
            dir.push(level);
        }
        let Some(limit) = read_number(&dir.join(limit_file)) else {
            continue;
        };
        // cgroup v1 writes "no limit" as a huge number.
        if limit >= 1 << 60 {
            continue;
        }
        let used = read_number(&dir.join(usage_file)).unwrap_or(0);
        let here = limit.saturating_sub(used);
        room = Some(room.map_or(here, |r| r.min(here)));
    }
    room
}

fn cgroup_v2_room() -> Option<u64> {
    let path = cgroup_path("")?;
    cgroup_room(
        Path::new("/sys/fs/cgroup"),
        &path,
        "memory.max",
        "memory.current",
    )
}

fn cgroup_v1_room() -> Option<u64> {
    let path = cgroup_path("memory")?;
    cgroup_room(
        Path::new("/sys/fs/cgroup/memory"),
        &path,
        "memory.limit_in_bytes",
        "memory.usage_in_bytes",
    )
}

pub use sdfray_shape::files::human_bytes;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_in_binary_units() {
        assert_eq!(human_bytes(0), "0 bytes");
        assert_eq!(human_bytes(1023), "1023 bytes");
        assert_eq!(human_bytes(1536), "1.5 KiB");
        assert_eq!(human_bytes(16 << 30), "16.0 GiB");
        assert_eq!(human_bytes(u64::MAX), "more than 16 EiB");
    }

    #[test]
    fn cgroup_limits_are_read_along_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let inner = dir.path().join("a/b");
        std::fs::create_dir_all(&inner).unwrap();
        std::fs::write(dir.path().join("a/memory.max"), "1000\n").unwrap();
        std::fs::write(dir.path().join("a/memory.current"), "300\n").unwrap();
        std::fs::write(inner.join("memory.max"), "max\n").unwrap();
        std::fs::write(inner.join("memory.current"), "100\n").unwrap();
        let room = cgroup_room(dir.path(), "/a/b", "memory.max", "memory.current");
        assert_eq!(room, Some(700));
        assert_eq!(
            cgroup_room(dir.path(), "/a/b", "absent", "memory.current"),
            None
        );
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn linux_reports_some_available_memory() {
        let (bytes, what) = available_memory().expect("/proc/meminfo is readable");
        assert!(bytes > 0, "{what}");
    }
}
