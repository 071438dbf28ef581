//! Text on bitmaps with correct glyph spacing.
//!
//! plotters 0.3.7 rasterises each glyph of a string at the pen position without the glyph's
//! left side bearing (it places the glyph's ink box where its origin should be), so letters with
//! a large bearing crowd their neighbours and PNG text reads "fi g2_10", "cu shion". SVG output
//! is unaffected (the viewer lays the text out). [`GlyphFix`] wraps a bitmap backend and draws
//! text itself with ab_glyph: pen advanced by each glyph's advance width and the pair's kerning,
//! ink placed at pen + bearing. The vertical placement and the anchor arithmetic are plotters'
//! own (baseline at half the font size below the layout top), so only the spacing changes.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontStyle,
};

/// The embedded DejaVu Sans face for a plotters font style.
fn face(style: FontStyle) -> FontRef<'static> {
    let bytes = match style {
        FontStyle::Bold => dejavu::sans::bold(),
        _ => dejavu::sans::regular(),
    };
    FontRef::try_from_slice(bytes).expect("the embedded DejaVu Sans parses")
}

static FONTS: std::sync::Once = std::sync::Once::new();

/// Registers the embedded DejaVu Sans as "sans-serif" (once per process).
pub fn init_fonts() {
    FONTS.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// The width of `text` at `size_px` [pixels]: the sum of advances and kerning, as laid out.
pub fn advance_width(text: &str, size_px: f64, style: FontStyle) -> f64 {
    let font = face(style);
    let f = font.as_scaled(PxScale::from(size_px as f32));
    let mut w = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let g = f.glyph_id(c);
        if let Some(p) = prev {
            w += f.kern(p, g);
        }
        w += f.h_advance(g);
        prev = Some(g);
    }
    f64::from(w)
}

/// A bitmap backend whose text is laid out glyph by glyph with bearings and kerning.
pub struct GlyphFix<DB>(pub DB);

impl<DB: DrawingBackend> DrawingBackend for GlyphFix<DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size();
        let font = face(style.style());
        let scaled = font.as_scaled(PxScale::from(size as f32));
        // the layout box as plotters computes it: advance width × size/1.24
        let width = advance_width(text, size, style.style()) as i32;
        let height = (size / 1.24) as i32;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let baseline = (size / 2.0) as f32;
        let mut pen = 0.0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(
                PxScale::from(size as f32),
                ab_glyph::point(pen, baseline),
            );
            pen += scaled.h_advance(id);
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, b.min.y as i32);
            let mut result = Ok(());
            outline.draw(|gx, gy, cov| {
                if result.is_err() || cov <= 0.0 {
                    return;
                }
                let (x, y) = trans.transform(x0 + gx as i32 + dx, y0 + gy as i32 + dy);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                    result = self.0.draw_pixel(
                        (x, y),
                        BackendColor {
                            alpha: color.alpha * f64::from(cov.min(1.0)),
                            rgb: color.rgb,
                        },
                    );
                }
            });
            result?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// Columns of a rendered bitmap that hold ink (any channel below 200).
    fn ink_columns(buf: &[u8], w: usize, h: usize) -> Vec<bool> {
        (0..w)
            .map(|x| {
                (0..h).any(|y| {
                    buf[(y * w + x) * 3..(y * w + x) * 3 + 3]
                        .iter()
                        .any(|&v| v < 200)
                })
            })
            .collect()
    }

    fn render(text: &str, fixed: bool) -> Vec<bool> {
        super::init_fonts();
        let (w, h) = (600usize, 60usize);
        let mut buf = vec![255u8; w * h * 3];
        {
            let bm = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32));
            let style = ("sans-serif", 30).into_font().color(&BLACK);
            if fixed {
                let root = GlyphFix(bm).into_drawing_area();
                root.draw(&Text::new(text.to_string(), (10, 10), style))
                    .unwrap();
                root.present().unwrap();
            } else {
                let root = bm.into_drawing_area();
                root.draw(&Text::new(text.to_string(), (10, 10), style))
                    .unwrap();
                root.present().unwrap();
            }
        }
        ink_columns(&buf, w, h)
    }

    fn ink_span(cols: &[bool]) -> (usize, usize) {
        let first = cols.iter().position(|&c| c).unwrap();
        let last = cols.len() - 1 - cols.iter().rev().position(|&c| c).unwrap();
        (first, last)
    }

    #[test]
    fn rendered_width_follows_the_font_metrics() {
        // The ink of "fig2_10 cushion window" spans the advance width less the first glyph's
        // left bearing and the last glyph's right bearing: within 2 px of the font's metrics.
        let text = "fig2_10 cushion window";
        let font = face(FontStyle::Normal);
        let f = font.as_scaled(PxScale::from(30.0));
        let first = f.glyph_id('f');
        let last = f.glyph_id('w');
        let expected = advance_width(text, 30.0, FontStyle::Normal)
            - f64::from(f.h_side_bearing(first))
            - f64::from(f.h_advance(last) - f.h_side_bearing(last) - glyph_ink_width(&font, 'w'));
        let (a, b) = ink_span(&render(text, true));
        let got = (b - a + 1) as f64;
        assert!(
            (got - expected).abs() <= 2.0,
            "ink {got} px, metrics {expected:.1} px"
        );
    }

    fn glyph_ink_width(font: &FontRef<'static>, c: char) -> f32 {
        let g = font
            .glyph_id(c)
            .with_scale_and_position(PxScale::from(30.0), ab_glyph::point(0.0, 0.0));
        let o = font.outline_glyph(g).unwrap();
        let b = o.px_bounds();
        b.max.x - b.min.x
    }

    /// The first ink column of the second glyph of a two-letter string.
    fn second_glyph_start(cols: &[bool]) -> usize {
        let (a, _) = ink_span(cols);
        let gap = a + cols[a..].iter().position(|&c| !c).unwrap();
        gap + cols[gap..].iter().position(|&c| c).unwrap()
    }

    #[test]
    fn each_glyph_starts_at_pen_plus_bearing() {
        // "li": the i's ink begins at 10 + advance(l) + kern + bearing(i) (±1 px); plotters'
        // rasteriser drops the bearing and starts it ~3 px early
        let font = face(FontStyle::Normal);
        let f = font.as_scaled(PxScale::from(30.0));
        let (l, i) = (f.glyph_id('l'), f.glyph_id('i'));
        let expected = 10.0 + f.h_advance(l) + f.kern(l, i) + f.h_side_bearing(i);
        let got = second_glyph_start(&render("li", true)) as f32;
        assert!((got - expected).abs() <= 1.0, "{got} vs {expected}");
        let plotters = second_glyph_start(&render("li", false)) as f32;
        assert!(expected - plotters >= 2.0, "{plotters} vs {expected}");
    }
}
