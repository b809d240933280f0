//! The one drawing every figure format comes from: a small SVG writer.
//!
//! The page's user unit is the PostScript point (1/72 in): `width="3.5in"`
//! with `viewBox="0 0 252 …"`. Coordinates are written rounded to 0.01 pt
//! (1/7200 in), so a figure is small and byte-identical from run to run.
//! Text stays text (`<text>` in [`FONT_FAMILY`], the font in `assets/fonts/`).
//! Every panel is a `<g class="panel">` and every data series a
//! `class="series"` element with `data-series` naming it, so tests (and
//! scripts) can find them.

use std::fmt::Write as _;

use crate::viz::palette::Rgb;

/// The family of the font shipped in `assets/fonts/` (DejaVu Sans).
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// Points per inch.
pub const PT_PER_IN: f64 = 72.0;

/// A point on the page, points from the top-left corner (y down).
pub type PagePoint = (f64, f64);

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stroke {
    pub rgb: Rgb,
    pub width_pt: f64,
    /// Dash and gap lengths, points (`None`: solid).
    pub dash_pt: Option<[f64; 2]>,
}

impl Stroke {
    pub fn solid(rgb: Rgb, width_pt: f64) -> Self {
        Self {
            rgb,
            width_pt,
            dash_pt: None,
        }
    }

    pub fn dashed(rgb: Rgb, width_pt: f64, dash_pt: [f64; 2]) -> Self {
        Self {
            rgb,
            width_pt,
            dash_pt: Some(dash_pt),
        }
    }
}

/// Where a text's anchor point is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// How a text is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextStyle {
    pub size_pt: f64,
    pub anchor: Anchor,
    /// Counter-clockwise rotation about the anchor, degrees (90: reads upwards).
    pub rotate_deg: f64,
    pub rgb: Rgb,
}

impl TextStyle {
    pub fn new(size_pt: f64, anchor: Anchor) -> Self {
        Self {
            size_pt,
            anchor,
            rotate_deg: 0.0,
            rgb: [0, 0, 0],
        }
    }

    pub fn rotated(self, rotate_deg: f64) -> Self {
        Self { rotate_deg, ..self }
    }

    pub fn coloured(self, rgb: Rgb) -> Self {
        Self { rgb, ..self }
    }
}

/// An SVG document being written.
#[derive(Clone, Debug)]
pub struct Svg {
    width_pt: f64,
    height_pt: f64,
    body: String,
}

/// A number in the file: 0.01 pt resolution, no trailing zeros, no `-0`.
pub fn num(value: f64) -> String {
    let rounded = (value * 100.0).round() / 100.0;
    let rounded = if rounded == 0.0 { 0.0 } else { rounded };
    let text = format!("{rounded:.2}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// `#rrggbb`.
pub fn hex(rgb: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2])
}

/// Escapes text and attribute values for XML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

fn attributes(attrs: &[(&str, String)]) -> String {
    attrs
        .iter()
        .map(|(k, v)| format!(" {k}=\"{}\"", escape(v)))
        .collect()
}

/// `stroke…` attributes (no `fill`): solid lines round-capped, dashes cut square at their length.
fn stroke_attributes(stroke: &Stroke) -> String {
    let mut out = format!(
        " stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"",
        hex(stroke.rgb),
        num(stroke.width_pt)
    );
    match stroke.dash_pt {
        Some([dash, gap]) => {
            let _ = write!(
                out,
                " stroke-dasharray=\"{} {}\" stroke-linecap=\"butt\"",
                num(dash),
                num(gap)
            );
        }
        None => out.push_str(" stroke-linecap=\"round\""),
    }
    out
}

impl Svg {
    /// An empty white page of `width_pt` × `height_pt`.
    pub fn new(width_pt: f64, height_pt: f64) -> Self {
        let mut svg = Self {
            width_pt,
            height_pt,
            body: String::new(),
        };
        svg.rect(
            (0.0, 0.0),
            (width_pt, height_pt),
            Some([255, 255, 255]),
            None,
            &[],
        );
        svg
    }

    pub fn width_pt(&self) -> f64 {
        self.width_pt
    }

    pub fn height_pt(&self) -> f64 {
        self.height_pt
    }

    /// Writes `<g attrs>`, what `content` draws, `</g>`.
    pub fn group(&mut self, attrs: &[(&str, String)], content: impl FnOnce(&mut Svg)) {
        let _ = writeln!(self.body, "<g{}>", attributes(attrs));
        content(self);
        self.body.push_str("</g>\n");
    }

    /// Polylines as one `<path>` (one subpath each; fewer than 2 points skipped).
    pub fn polylines(
        &mut self,
        lines: &[Vec<PagePoint>],
        stroke: &Stroke,
        attrs: &[(&str, String)],
    ) {
        let mut d = String::new();
        for line in lines.iter().filter(|l| l.len() >= 2) {
            for (i, &(x, y)) in line.iter().enumerate() {
                let _ = write!(d, "{}{} {}", if i == 0 { "M" } else { "L" }, num(x), num(y));
            }
        }
        let _ = writeln!(
            self.body,
            "<path d=\"{d}\" fill=\"none\"{}{}/>",
            stroke_attributes(stroke),
            attributes(attrs)
        );
    }

