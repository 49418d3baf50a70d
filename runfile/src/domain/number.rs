//! Checked numbers: decimals or fractions that keep their text for labels, and the parsers of
//! numbers with a range (each error message names the allowed range).

/// A number typed as a decimal or a fraction, keeping its text for labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Number {
    /// As typed (`3/7`).
    pub text: String,
    /// Its value.
    pub value: f64,
}

/// Parses a decimal or `p/q` fraction; refuses NaN and infinities.
pub fn finite_number(s: &str) -> Result<Number, String> {
    let t = s.trim();
    let value = if let Some((p, q)) = t.split_once('/') {
        let p: f64 = p
            .trim()
            .parse()
            .map_err(|_| format!("'{s}' is not a number or fraction"))?;
        let q: f64 = q
            .trim()
            .parse()
            .map_err(|_| format!("'{s}' is not a number or fraction"))?;
        if q == 0.0 {
            return Err(format!("'{s}': division by zero"));
        }
        p / q
    } else {
        t.parse::<f64>()
            .map_err(|_| format!("'{s}' is not a number"))?
    };
    if !value.is_finite() {
        return Err(format!(
            "'{s}' is not finite (NaN and infinities are not allowed)"
        ));
    }
    Ok(Number {
        text: t.to_string(),
        value,
    })
}

/// A finite number > 0.
pub fn positive_number(s: &str) -> Result<Number, String> {
    let n = finite_number(s)?;
    if n.value > 0.0 {
        Ok(n)
    } else {
        Err(format!("{s} is not > 0 (allowed: finite numbers > 0)"))
    }
}

/// A finite number in (0, 1).
pub fn unit_interval_number(s: &str) -> Result<Number, String> {
    let n = finite_number(s)?;
    if n.value > 0.0 && n.value < 1.0 {
        Ok(n)
    } else {
        Err(format!("{s} is outside the allowed range (0, 1)"))
    }
}

/// An integer ≥ 1 (u32).
pub fn positive_u32(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(0) => Err("0 is not allowed (allowed: integers ≥ 1)".into()),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("'{s}' is not an integer in 1..={}", u32::MAX)),
    }
}

/// An integer ≥ 1 (u64).
pub fn positive_u64(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(0) => Err("0 is not allowed (allowed: integers ≥ 1)".into()),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("'{s}' is not an integer in 1..={}", u64::MAX)),
    }
}
