//! JSON text of a result: `serde_json` of the same value the other views
//! render, laid out for reading and for size: one key per line in objects,
//! arrays on one line (a 10,000-number array is one line, not 10,000), and
//! numbers in their shortest round-trip form (serde_json's `ryu`).

use serde::Serialize;
use std::io::{self, Write};

/// The layout of [`to_writer`] (module documentation).
#[derive(Default)]
pub struct Layout {
    depth: usize,
    /// Per open object: whether it has a key yet.
    keyed: Vec<bool>,
}

impl serde_json::ser::Formatter for Layout {
    fn begin_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b"[")
    }
    fn end_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b"]")
    }
    fn begin_array_value<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        if first {
            Ok(())
        } else {
            w.write_all(b",")
        }
    }
    fn end_array_value<W: ?Sized + Write>(&mut self, _: &mut W) -> io::Result<()> {
        Ok(())
    }
    fn begin_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.depth += 1;
        self.keyed.push(false);
        w.write_all(b"{")
    }
    fn end_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.depth -= 1;
        if self.keyed.pop().unwrap_or(false) {
            w.write_all(b"\n")?;
            indent(w, self.depth)?;
        }
        w.write_all(b"}")
    }
    fn begin_object_key<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        if let Some(k) = self.keyed.last_mut() {
            *k = true;
        }
        w.write_all(if first { b"\n" } else { b",\n" })?;
        indent(w, self.depth)
    }
    fn begin_object_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b": ")
    }
}

fn indent<W: ?Sized + Write>(w: &mut W, depth: usize) -> io::Result<()> {
    for _ in 0..depth {
        w.write_all(b"  ")?;
    }
    Ok(())
}

/// Writes `value` as JSON in the [`Layout`] to `w`, with a final newline.
pub fn to_writer<W: Write, T: Serialize + ?Sized>(w: W, value: &T) -> Result<(), serde_json::Error> {
    let mut ser = serde_json::Serializer::with_formatter(w, Layout::default());
    value.serialize(&mut ser)?;
    ser.into_inner().write_all(b"\n").map_err(serde_json::Error::io)
}

/// The JSON text of `value` ([`to_writer`]).
pub fn to_string<T: Serialize + ?Sized>(value: &T) -> Result<String, serde_json::Error> {
    let mut out = Vec::new();
    to_writer(&mut out, value)?;
    String::from_utf8(out).map_err(|e| serde_json::Error::io(io::Error::new(io::ErrorKind::InvalidData, e)))
}

/// Prints `value` as JSON on standard output through a buffer.
pub fn print<T: Serialize + ?Sized>(value: &T) -> Result<(), serde_json::Error> {
    let out = io::stdout();
    let mut w = io::BufWriter::new(out.lock());
    to_writer(&mut w, value)?;
    w.flush().map_err(serde_json::Error::io)
}

#[cfg(test)]
mod tests {
    #[test]
    fn objects_pretty_arrays_inline_and_it_parses_back() {
        let v = serde_json::json!({"a": [1.0, 2.5, [3, 4]], "b": {"c": "x", "d": []}, "e": [{"f": 1}], "g": {}});
        let s = super::to_string(&v).expect("json");
        assert_eq!(s, "{\n  \"a\": [1.0,2.5,[3,4]],\n  \"b\": {\n    \"c\": \"x\",\n    \"d\": []\n  },\n  \"e\": [{\n    \"f\": 1\n  }],\n  \"g\": {}\n}\n");
        let back: serde_json::Value = serde_json::from_str(&s).expect("parses");
        assert_eq!(back, v);
    }
}
