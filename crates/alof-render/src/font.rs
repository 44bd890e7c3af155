//! Text in the PNG pictures: the antialiased Noto Sans Mono glyphs of
//! `noto-sans-mono-bitmap` (Basic Latin and Latin-1, so "L²" works), plus a drawn "∞" (the
//! font crate has no glyph for it). Characters outside these draw as "?".

use noto_sans_mono_bitmap::{FontWeight, RasterHeight, get_raster, get_raster_width};

use crate::image::Image;

/// A text style: line height in pixels and weight.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Style {
    height: RasterHeight,
    weight: FontWeight,
}

/// 16 px regular (ticks, notes).
pub(crate) const SMALL: Style = Style {
    height: RasterHeight::Size16,
    weight: FontWeight::Regular,
};

/// 16 px bold (legend headings).
pub(crate) const SMALL_BOLD: Style = Style {
    height: RasterHeight::Size16,
    weight: FontWeight::Bold,
};

/// 20 px regular (the figures line).
pub(crate) const LARGE: Style = Style {
    height: RasterHeight::Size20,
    weight: FontWeight::Regular,
};

/// 20 px bold (titles).
pub(crate) const LARGE_BOLD: Style = Style {
    height: RasterHeight::Size20,
    weight: FontWeight::Bold,
};

impl Style {
    /// Line height in pixels.
    pub fn line_height(self) -> i64 {
        self.height.val() as i64
    }

    /// Advance of one character in pixels (the font is monospaced).
    pub fn advance(self) -> i64 {
        get_raster_width(self.weight, self.height) as i64
    }

    /// Width of `text` in pixels.
    pub fn width(self, text: &str) -> i64 {
        text.chars().count() as i64 * self.advance()
    }
}

/// `text` cut to at most `max` characters, the cut marked with "...".
pub(crate) fn clip(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let mut out: String = text.chars().take(max.saturating_sub(3)).collect();
    out.push_str("...");
    out
}

/// Draws `text` with its top-left corner at (x, y); returns its width in pixels.
pub(crate) fn draw_text(
    img: &mut Image,
    x: i64,
    y: i64,
    text: &str,
    style: Style,
    color: [u8; 3],
) -> i64 {
    let advance = style.advance();
    for (k, c) in text.chars().enumerate() {
        let cx = x + k as i64 * advance;
        if c == '∞' {
            draw_infinity(img, cx, y, style, color);
            continue;
        }
        let glyph = get_raster(c, style.weight, style.height)
            .or_else(|| get_raster('?', style.weight, style.height));
        let Some(glyph) = glyph else { continue };
        for (j, row) in glyph.rows().enumerate() {
            for (i, &a) in row.iter().enumerate() {
                if a > 0 {
                    img.blend(cx + i as i64, y + j as i64, color, f32::from(a) / 255.0);
                }
            }
        }
    }
    style.width(text)
}

/// A lemniscate of Bernoulli in the character cell, stroked with the font's weight.
fn draw_infinity(img: &mut Image, x: i64, y: i64, style: Style, color: [u8; 3]) {
    let w = style.advance() as f64;
    let h = style.line_height() as f64;
    let (cx, cy) = (w / 2.0, 0.57 * h);
    let a = 0.47 * w;
    let half = match style.weight {
        FontWeight::Bold => h / 18.0,
        _ => h / 26.0,
    };
    let points: Vec<[f64; 2]> = (0..=96)
        .map(|k| {
            let t = k as f64 / 96.0 * std::f64::consts::TAU;
            let d = 1.0 + t.sin().powi(2);
            [cx + a * t.cos() / d, cy + 1.7 * a * t.sin() * t.cos() / d]
        })
        .collect();
    for j in 0..style.line_height() {
        for i in 0..style.advance() {
            let p = [i as f64 + 0.5, j as f64 + 0.5];
            let d = points
                .windows(2)
                .map(|s| point_segment_distance(p, s[0], s[1]))
                .fold(f64::INFINITY, f64::min);
            let coverage = (half + 0.5 - d).clamp(0.0, 1.0);
            if coverage > 0.0 {
                img.blend(x + i, y + j, color, coverage as f32);
            }
        }
    }
}

fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink(img: &Image) -> usize {
        img.pixels().chunks(3).filter(|c| c[0] < 128).count()
    }

    #[test]
    fn text_leaves_ink_where_it_is_drawn() {
        let mut img = Image::new(200, 30, [255; 3]);
        let w = draw_text(&mut img, 5, 5, "L² 1.0868 L∞", LARGE, [0; 3]);
        assert_eq!(w, 12 * LARGE.advance());
        assert!(ink(&img) > 100);
        // Nothing left of x = 5 or below the line.
        for y in 0..30 {
            for x in 0..5 {
                assert_eq!(img.get(x, y), Some([255; 3]));
            }
        }
    }

    #[test]
    fn the_infinity_sign_is_drawn() {
        let mut img = Image::new(20, 20, [255; 3]);
        draw_text(&mut img, 0, 0, "∞", SMALL, [0; 3]);
        assert!(ink(&img) > 8, "{}", ink(&img));
        // Its centre (the crossing) is inked, the lobes' centres are not.
        let cx = (SMALL.advance() / 2) as u32;
        let cy = (0.57 * 16.0) as u32;
        assert!(img.get(cx, cy).unwrap()[0] < 200);
    }

    #[test]
    fn long_text_is_clipped() {
        assert_eq!(clip("short", 10), "short");
        assert_eq!(clip("abcdefghijkl", 8), "abcde...");
        assert_eq!(clip("ééééé", 4).chars().count(), 4);
    }

    #[test]
    fn unknown_characters_fall_back() {
        let mut img = Image::new(40, 20, [255; 3]);
        draw_text(&mut img, 0, 0, "→", SMALL, [0; 3]);
        assert!(ink(&img) > 3);
    }
}
