//! Units: dimensions, the parser of unit strings used by model files
//! (`unit = "kN/m"`) and by the command line (`--set k=500kN/m`,
//! `--speed 60mph`), and the quantities the command line takes.
//!
//! One table of unit names lives in `units/parse.rs`; every conversion to SI in
//! the project goes through [`parse_unit`] or [`parse_quantity`].

mod dimension;
mod parse;

pub use dimension::Dimension;
pub use parse::{parse_dimensioned, parse_quantity, parse_unit, split_number, Unit};

/// Parses a speed with an explicit unit of speed, `30km/h`, `8.33m/s`,
/// `60mph` or `30kmph`, into m/s. A bare number is refused: a speed without
/// a unit is ambiguous.
pub fn parse_speed(s: &str) -> Result<f64, String> {
    parse_dimensioned(s, Dimension::SPEED, "speed", "'30km/h', '8.33m/s' or '60mph'")
}

/// Parses a length with an explicit unit of length, `1435mm`, `1.435m`,
/// `14 mm` or `2km`, into m. A bare number is refused: mm and m differ by 1000.
pub fn parse_length(s: &str) -> Result<f64, String> {
    parse_dimensioned(s, Dimension::LENGTH, "length", "'1435mm', '1.435m' or '2km'")
}

/// Parses a quantity of dimension `want` (named `what` in messages) into
/// SI: a number with any unit of that dimension (`2mm`, `5kN/mm`), or a
/// bare number in SI units, for options that took bare SI numbers before
/// units existed.
pub fn parse_si(s: &str, want: Dimension, what: &str) -> Result<f64, String> {
    let (v, u) = parse_quantity(s).map_err(|e| format!("{what} {e}"))?;
    match u {
        Some(u) if u.dimension != want => Err(format!(
            "{what} '{s}' has dimension {} but a {what} needs {want} (a bare number is in SI units)",
            u.dimension
        )),
        _ => Ok(v),
    }
}

/// Parses a frequency into Hz: a bare number is in Hz (frequency options
/// took bare numbers before units existed), or a number with a unit of
/// frequency (`50Hz`, `0.5kHz`, `1/s`).
pub fn parse_frequency(s: &str) -> Result<f64, String> {
    parse_si(s, Dimension::FREQUENCY, "frequency")
}

