//! The layout picture as SVG text: the same scene as the PNG, in the same pixel coordinates.
//!
//! One `<polygon>` per filled triangle (stretch colour, flip colour or grey; stroked in its
//! own colour, 0.3 px, so that viewers leave no hairline gaps between neighbours), zero-area
//! triangles, the wireframe, seams and boundaries as `<path>`s, the colour bar as a
//! `<linearGradient>` (`<rect>`s, no polygons), and the text as `<text>`.

use std::fmt::Write as _;

use crate::colormap::viridis;
use crate::error::RenderError;
use crate::layout::{
    BACKGROUND, BOUNDARY_COLOR, FLIP_COLOR, FRAME_COLOR, Fill, LayoutOptions, LayoutStats,
    NOTE_COLOR, ROW, SEAM_COLOR, Scene, TEXT_COLOR, UNMEASURED_COLOR, WIRE_ALPHA, prepare,
};
use crate::mesh::UvMesh;

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

fn path(out: &mut String, segs: &[[[f64; 2]; 2]], color: [u8; 3], width: f64, opacity: f32) {
    if segs.is_empty() {
        return;
    }
    let _ = write!(
        out,
        "<path fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\" stroke-opacity=\"{opacity}\" stroke-linecap=\"round\" d=\"",
        hex(color)
    );
    for s in segs {
        let _ = write!(
            out,
            "M{:.2} {:.2}L{:.2} {:.2}",
            s[0][0], s[0][1], s[1][0], s[1][1]
        );
    }
    out.push_str("\"/>\n");
}

fn text(out: &mut String, x: i64, y_top: i64, size: u32, bold: bool, color: [u8; 3], s: &str) {
    let _ = writeln!(
        out,
        "<text x=\"{x}\" y=\"{}\" font-size=\"{size}\" xml:space=\"preserve\"{} fill=\"{}\">{}</text>",
        y_top + i64::from(size) * 3 / 4,
        if bold { " font-weight=\"bold\"" } else { "" },
        hex(color),
        escape(s)
    );
}

/// The layout picture as SVG text, with its figures.
#[derive(Clone, Debug)]
pub struct LayoutSvg {
    /// A standalone SVG document, sized in pixels like the PNG.
    pub svg: String,
    /// The figures (the same as [`crate::render_layout`]'s).
    pub stats: LayoutStats,
}

/// The layout picture (see [`crate::render_layout`]) as a standalone SVG document, sized in
/// pixels like the PNG (`LayoutOptions::supersample` is not used).
pub fn layout_svg(mesh: &UvMesh, opts: &LayoutOptions) -> Result<LayoutSvg, RenderError> {
    let scene = prepare(mesh, opts)?;
    let svg = write_svg(&scene);
    Ok(LayoutSvg {
        svg,
        stats: scene.stats,
    })
}

