//! A minimal SVG document writer: sub-pixel coordinates (two decimals, so
//! lines are anti-aliased instead of stair-stepped), escaped text, and
//! nothing else. The plotting logic lives in [`super::plot`].

use std::fmt::Write as _;

/// Text anchor of [`Svg::text`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at the point.
    Start,
    /// Text centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

impl Anchor {
    fn word(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// A coordinate or length rounded to 0.01 px, without trailing zeros.
pub fn num(x: f64) -> String {
    let mut s = String::with_capacity(12);
    push_num(&mut s, x);
    s
}

/// Appends [`num`]`(x)` to `out`. The rounding is `round(100 x)` in
/// floating point, which can differ from the exact decimal rounding of
/// `format!("{x:.2}")` by 0.01 px where `100 x` lies within an ulp of a
/// half; `std`'s float formatting was a fifth of drawing a long history.
pub fn push_num(out: &mut String, x: f64) {
    let x = if x.is_finite() { x.clamp(-1e6, 1e6) } else { 0.0 };
    // |100 x| <= 1e8: exact in i64.
    let c = (x * 100.0).round() as i64;
    if c == 0 {
        out.push('0');
        return;
    }
    if c < 0 {
        out.push('-');
    }
    let a = c.unsigned_abs();
    let (int, frac) = (a / 100, a % 100);
    // Integer formatting is cheap; only std's float formatting was slow.
    let _ = write!(out, "{int}");
    if frac != 0 {
        out.push('.');
        out.push((b'0' + (frac / 10) as u8) as char);
        if frac % 10 != 0 {
            out.push((b'0' + (frac % 10) as u8) as char);
        }
    }
}

/// Escapes `&`, `<`, `>` and quotes for text content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document being written, `width` x `height` px.
#[derive(Clone, Debug)]
pub struct Svg {
    /// Width [px].
    pub width: f64,
    /// Height [px].
    pub height: f64,
    defs: String,
    body: String,
}

impl Svg {
    /// An empty document with a white background.
    pub fn new(width: f64, height: f64) -> Svg {
        let mut s = Svg { width, height, defs: String::new(), body: String::new() };
        s.rect(0.0, 0.0, width, height, r##"fill="#ffffff""##);
        s
    }

    /// Adds raw markup to `<defs>` (clip paths).
    pub fn def(&mut self, markup: &str) {
        self.defs.push_str(markup);
        self.defs.push('\n');
    }

    /// Adds raw markup to the body.
    pub fn raw(&mut self, markup: &str) {
        self.body.push_str(markup);
        self.body.push('\n');
    }

    /// A rectangle with extra attributes (`fill=...`, `id=...`).
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, attrs: &str) {
        let _ = writeln!(
            self.body,
            r#"<rect x="{}" y="{}" width="{}" height="{}" {attrs}/>"#,
            num(x),
            num(y),
            num(w.max(0.0)),
            num(h.max(0.0))
        );
    }

    /// A straight line.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), attrs: &str) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {attrs}/>"#,
            num(a.0),
            num(a.1),
            num(b.0),
            num(b.1)
        );
    }

    /// A polyline through `pts` (nothing when fewer than two points).
    pub fn polyline(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.len() < 2 {
            return;
        }
        let _ = writeln!(self.body, r#"<path d="{}" fill="none" {attrs}/>"#, path_data(pts, false));
    }

    /// A closed polygon through `pts`.
    pub fn polygon(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.len() < 3 {
            return;
        }
        let _ = writeln!(self.body, r#"<path d="{}" {attrs}/>"#, path_data(pts, true));
    }

    /// Text at (x, y) (baseline), `size` px; `rotate` in degrees about (x, y).
    // One call per label keeps the layout code readable; a struct of text
    // options would only rename these eight values.
    #[allow(clippy::too_many_arguments)]
    pub fn text(&mut self, x: f64, y: f64, text: &str, size: f64, anchor: Anchor, attrs: &str, rotate: f64) {
        let rot = if rotate != 0.0 {
            format!(r#" transform="rotate({} {} {})""#, num(rotate), num(x), num(y))
        } else {
            String::new()
        };
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}" font-size="{}" text-anchor="{}"{rot} {attrs}>{}</text>"#,
            num(x),
            num(y),
            num(size),
            anchor.word(),
            escape(text)
        );
    }

    /// Opens a `<g>` with attributes; close it with [`Svg::close`].
    pub fn open(&mut self, attrs: &str) {
        let _ = writeln!(self.body, "<g {attrs}>");
    }

    /// Closes the last `<g>`.
    pub fn close(&mut self) {
        self.body.push_str("</g>\n");
    }

    /// Draws another document into this one at offset (dx, dy).
    pub fn embed(&mut self, other: &Svg, dx: f64, dy: f64) {
        self.defs.push_str(&other.defs);
        let _ = writeln!(self.body, r#"<g transform="translate({} {})">"#, num(dx), num(dy));
        self.body.push_str(&other.body);
        self.body.push_str("</g>\n");
    }

    /// The finished document.
    pub fn finish(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{}">"#,
            escape(super::font::FAMILY),
            w = num(self.width),
            h = num(self.height)
        );
        if !self.defs.is_empty() {
            let _ = write!(s, "<defs>\n{}</defs>\n", self.defs);
        }
        s.push_str(&self.body);
        s.push_str("</svg>\n");
        s
    }
}

/// `M x y L x y ...` (with `Z` when closed).
pub fn path_data(pts: &[(f64, f64)], closed: bool) -> String {
    let mut d = String::with_capacity(pts.len() * 14);
    for (i, p) in pts.iter().enumerate() {
        d.push_str(if i == 0 { "M" } else { " L" });
        push_num(&mut d, p.0);
        d.push(' ');
        push_num(&mut d, p.1);
    }
    if closed {
        d.push_str(" Z");
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_escapes() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(12.345), "12.35");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(f64::NAN), "0");
        assert_eq!(num(-1234.5), "-1234.5");
        assert_eq!(num(0.1), "0.1");
        assert_eq!(num(-0.07), "-0.07");
        assert_eq!(num(2e7), "1000000");
        assert_eq!(num(-3.0), "-3");
        // Against std's formatting away from the half-way cases.
        for i in -20_000..20_000 {
            let x = i as f64 * 0.0137 + 0.0001;
            if ((100.0 * x).abs().fract() - 0.5).abs() < 1e-6 {
                continue;
            }
            let s = format!("{x:.2}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            let want = if s == "-0" { "0" } else { s };
            assert_eq!(num(x), want, "x = {x}");
        }
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        let mut s = Svg::new(10.0, 5.0);
        s.polyline(&[(0.0, 0.0), (1.25, 2.5)], r#"stroke="black""#);
        s.text(1.0, 2.0, "x<y", 12.0, Anchor::Middle, "", 0.0);
        let t = s.finish();
        assert!(t.contains(r#"d="M0 0 L1.25 2.5""#) && t.contains(">x&lt;y</text>") && t.starts_with("<svg"));
    }
}
