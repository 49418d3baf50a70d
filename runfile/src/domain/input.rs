//! Bad input, and the checks of output paths every operation that writes a file makes.

use std::path::{Path, PathBuf};

/// An input error: bad flags, config file or output path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// An [`InputError`] with message `msg`.
pub fn err<T>(msg: impl Into<String>) -> Result<T, InputError> {
    Err(InputError(msg.into()))
}

/// Checks that `out` can be created: its directory exists and is writable, and it does not
/// exist unless `force`.
pub fn check_output(out: &Path, force: bool) -> Result<(), InputError> {
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return err(format!(
            "--out {}: directory {} does not exist (create it first)",
            out.display(),
            dir.display()
        ));
    }
    if out.is_dir() {
        return err(format!(
            "--out {} is a directory, not a file",
            out.display()
        ));
    }
    if out.exists() && !force {
        return err(format!(
            "--out {} exists; choose another path or pass --force to overwrite it",
            out.display()
        ));
    }
    check_writable(&dir, &format!("--out {}", out.display()))
}

/// Whether a file can be created in `dir` (a probe file, removed at once); the error names
/// `what` (the flag or file that needs it) and the OS's reason.
pub fn check_writable(dir: &Path, what: &str) -> Result<(), InputError> {
    let probe = dir.join(format!(".granular-write-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => err(format!(
            "{what}: directory {} is not writable ({e})",
            dir.display()
        )),
    }
}

/// Checks that `dir`, the `--out` of an operation that writes several files, is an existing
/// directory: a file there, or nothing, is refused with what to do.
pub fn check_output_dir(dir: &Path) -> Result<(), InputError> {
    if dir.is_dir() {
        return Ok(());
    }
    if dir.exists() {
        return err(format!(
            "--out {} is a file, not a directory: --out names the directory the files are \
             written into (give a directory, or create one with `mkdir`)",
            dir.display()
        ));
    }
    err(format!(
        "--out {}: no such directory (create it first, e.g. `mkdir -p {}`)",
        dir.display(),
        dir.display()
    ))
}

/// UTC time as `YYYYmmddTHHMMSSZ` (for default file names), from the system clock.
pub fn utc_stamp(unix_secs: u64) -> String {
    let days = (unix_secs / 86_400) as i64;
    let secs = unix_secs % 86_400;
    // civil-from-days (Howard Hinnant's algorithm)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// UTC time of `unix_ns` nanoseconds since the epoch in ISO 8601 with milliseconds,
/// `YYYY-mm-ddTHH:MM:SS.sssZ`.
pub fn utc_iso(unix_ns: u64) -> String {
    let s = utc_stamp(unix_ns / 1_000_000_000);
    format!(
        "{}-{}-{}T{}:{}:{}.{:03}Z",
        &s[0..4],
        &s[4..6],
        &s[6..8],
        &s[9..11],
        &s[11..13],
        &s[13..15],
        unix_ns / 1_000_000 % 1000
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times_have_dashes_colons_and_milliseconds() {
        assert_eq!(utc_iso(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(
            utc_iso((1_796_083_200 + 3661) * 1_000_000_000 + 250_000_000),
            "2026-12-01T01:01:01.250Z"
        );
    }

    #[test]
    fn utc_stamp_matches_known_dates() {
        assert_eq!(utc_stamp(0), "19700101T000000Z");
        assert_eq!(utc_stamp(951_782_400), "20000229T000000Z");
        assert_eq!(utc_stamp(1_796_083_200 + 3661), "20261201T010101Z");
    }
}