    /// A straight line.
    pub fn line(
        &mut self,
        from: PagePoint,
        to: PagePoint,
        stroke: &Stroke,
        attrs: &[(&str, String)],
    ) {
        self.polylines(&[vec![from, to]], stroke, attrs);
    }

    /// A filled polygon.
    pub fn polygon(&mut self, points: &[PagePoint], fill: Rgb, attrs: &[(&str, String)]) {
        let list: Vec<String> = points
            .iter()
            .map(|&(x, y)| format!("{},{}", num(x), num(y)))
            .collect();
        let _ = writeln!(
            self.body,
            "<polygon points=\"{}\" fill=\"{}\"{}/>",
            list.join(" "),
            hex(fill),
            attributes(attrs)
        );
    }

    /// A rectangle from its top-left corner and size, filled and/or stroked.
    pub fn rect(
        &mut self,
        (x, y): PagePoint,
        (w, h): (f64, f64),
        fill: Option<Rgb>,
        stroke: Option<&Stroke>,
        attrs: &[(&str, String)],
    ) {
        let paint = match (fill, stroke) {
            (Some(fill), Some(stroke)) => {
                format!(" fill=\"{}\"{}", hex(fill), stroke_attributes(stroke))
            }
            (Some(fill), None) => format!(" fill=\"{}\"", hex(fill)),
            (None, Some(stroke)) => format!(" fill=\"none\"{}", stroke_attributes(stroke)),
            (None, None) => " fill=\"none\"".to_owned(),
        };
        let _ = writeln!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"{paint}{}/>",
            num(x),
            num(y),
            num(w.max(0.0)),
            num(h.max(0.0)),
            attributes(attrs)
        );
    }

    /// A filled circle.
    pub fn circle(&mut self, (cx, cy): PagePoint, r_pt: f64, fill: Rgb, attrs: &[(&str, String)]) {
        let _ = writeln!(
            self.body,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\"{}/>",
            num(cx),
            num(cy),
            num(r_pt),
            hex(fill),
            attributes(attrs)
        );
    }

    /// A text at its anchor point (the baseline's start, middle or end).
    pub fn text(
        &mut self,
        (x, y): PagePoint,
        text: &str,
        style: TextStyle,
        attrs: &[(&str, String)],
    ) {
        let anchor = match style.anchor {
            Anchor::Start => "",
            Anchor::Middle => " text-anchor=\"middle\"",
            Anchor::End => " text-anchor=\"end\"",
        };
        let rotate = if style.rotate_deg == 0.0 {
            String::new()
        } else {
            format!(
                " transform=\"rotate({} {} {})\"",
                num(-style.rotate_deg),
                num(x),
                num(y)
            )
        };
        let fill = if style.rgb == [0, 0, 0] {
            String::new()
        } else {
            format!(" fill=\"{}\"", hex(style.rgb))
        };
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\"{anchor}{rotate}{fill}{}>{}</text>",
            num(x),
            num(y),
            num(style.size_pt),
            attributes(attrs),
            escape(text)
        );
    }

    /// The finished document, with `title` as its `<title>`.
    pub fn finish(self, title: &str) -> String {
        let width_in = self.width_pt / PT_PER_IN;
        let height_in = self.height_pt / PT_PER_IN;
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" \
             width=\"{w_in}in\" height=\"{h_in}in\" viewBox=\"0 0 {w} {h}\" \
             font-family=\"{FONT_FAMILY}, Verdana, sans-serif\">\n\
             <title>{title}</title>\n{body}</svg>\n",
            w_in = format_in(width_in),
            h_in = format_in(height_in),
            w = num(self.width_pt),
            h = num(self.height_pt),
            title = escape(title),
            body = self.body,
        )
    }
}

/// Inches with 4 decimals (sizes are chosen in whole points, so this is exact enough).
fn format_in(value_in: f64) -> String {
    let text = format!("{value_in:.4}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_rounded_and_trimmed() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.256), "1.26");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(-2.5), "-2.5");
        assert_eq!(num(100.10), "100.1");
    }

    #[test]
    fn text_is_escaped() {
        let mut svg = Svg::new(10.0, 10.0);
        svg.text(
            (1.0, 2.0),
            "a < b & \"c\"",
            TextStyle::new(8.0, Anchor::Start),
            &[],
        );
        let doc = svg.finish("t");
        assert!(
            doc.contains(">a &lt; b &amp; &quot;c&quot;</text>"),
            "{doc}"
        );
    }

    #[test]
    fn page_size_is_in_inches_with_a_point_viewbox() {
        let doc = Svg::new(252.0, 180.0).finish("t");
        assert!(doc.contains("width=\"3.5in\" height=\"2.5in\" viewBox=\"0 0 252 180\""));
    }

    #[test]
    fn dashed_strokes_are_butt_capped() {
        let mut svg = Svg::new(10.0, 10.0);
        svg.line(
            (0.0, 0.0),
            (5.0, 5.0),
            &Stroke::dashed([0, 0, 0], 1.0, [3.0, 2.0]),
            &[],
        );
        let doc = svg.finish("t");
        assert!(doc.contains("stroke-dasharray=\"3 2\" stroke-linecap=\"butt\""));
        assert!(!doc.contains("stroke-linecap=\"round\""));
    }
}
