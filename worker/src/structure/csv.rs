//! Packings as plain text: one disk per line, `x,y,d` (comma, semicolon, tab or spaces
//! between the fields). Blank lines and lines starting with `#` are skipped, and a first line
//! that is not numeric is taken as a header (e.g. `x,y,d`). Any other line that is not exactly
//! three finite numbers is refused with its line number.

use super::disk::Disk;
use super::error::StructureError;

/// Parses a packing.
pub fn parse_disks(text: &str) -> Result<Vec<Disk>, StructureError> {
    let mut disks = Vec::new();
    let mut seen_content = false;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let first = !seen_content;
        seen_content = true;
        let numbers: Vec<Result<f64, _>> = fields.iter().map(|f| f.parse::<f64>()).collect();
        if first && numbers.iter().all(Result::is_err) {
            continue; // header
        }
        let err = |reason: String| StructureError::Csv {
            line: k + 1,
            reason,
            text: raw.to_string(),
        };
        if fields.len() != 3 {
            return Err(err(format!(
                "expected 3 fields x,y,d, found {}",
                fields.len()
            )));
        }
        let mut v = [0.0; 3];
        for (i, n) in numbers.into_iter().enumerate() {
            let name = ["x", "y", "d"][i];
            v[i] = n.map_err(|_| err(format!("{name} = {:?} is not a number", fields[i])))?;
            if !v[i].is_finite() {
                return Err(err(format!("{name} = {} is not finite", fields[i])));
            }
        }
        if !(v[2] > 0.0) {
            return Err(err(format!("d = {} is not > 0", fields[2])));
        }
        disks.push(Disk {
            x: v[0],
            y: v[1],
            d: v[2],
        });
    }
    Ok(disks)
}

/// Writes disks as `x,y,d` lines with a header (values round-trip exactly).
pub fn write_disks(disks: &[Disk]) -> String {
    let mut s = String::from("x,y,d\n");
    for d in disks {
        s.push_str(&format!("{:?},{:?},{:?}\n", d.x, d.y, d.d));
    }
    s
}
