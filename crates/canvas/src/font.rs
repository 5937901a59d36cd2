//! The typeface every drawing's text is set in: Hack (a monospace face derived from
//! Bitstream Vera and DejaVu, MIT and Bitstream Vera licences), embedded by the
//! `epaint_default_fonts` crate and rasterised from its outlines with `ab_glyph`, so
//! that PNG text is anti-aliased at any size and SVG text (`monospace`) has the same
//! metrics.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use std::sync::OnceLock;

fn face() -> Option<&'static FontRef<'static>> {
    static FACE: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FACE.get_or_init(|| FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR).ok())
        .as_ref()
}

/// The width in pixels of `text` set at `size` pixels (the em size).
pub fn text_width(size: f64, text: &str) -> f64 {
    let Some(f) = face() else {
        return 0.6 * size * text.chars().count() as f64;
    };
    let sf = f.as_scaled(PxScale::from(size as f32));
    text.chars()
        .map(|ch| f64::from(sf.h_advance(sf.glyph_id(ch))))
        .sum()
}

/// Calls `paint(x, y, coverage)` for every pixel the glyphs of `text` cover, set at
/// `size` pixels with its baseline's left end at (`x`, `y`).
pub fn rasterize(x: f64, y: f64, size: f64, text: &str, mut paint: impl FnMut(i64, i64, f32)) {
    let Some(f) = face() else {
        return;
    };
    let sf = f.as_scaled(PxScale::from(size as f32));
    let mut caret = x as f32;
    for ch in text.chars() {
        let id = sf.glyph_id(ch);
        let glyph = id.with_scale_and_position(sf.scale(), point(caret, y as f32));
        caret += sf.h_advance(id);
        if let Some(outline) = f.outline_glyph(glyph) {
            let b = outline.px_bounds();
            outline.draw(|gx, gy, cov| {
                paint(
                    b.min.x as i64 + i64::from(gx),
                    b.min.y as i64 + i64::from(gy),
                    cov,
                )
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_face_is_read_and_monospaced() {
        assert!(face().is_some());
        let (one, two) = (text_width(10.0, "i"), text_width(10.0, "WW"));
        assert!((5.0..7.0).contains(&one), "{one}");
        assert!((two - 2.0 * text_width(10.0, "m")).abs() < 1e-9);
        assert!((text_width(20.0, "abc") - 2.0 * text_width(10.0, "abc")).abs() < 1e-6);
    }

    #[test]
    fn glyphs_cover_pixels_above_the_baseline_within_their_advance() {
        let mut hit = Vec::new();
        rasterize(10.0, 30.0, 20.0, "H", |x, y, c| {
            if c > 0.5 {
                hit.push((x, y));
            }
        });
        assert!(hit.len() > 40, "{}", hit.len());
        let w = text_width(20.0, "H");
        assert!(
            hit.iter()
                .all(|&(x, y)| (10..=(10.0 + w) as i64).contains(&x) && (14..30).contains(&y)),
            "{hit:?}"
        );
    }
}
