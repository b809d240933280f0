//! One palette for the four models, used by the Rerun logger, the GUI and
//! the figures. Okabe & Ito's colour-blind-safe hues, chosen so that their
//! CIE L* lightness is ordered and ≥ 11 apart (35, 46, 58, 71): the models
//! stay distinguishable in grey-scale print, and every colour is visible on
//! both the viewer's dark background and a paper's white one.

use crate::fit::Model;

/// An sRGB colour, 8 bits a channel.
pub type Rgb = [u8; 3];

/// The colour of a model: traditional purple (L* 35), similarity blue (46),
/// variable similarity green (58), affine orange (71).
pub fn model_colour(model: Model) -> Rgb {
    match model {
        Model::Traditional => [0x7B, 0x32, 0x94],
        Model::Similarity => [0x00, 0x72, 0xB2],
        Model::Affine => [0xE6, 0x9F, 0x00],
        Model::VariableSimilarity => [0x00, 0x9E, 0x73],
    }
}

/// The robot's path (figures draw it dashed, black on white).
pub const ROBOT: Rgb = [0xDD, 0xDD, 0xDD];
/// The raw, unmapped human path: light grey.
pub const HUMAN_RAW: Rgb = [0x99, 0x99, 0x99];
/// The unwarped workspace grid under a warp: faint grey.
pub const GRID: Rgb = [0x88, 0x88, 0x88];

/// CIE L* (0–100) of an sRGB colour: its lightness in grey-scale print.
pub fn lightness(colour: Rgb) -> f64 {
    let linear = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let y = 0.2126 * linear(colour[0]) + 0.7152 * linear(colour[1]) + 0.0722 * linear(colour[2]);
    if y > 216.0 / 24389.0 {
        116.0 * y.cbrt() - 16.0
    } else {
        y * 24389.0 / 27.0
    }
}

/// Ink of the uncertainty ellipses in figures: near-black over the
/// model-coloured warps on white.
pub const ELLIPSE_INK: Rgb = [30, 30, 30];

/// Ink of the uncertainty ellipses in the viewer: near-white over the
/// model-coloured warps on its dark background.
pub const ELLIPSE_INK_ON_DARK: Rgb = [240, 240, 240];
