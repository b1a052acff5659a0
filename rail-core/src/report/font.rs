//! The one typeface of every plot: DejaVu Sans 2.37, embedded in the binary
//! through the `dejavu` crate (crates.io), so that PNG rendering needs no
//! system fonts and text extents are known when a plot is laid out.
//!
//! Licence: the Bitstream Vera Fonts licence with the DejaVu changes in the
//! public domain (and the Arev glyphs under the same terms), shipped as
//! `rail-core/src/report/fonts/LICENSE-DejaVu.txt`; the `dejavu` crate
//! itself is MIT/Apache-2.0.

use skrifa::instance::{LocationRef, Size};
use skrifa::{FontRef, MetadataProvider};
use std::sync::OnceLock;

/// The family name that SVGs ask for (browsers fall back to the next names).
pub const FAMILY: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

/// DejaVu Sans (regular) TTF bytes.
pub fn regular() -> &'static [u8] {
    dejavu::sans::regular()
}

/// DejaVu Sans Bold TTF bytes.
pub fn bold() -> &'static [u8] {
    dejavu::sans::bold()
}

/// Advance widths of the code points below 0x2400 [em], or `None` where
/// the font has no glyph; read once from the font's hmtx table.
fn advances(bold_face: bool) -> &'static [Option<f32>] {
    static REGULAR: OnceLock<Vec<Option<f32>>> = OnceLock::new();
    static BOLD: OnceLock<Vec<Option<f32>>> = OnceLock::new();
    let (cell, bytes) = if bold_face { (&BOLD, bold()) } else { (&REGULAR, regular()) };
    cell.get_or_init(|| advance_table(bytes))
}

/// The table of [`advances`] from the font's own list of mapped code points
/// (a few thousand entries walked once: looking up each of the 9,216 code
/// points was about 3M instructions, a tenth of `rail stability` on one coach).
fn advance_table(bytes: &[u8]) -> Vec<Option<f32>> {
    let Ok(font) = FontRef::new(bytes) else { return Vec::new() };
    let metrics = font.glyph_metrics(Size::new(1.0), LocationRef::default());
    let mut table = vec![None; TABLE_END as usize];
    for (c, g) in font.charmap().mappings() {
        if c < TABLE_END {
            table[c as usize] = metrics.advance_width(g);
        }
    }
    table
}

/// The code points with a tabulated advance: Latin, Greek, the general
/// punctuation, letterlike symbols, arrows and mathematical operators.
const TABLE_END: u32 = 0x2400;

/// Width [px] of `text` set in DejaVu Sans at `size` px (sum of the
/// advances, no kerning: an upper bound within a few per cent). Characters
/// outside the table count as 0.7 em, wider than the average glyph.
pub fn text_width(text: &str, size: f64, bold_face: bool) -> f64 {
    let table = advances(bold_face);
    let em: f64 = text.chars().map(|c| table.get(c as usize).copied().flatten().map(f64::from).unwrap_or(0.7)).sum();
    em * size
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DejaVu Sans keeps the Bitstream Vera Sans Latin metrics: space 318
    /// and 'M' 863 per 1000 em in Vera's AFM file, i.e. 651 and 1767 font
    /// units of the TTF's 2048 per em; so "M M" at 10 px is
    /// (2*1767 + 651)/2048*10 = 20.43 px. 1e-3 px covers f32 rounding.
    #[test]
    fn advances_match_the_font() {
        assert!((text_width("M M", 10.0, false) - (2.0 * 1767.0 + 651.0) / 2048.0 * 10.0).abs() < 1e-3);
        assert!(text_width("M", 10.0, true) > text_width("M", 10.0, false));
        assert!(!regular().is_empty() && !bold().is_empty());
    }

    /// The table from the font's mappings equals a lookup of every code
    /// point through the character map, for both faces.
    #[test]
    fn the_table_is_every_code_points_lookup() {
        for bytes in [regular(), bold()] {
            let font = FontRef::new(bytes).expect("font");
            let (map, metrics) = (font.charmap(), font.glyph_metrics(Size::new(1.0), LocationRef::default()));
            let looked_up: Vec<Option<f32>> =
                (0..TABLE_END).map(|c| map.map(c).and_then(|g| metrics.advance_width(g))).collect();
            let table = advance_table(bytes);
            assert_eq!(table, looked_up);
            assert!(table.iter().filter(|a| a.is_some()).count() > 2000);
        }
    }
}
