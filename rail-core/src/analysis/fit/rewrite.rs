//! The model file rewritten with fitted values: each updated parameter's
//! `value` and `source` are replaced in place, at the byte spans the TOML
//! parser reports, so every other byte of the file (comments, layout,
//! order, the other parameters) stays as it was.
//!
//! A parameter written as a table, `k = { value = 1.2, unit = "kN/m",
//! source = "..." }`, gets its new value in its own unit (`kN/m`) and a new
//! `source` (added before the closing brace when it had none); one written
//! in short form, `k = 1.2` or `k = "2*a"`, becomes `k = { value = ...,
//! source = "..." }` (a short-form value has no unit: SI). A varied
//! parameter that was an expression becomes the fitted number, as
//! `--set` makes it; the new source says what it was.

use indexmap::IndexMap;
use serde::Deserialize;
use toml::Spanned;

/// One parameter to rewrite.
#[derive(Clone, Debug, PartialEq)]
pub struct Update {
    /// The parameter's name in `[parameters]`.
    pub name: String,
    /// The new value [SI].
    pub value_si: f64,
    /// The new `source` text (plain; escaped here).
    pub source: String,
}

#[derive(Deserialize)]
struct Doc {
    #[serde(default)]
    parameters: IndexMap<Spanned<String>, Spanned<toml::Value>>,
}

#[derive(Deserialize)]
struct Inner {
    x: IndexMap<Spanned<String>, Spanned<toml::Value>>,
}

/// A number for a model file: 9 significant digits (a relative rounding of
/// at most 5e-10, below any interval a fit gives), plain when that is short.
pub fn number(x: f64) -> String {
    let r: f64 = format!("{x:.8e}").parse().unwrap_or(x);
    let a = r.abs();
    if r == 0.0 || (1e-4..1e9).contains(&a) {
        let s = format!("{r}");
        if s.contains('.') || s.contains('e') {
            s
        } else {
            format!("{s}.0")
        }
    } else {
        format!("{r:e}")
    }
}

/// A TOML basic string (`"..."`) with the escapes the format needs.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `text` (a model file named `file` in messages) with every update
/// applied (module documentation). The unit of each parameter comes from
/// its `unit` key in the file.
pub fn rewrite(text: &str, file: &str, updates: &[Update]) -> Result<String, String> {
    let doc: Doc = toml::from_str(text).map_err(|e| format!("{file}: {}", e.message().trim()))?;
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for u in updates {
        let Some((_, v)) = doc.parameters.iter().find(|(k, _)| k.get_ref() == &u.name) else {
            return Err(format!(
                "{file}: parameter '{}' is not in this file's [parameters] (it may come from an included vehicle: update that file)",
                u.name
            ));
        };
        let span = v.span();
        let slice = &text[span.clone()];
        if !slice.trim_start().starts_with('{') {
            if !matches!(v.get_ref(), toml::Value::Float(_) | toml::Value::Integer(_) | toml::Value::String(_)) {
                return Err(format!("{file}: parameter '{}' is neither a value nor an inline table", u.name));
            }
            edits.push((span, format!("{{ value = {}, source = {} }}", number(u.value_si), quoted(&u.source))));
            continue;
        }
        // An inline table: its keys' spans from a parse of the table alone.
        let inner: Inner = toml::from_str(&format!("x = {slice}"))
            .map_err(|e| format!("{file}: parameter '{}': {}", u.name, e.message().trim()))?;
        let base = span.start as isize - 4;
        let at = |r: std::ops::Range<usize>| (r.start as isize + base) as usize..(r.end as isize + base) as usize;
        let factor = match inner.x.iter().find(|(k, _)| k.get_ref() == "unit").map(|(_, v)| v.get_ref()) {
            Some(toml::Value::String(unit)) => {
                crate::units::parse_unit(unit).map_err(|e| format!("{file}: parameter '{}': unit: {e}", u.name))?.factor
            }
            _ => 1.0,
        };
        let value = inner
            .x
            .iter()
            .find(|(k, _)| k.get_ref() == "value")
            .ok_or_else(|| format!("{file}: parameter '{}' has no `value`", u.name))?;
        edits.push((at(value.1.span()), number(u.value_si / factor)));
        match inner.x.iter().find(|(k, _)| k.get_ref() == "source") {
            Some((_, s)) => edits.push((at(s.span()), quoted(&u.source))),
            None => {
                let close =
                    span.start + slice.rfind('}').ok_or_else(|| format!("{file}: '{}': no closing brace", u.name))?;
                let end = text[..close].trim_end().len();
                edits.push((end..end, format!(", source = {}", quoted(&u.source))));
            }
        }
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0.start));
    let mut out = text.to_string();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const M: &str = r#"# a comment that stays
[model]
name = "s"

[parameters]
k = { value = 500, unit = "kN/m", source = "catalogue" }   # trailing comment
a = 2
b = { value = "a*3", unit = "m" }
c = "a + 1"

[[body]]
name = "x"
"#;

    #[test]
    fn edits_values_in_place_and_keeps_the_rest() {
        let ups = [
            Update { name: "k".into(), value_si: 612_345.678_9, source: "fit \"x\"".into() },
            Update { name: "b".into(), value_si: 0.25, source: "fit".into() },
            Update { name: "c".into(), value_si: 4.5, source: "fit c".into() },
        ];
        let out = rewrite(M, "s.toml", &ups).expect("rewrites");
        let want = M
            .replace(
                r#"k = { value = 500, unit = "kN/m", source = "catalogue" }"#,
                r#"k = { value = 612.345679, unit = "kN/m", source = "fit \"x\"" }"#,
            )
            .replace(r#"b = { value = "a*3", unit = "m" }"#, r#"b = { value = 0.25, unit = "m", source = "fit" }"#)
            .replace(r#"c = "a + 1""#, r#"c = { value = 4.5, source = "fit c" }"#);
        assert_eq!(out, want);
        let e = rewrite(M, "s.toml", &[Update { name: "zz".into(), value_si: 1.0, source: String::new() }]);
        assert!(e.unwrap_err().contains("'zz' is not in this file"));
    }

    #[test]
    fn numbers_round_to_nine_digits() {
        assert_eq!(number(612_345.678_912_3), "612345.679");
        assert_eq!(number(2.1e11), "2.1e11");
        assert_eq!(number(3.0), "3.0");
        assert_eq!(number(-1.234_567_891_23e-6), "-1.23456789e-6");
        assert_eq!(number(0.0), "0.0");
    }
}