/// Parses a slope written `1:40`, `1/40` or as a plain ratio `0.025` (`0`
/// for none) into the ratio (the tangent of the angle).
pub fn parse_ratio(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let bad = || format!("'{s}' is not a slope: write e.g. '1:40', '1/40' or '0.025'");
    let x = if let Some((a, b)) = t.split_once([':', '/']) {
        let (a, b): (f64, f64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if b == 0.0 {
            return Err(bad());
        }
        a / b
    } else {
        t.parse::<f64>().map_err(|_| bad())?
    };
    if !x.is_finite() {
        return Err(bad());
    }
    Ok(x)
}

/// Parses `START:STOP:STEP` with one unit at the end (`20:400:5km/h`), or a
/// comma-separated list (`30km/h,60km/h`), into speeds in m/s. The grid
/// includes STOP when it falls on a step (to 1e-9 relative).
pub fn parse_speed_range(s: &str) -> Result<Vec<f64>, String> {
    parse_range(s, Dimension::SPEED, "speed", "'20:400:5km/h'", parse_speed)
}

/// Parses `START:STOP:STEP` with one unit at the end (`1:6:0.5mm`), or a
/// comma-separated list (`1mm,2mm,3mm`), into lengths in m, as
/// [`parse_speed_range`] does speeds.
pub fn parse_length_range(s: &str) -> Result<Vec<f64>, String> {
    parse_range(s, Dimension::LENGTH, "length", "'1:6:0.5mm'", parse_length)
}

fn parse_range(
    s: &str,
    want: Dimension,
    what: &str,
    example: &str,
    one: fn(&str) -> Result<f64, String>,
) -> Result<Vec<f64>, String> {
    let t = s.trim();
    if t.contains(':') {
        let parts: Vec<&str> = t.split(':').collect();
        if parts.len() != 3 {
            return Err(format!("{what} range '{s}' must be START:STOP:STEP followed by a unit"));
        }
        let (step, unit) = split_number(parts[2]).map_err(|e| format!("{what} range '{s}': {e}"))?;
        if unit.is_empty() {
            return Err(format!("{what} range '{s}' needs a unit at the end, e.g. {example}"));
        }
        let factor = parse_dimensioned(&format!("1{unit}"), want, what, example)
            .map_err(|e| format!("{what} range '{s}': {e}"))?;
        let num = |p: &str| p.trim().parse::<f64>().map_err(|_| format!("{what} range '{s}': '{p}' is not a number"));
        let (a, b) = (num(parts[0])?, num(parts[1])?);
        if !(step > 0.0 && step.is_finite() && a.is_finite() && b.is_finite()) {
            return Err(format!("{what} range '{s}': the step must be positive and all values finite"));
        }
        if b < a {
            return Err(format!("{what} range '{s}' is empty: STOP {b} < START {a}"));
        }
        let n = ((b - a) / step * (1.0 + 1e-9)).floor() as usize;
        if n > 100_000 {
            return Err(format!("{what} range '{s}' has more than 100000 points"));
        }
        return Ok((0..=n).map(|i| (a + i as f64 * step) * factor).collect());
    }
    t.split(',').map(one).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_need_units() {
        assert!((parse_speed("30km/h").unwrap_or(0.0) - 30.0 / 3.6).abs() < 1e-12);
        assert_eq!(parse_speed("8.33m/s"), Ok(8.33));
        assert!(parse_speed("30").unwrap_err().contains("needs a unit"));
        assert!(parse_speed("fastkm/h").is_err());
        assert!((parse_speed("60mph").unwrap_or(0.0) - 60.0 * 0.44704).abs() < 1e-12);
        assert!((parse_speed("30kmph").unwrap_or(0.0) - 30.0 / 3.6).abs() < 1e-12);
        assert!(parse_speed("30kg").unwrap_err().contains("needs m/s"));
        assert_eq!(parse_frequency("50Hz"), Ok(50.0));
        assert_eq!(parse_frequency("50"), Ok(50.0));
        assert_eq!(parse_frequency("0.5kHz"), Ok(500.0));
        assert!(parse_frequency("50m").unwrap_err().contains("needs 1/s"));
        assert_eq!(parse_si("2mm", Dimension::LENGTH, "clearance"), Ok(0.002));
        assert_eq!(parse_si("0.002", Dimension::LENGTH, "clearance"), Ok(0.002));
    }

    #[test]
    fn lengths_need_units_and_slopes_parse() {
        assert_eq!(parse_length("1435mm"), Ok(1.435));
        assert_eq!(parse_length("1.435 m"), Ok(1.435));
        assert!(parse_length("1435").unwrap_err().contains("needs a unit"));
        assert!(parse_length("xmm").is_err());
        assert_eq!(parse_length("2km"), Ok(2000.0));
        assert!((parse_length("143.5cm").unwrap_or(0.0) - 1.435).abs() < 1e-15);
        assert_eq!(parse_ratio("1:40"), Ok(0.025));
        assert_eq!(parse_ratio("1/20"), Ok(0.05));
        assert_eq!(parse_ratio("0"), Ok(0.0));
        assert!(parse_ratio("1:0").is_err() && parse_ratio("steep").is_err());
    }

    #[test]
    fn ranges_include_the_end() {
        let v = parse_speed_range("10:120:10km/h").unwrap_or_default();
        assert_eq!(v.len(), 12);
        assert!((v[11] - 120.0 / 3.6).abs() < 1e-12);
        assert!(parse_speed_range("120:10:10km/h").unwrap_err().contains("empty"));
        assert!(parse_speed_range("10:120:0km/h").is_err());
        let m = parse_speed_range("10:60:10mph").unwrap_or_default();
        assert!(m.len() == 6 && (m[5] - 60.0 * 0.44704).abs() < 1e-12);
        assert!(parse_speed_range("10:60:10").unwrap_err().contains("needs a unit"));
        assert!(parse_speed_range("10:60:10kg").is_err());
    }
}
