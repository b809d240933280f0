//! One drawing, three formats: the SVG as written, PDF through svg2pdf
//! (vector, text embedded as subset text) and PNG through resvg, both laid
//! out with the font shipped in `assets/fonts/` — never a system font — so
//! they look the same on every machine.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use resvg::tiny_skia;
use resvg::usvg;

use super::FigureError;
use super::svg::FONT_FAMILY;

/// DejaVu Sans 2.37 (Bitstream Vera licence, `assets/fonts/LICENSE.txt`).
pub const FONT_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// PNG resolution when none is asked for, dots per inch.
pub const DEFAULT_DPI: f64 = 300.0;
/// Accepted PNG resolutions, dots per inch.
pub const DPI_RANGE: std::ops::RangeInclusive<f64> = 10.0..=2400.0;

/// usvg's CSS pixel: 1/96 in (how it resolves `width="3.5in"`).
const USVG_PX_PER_IN: f32 = 96.0;

/// An output format, from the file's extension.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Svg,
    Pdf,
    Png,
}

impl Format {
    pub const ALL: [Format; 3] = [Format::Svg, Format::Pdf, Format::Png];

    /// The format `path` ends in (`.svg`, `.pdf`, `.png`, any case).
    pub fn of_path(path: &Path) -> Result<Self, FigureError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("pdf") => Ok(Format::Pdf),
            Some("png") => Ok(Format::Png),
            _ => Err(FigureError::Extension(path.display().to_string())),
        }
    }

    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Pdf => "pdf",
            Format::Png => "png",
        }
    }
}

/// The font database of the figures: the shipped font only.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static FONTS: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(FONT_TTF.to_vec());
            db.set_sans_serif_family(FONT_FAMILY);
            Arc::new(db)
        })
        .clone()
}

/// The SVG parsed and laid out (text shaped with the shipped font).
pub fn parse(svg: &str) -> Result<usvg::Tree, FigureError> {
    let options = usvg::Options {
        font_family: FONT_FAMILY.to_owned(),
        fontdb: fonts(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &options).map_err(|e| FigureError::Render(e.to_string()))
}

/// The figure as a PDF page of the SVG's size (1 in = 72 pt).
pub fn to_pdf(tree: &usvg::Tree) -> Result<Vec<u8>, FigureError> {
    svg2pdf::to_pdf(
        tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions {
            dpi: USVG_PX_PER_IN,
        },
    )
    .map_err(|e| FigureError::Render(format!("PDF: {e}")))
}

/// Pixel size of the SVG's page at `dpi`: `round(size_in × dpi)`.
pub fn png_size_px(tree: &usvg::Tree, dpi: f64) -> (u32, u32) {
    let px = |size_px: f32| (f64::from(size_px) / f64::from(USVG_PX_PER_IN) * dpi).round() as u32;
    (px(tree.size().width()), px(tree.size().height()))
}

/// The figure rasterized at `dpi` on white, as PNG with its resolution recorded (pHYs).
pub fn to_png(tree: &usvg::Tree, dpi: f64) -> Result<Vec<u8>, FigureError> {
    if !DPI_RANGE.contains(&dpi) {
        return Err(FigureError::Dpi(dpi));
    }
    let (width, height) = png_size_px(tree, dpi);
    let mut pixmap = tiny_skia::Pixmap::new(width, height)
        .ok_or_else(|| FigureError::Render(format!("PNG: cannot allocate {width}×{height}")))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let sx = width as f32 / tree.size().width();
    let sy = height as f32 / tree.size().height();
    resvg::render(
        tree,
        tiny_skia::Transform::from_scale(sx, sy),
        &mut pixmap.as_mut(),
    );
    // Opaque white below everything: the premultiplied RGBA is plain RGBA.
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let px_per_m = (dpi / 0.0254).round() as u32;
    encoder.set_pixel_dims(Some(png::PixelDimensions {
        xppu: px_per_m,
        yppu: px_per_m,
        unit: png::Unit::Meter,
    }));
    let png_error = |e: png::EncodingError| FigureError::Render(format!("PNG: {e}"));
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)?;
    Ok(bytes)
}

/// The figure's SVG in `format` (PNG at `dpi`).
pub fn encode(svg: &str, format: Format, dpi: f64) -> Result<Vec<u8>, FigureError> {
    match format {
        Format::Svg => {
            // Checked like the others, so a broken drawing never reaches a file.
            parse(svg)?;
            Ok(svg.as_bytes().to_vec())
        }
        Format::Pdf => to_pdf(&parse(svg)?),
        Format::Png => to_png(&parse(svg)?, dpi),
    }
}