fn write_svg(scene: &Scene) -> String {
    let f = &scene.frame;
    let mut out = String::with_capacity(120 * scene.tris.len() + 4096);
    let _ = writeln!(
        out,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans Mono, Noto Sans Mono, monospace\">",
        w = f.width,
        h = f.height
    );
    let _ = writeln!(
        out,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
        f.width,
        f.height,
        hex(BACKGROUND)
    );
    let [px, py, pw, ph] = f.plot;
    let _ = writeln!(
        out,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\"/>",
        px as f64 + 0.5,
        py as f64 + 0.5,
        pw - 1,
        ph - 1,
        hex(FRAME_COLOR)
    );
    let scale = scene.stats.scale;
    let polygon = |out: &mut String, p: &[[f64; 2]; 3], c: [u8; 3]| {
        let c = hex(c);
        let _ = writeln!(
            out,
            "<polygon fill=\"{c}\" stroke=\"{c}\" points=\"{:.2},{:.2} {:.2},{:.2} {:.2},{:.2}\"/>",
            p[0][0], p[0][1], p[1][0], p[1][1], p[2][0], p[2][1]
        );
    };
    out.push_str("<g stroke-width=\"0.3\" stroke-linejoin=\"round\">\n");
    for t in &scene.tris {
        match t.fill {
            Fill::Stretch(v) => polygon(&mut out, &t.p, scale.color(v)),
            Fill::Unmeasured => polygon(&mut out, &t.p, UNMEASURED_COLOR),
            Fill::Flipped | Fill::ZeroArea => {}
        }
    }
    out.push_str("</g>\n");
    path(&mut out, &scene.wire, [0, 0, 0], 0.8, WIRE_ALPHA);
    out.push_str("<g stroke-width=\"1.5\" stroke-linejoin=\"round\">\n");
    for t in scene.tris.iter().filter(|t| t.fill == Fill::Flipped) {
        polygon(&mut out, &t.p, FLIP_COLOR);
    }
    out.push_str("</g>\n");
    let zero: Vec<[[f64; 2]; 2]> = scene
        .tris
        .iter()
        .filter(|t| t.fill == Fill::ZeroArea)
        .flat_map(|t| (0..3).map(move |k| [t.p[k], t.p[(k + 1) % 3]]))
        .collect();
    path(&mut out, &zero, FLIP_COLOR, 1.5, 1.0);
    path(&mut out, &scene.seams, SEAM_COLOR, 1.5, 1.0);
    path(&mut out, &scene.boundary, BOUNDARY_COLOR, 2.0, 1.0);

    // Header.
    if !scene.title.is_empty() {
        text(&mut out, 24, f.title_y, 20, true, TEXT_COLOR, &scene.title);
    }
    text(
        &mut out,
        24,
        f.figures_y,
        20,
        false,
        TEXT_COLOR,
        &scene.figures(),
    );

    // Legend.
    let [lx, ly] = f.legend;
    text(
        &mut out,
        lx,
        ly,
        16,
        true,
        TEXT_COLOR,
        "L² stretch per triangle",
    );
    text(
        &mut out,
        lx,
        ly + 20,
        16,
        false,
        NOTE_COLOR,
        "(area-normalised, log scale)",
    );
    out.push_str("<defs><linearGradient id=\"viridis\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">");
    for k in 0..=16 {
        let t = f64::from(k) / 16.0;
        let _ = write!(
            out,
            "<stop offset=\"{t}\" stop-color=\"{}\"/>",
            hex(viridis(t))
        );
    }
    out.push_str("</linearGradient></defs>\n");
    let top = ly + 48;
    let _ = writeln!(
        out,
        "<rect x=\"{lx}\" y=\"{top}\" width=\"26\" height=\"{}\" fill=\"url(#viridis)\" stroke=\"{}\"/>",
        f.bar_height,
        hex(NOTE_COLOR)
    );
    for (y, label) in scene.ticks() {
        let _ = writeln!(
            out,
            "<rect x=\"{}\" y=\"{y}\" width=\"6\" height=\"1\" fill=\"{}\"/>",
            lx + 27,
            hex(TEXT_COLOR)
        );
        text(&mut out, lx + 37, y - 9, 16, false, TEXT_COLOR, &label);
    }
    let mut y = top + f.bar_height + 24;
    for (kind, color, label) in scene.legend_rows() {
        match kind {
            0 => {
                let _ = writeln!(
                    out,
                    "<rect x=\"{lx}\" y=\"{}\" width=\"18\" height=\"12\" fill=\"{}\"/>",
                    y + 3,
                    hex(color)
                );
            }
            1 => {
                let _ = writeln!(
                    out,
                    "<rect x=\"{lx}\" y=\"{}\" width=\"18\" height=\"2\" fill=\"{}\"/>",
                    y + 8,
                    hex(color)
                );
            }
            _ => {}
        }
        let x = if kind == 2 { lx } else { lx + 26 };
        text(
            &mut out,
            x,
            y,
            16,
            false,
            if kind == 2 { NOTE_COLOR } else { TEXT_COLOR },
            &label,
        );
        y += ROW;
    }
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_escapes_text_and_counts_polygons() {
        let m = alof::shapes::grid(3, 3, 1.0, 1.0);
        let uv: Vec<[f64; 2]> = m.positions.iter().map(|p| [p[0], p[1]]).collect();
        let mesh = UvMesh::new(&m.positions, &m.triangles, &uv, &m.triangles).unwrap();
        let opts = LayoutOptions::default().with_title("a<b & \"c\">");
        let svg = layout_svg(&mesh, &opts).unwrap();
        assert!(svg.svg.contains("a&lt;b &amp; &quot;c&quot;&gt;"));
        assert!(!svg.svg.contains("a<b"));
        assert_eq!(svg.svg.matches("<polygon ").count(), m.triangles.len());
        assert_eq!(svg.stats.filled, m.triangles.len());
        // The same figures as the PNG.
        let png = crate::render_layout(&mesh, &opts).unwrap();
        assert_eq!(png.stats, svg.stats);
    }
}
