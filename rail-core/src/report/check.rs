//! Layout checks of a plot SVG, read back through usvg with the embedded
//! font (so text extents are those of the real glyphs): every text inside
//! the canvas, the title above the plot area, the x tick labels apart,
//! no tick label repeated on an axis, labelled ticks at both ends of log axes, and the legend box disjoint from
//! the bounding box of the drawn data. Used by the tests of every plot.

use resvg::usvg::{self, Node, Rect};

/// One axis-aligned box [px].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bbox {
    /// Left edge [px].
    pub x0: f64,
    /// Top edge [px].
    pub y0: f64,
    /// Right edge [px].
    pub x1: f64,
    /// Bottom edge [px].
    pub y1: f64,
}

impl Bbox {
    fn of(r: Rect) -> Bbox {
        Bbox { x0: r.left() as f64, y0: r.top() as f64, x1: r.right() as f64, y1: r.bottom() as f64 }
    }
    fn union(self, o: Bbox) -> Bbox {
        Bbox { x0: self.x0.min(o.x0), y0: self.y0.min(o.y0), x1: self.x1.max(o.x1), y1: self.y1.max(o.y1) }
    }
    fn intersect(self, o: Bbox) -> Option<Bbox> {
        let b = Bbox { x0: self.x0.max(o.x0), y0: self.y0.max(o.y0), x1: self.x1.min(o.x1), y1: self.y1.min(o.y1) };
        (b.x0 < b.x1 && b.y0 < b.y1).then_some(b)
    }
    fn centre(self) -> (f64, f64) {
        ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)
    }
}

/// What the checks found in one SVG.
#[derive(Clone, Debug, Default)]
pub struct Findings {
    /// Violations, one sentence each; empty when the layout is right.
    pub problems: Vec<String>,
    /// Number of text elements seen.
    pub texts: usize,
    /// Number of plots (plot areas) seen.
    pub plots: usize,
}

fn walk<'a>(g: &'a usvg::Group, out: &mut Vec<&'a Node>) {
    for n in g.children() {
        out.push(n);
        if let Node::Group(c) = n {
            walk(c, out);
        }
    }
}

fn texts_in(n: &Node) -> Vec<Bbox> {
    match n {
        Node::Text(t) => vec![Bbox::of(t.abs_bounding_box())],
        Node::Group(g) => {
            let mut v = Vec::new();
            walk(g, &mut v);
            v.iter()
                .filter_map(|c| if let Node::Text(t) = c { Some(Bbox::of(t.abs_bounding_box())) } else { None })
                .collect()
        }
        _ => Vec::new(),
    }
}

/// The strings of the text elements under `n`.
fn strings_in(n: &Node) -> Vec<String> {
    let mut v = Vec::new();
    match n {
        Node::Group(g) => walk(g, &mut v),
        _ => v.push(n),
    }
    v.iter()
        .filter_map(|c| if let Node::Text(t) = c { Some(t.chunks().iter().map(|k| k.text()).collect()) } else { None })
        .collect()
}

fn paths_in(n: &Node) -> Option<Bbox> {
    let Node::Group(g) = n else { return None };
    let mut v = Vec::new();
    walk(g, &mut v);
    v.iter()
        .filter_map(|c| if let Node::Path(p) = c { p.abs_bounding_box().map(Bbox::of) } else { None })
        .reduce(Bbox::union)
}

/// Checks the layout of an SVG written by [`super::plot::Plot`] (or a page
/// of several). Tolerances: 0.5 px for "inside", 2.5 px for a label centred
/// on an axis end (glyph side bearings and superscripts shift the ink box).
pub fn check_svg(svg: &str) -> Result<Findings, super::png::PngError> {
    let tree = super::png::parse(svg)?;
    let (w, h) = (tree.size().width() as f64, tree.size().height() as f64);
    let mut all = Vec::new();
    walk(tree.root(), &mut all);
    let mut f = Findings::default();
    for n in &all {
        if let Node::Text(t) = n {
            f.texts += 1;
            let b = Bbox::of(t.abs_bounding_box());
            if b.x0 < -0.5 || b.y0 < -0.5 || b.x1 > w + 0.5 || b.y1 > h + 0.5 {
                f.problems.push(format!(
                    "text '{}' at [{:.1}, {:.1}]-[{:.1}, {:.1}] leaves the {w} x {h} canvas",
                    t.id(),
                    b.x0,
                    b.y0,
                    b.x1,
                    b.y1
                ));
            }
        }
    }
    let find = |id: &str| all.iter().copied().find(|n| n.id() == id);
    for area in all.iter().filter(|n| n.id().ends_with("-plot-area")) {
        f.plots += 1;
        let p = area.id().trim_end_matches("-plot-area").to_string();
        let Some(r) = area.abs_bounding_box() else { continue };
        let pa = Bbox::of(r);
        if let Some(t) = find(&format!("{p}-title")) {
            for b in texts_in(t) {
                if b.y1 > pa.y0 {
                    f.problems.push(format!("{p}: the title reaches into the plot area"));
                }
            }
        }
        for axis in ["x", "y"] {
            let Some(ticks) = all.iter().copied().find(|n| n.id().starts_with(&format!("{p}-{axis}ticks"))) else {
                f.problems.push(format!("{p}: no {axis} tick labels"));
                continue;
            };
            let mut labels = texts_in(ticks);
            if labels.is_empty() {
                f.problems.push(format!("{p}: no {axis} tick labels"));
                continue;
            }
            // Distinct ticks need distinct labels: a repeated label means
            // the format hides the differences (a round-off range drawn
            // as if it were data).
            let mut strings = strings_in(ticks);
            strings.sort();
            if let Some(w) = strings.windows(2).find(|w| w[0] == w[1]) {
                f.problems.push(format!("{p}: {axis} tick label '{}' repeats", w[0]));
            }
            if axis == "x" {
                labels.sort_by(|a, b| a.x0.total_cmp(&b.x0));
                for pair in labels.windows(2) {
                    if pair[0].x1 > pair[1].x0 {
                        f.problems.push(format!("{p}: x tick labels overlap at x = {:.1}", pair[1].x0));
                    }
                }
            }
            if ticks.id().ends_with("-log") {
                let (lo_end, hi_end, pos): (f64, f64, fn(Bbox) -> f64) =
                    if axis == "x" { (pa.x0, pa.x1, |b| b.centre().0) } else { (pa.y1, pa.y0, |b| b.centre().1) };
                for (end, what) in [(lo_end, "low"), (hi_end, "high")] {
                    if !labels.iter().any(|b| (pos(*b) - end).abs() <= 2.5) {
                        f.problems.push(format!("{p}: log {axis} axis has no tick label at its {what} end"));
                    }
                }
            }
        }
        let data = find(&format!("{p}-data")).and_then(paths_in).and_then(|d| d.intersect(pa));
        if let (Some(d), Some(lb)) = (data, find(&format!("{p}-legend-box")).and_then(|n| n.abs_bounding_box())) {
            if Bbox::of(lb).intersect(d).is_some() {
                f.problems.push(format!("{p}: the legend box overlaps the data's bounding box"));
            }
        }
    }
    Ok(f)
}
