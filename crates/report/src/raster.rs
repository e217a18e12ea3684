//! In-memory rasters: drawing with plotters into an RGB buffer and encoding it as PNG or as GIF
//! frames. Images are encoded to bytes here and written with `atomic_write`, so a failed or
//! interrupted render never leaves a half-written picture where the old one was.

use crate::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Largest width or height accepted for any picture, to keep files and memory reasonable.
pub const MAX_SIDE_PX: u32 = 8192;

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

pub(crate) fn render_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Render {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub(crate) fn check_size(path: &Path, w: u32, h: u32) -> Result<(), ReportError> {
    if w < 16 || h < 16 || w > MAX_SIDE_PX || h > MAX_SIDE_PX {
        return Err(ReportError::Spec {
            path: path.to_path_buf(),
            message: format!("picture size {w}x{h} px is outside 16..={MAX_SIDE_PX} px"),
        });
    }
    Ok(())
}

/// Runs `draw` on a white `w` x `h` canvas and returns its RGB pixels, row by row.
pub(crate) fn draw_rgb(
    path: &Path,
    w: u32,
    h: u32,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<Vec<u8>, ReportError> {
    check_size(path, w, h)?;
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root).map_err(|e| render_err(path, e))?;
        root.present().map_err(|e| render_err(path, e))?;
    }
    Ok(buf)
}

/// Encodes RGB pixels as an 8-bit RGB PNG.
pub(crate) fn png_bytes(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<Vec<u8>, ReportError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(|e| render_err(path, e))?;
    writer
        .write_image_data(rgb)
        .map_err(|e| render_err(path, e))?;
    writer.finish().map_err(|e| render_err(path, e))?;
    Ok(out)
}

/// A fixed 256-colour palette: a 6x6x6 colour cube plus 40 greys. Line drawings on white need
/// few colours, and a fixed palette is fast, deterministic and shared by all frames (one global
/// colour table), unlike per-frame quantisation.
pub(crate) fn gif_palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..6u32 {
        for g in 0..6u32 {
            for b in 0..6u32 {
                p.extend([r * 51, g * 51, b * 51].map(|c| c as u8));
            }
        }
    }
    for i in 0..40u32 {
        p.extend([(i * 255 / 39) as u8; 3]);
    }
    p
}

/// Palette index of the nearest [`gif_palette`] entry (greys for near-neutral pixels, so that
/// anti-aliased black text stays smooth).
pub(crate) fn gif_index(r: u8, g: u8, b: u8) -> u8 {
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    if max - min < 16 {
        let mean = (r as u32 + g as u32 + b as u32) / 3;
        216 + ((mean * 39 + 127) / 255) as u8
    } else {
        let q = |c: u8| (c as u32 + 25) / 51;
        (q(r) * 36 + q(g) * 6 + q(b)) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_maps_its_own_colours_to_near_themselves() {
        let p = gif_palette();
        assert_eq!(p.len(), 256 * 3);
        for (i, c) in p.chunks(3).enumerate() {
            let j = gif_index(c[0], c[1], c[2]) as usize;
            // Cube greys (51, 102, ...) fall on the finer grey ramp, a few levels off.
            for k in 0..3 {
                let d = (p[j * 3 + k] as i32 - c[k] as i32).abs();
                assert!(d <= 3, "entry {i} mapped to {j}");
            }
        }
        assert_eq!(gif_index(255, 255, 255), 255);
        assert_eq!(gif_index(0, 0, 0), 216);
        assert_eq!(gif_index(255, 0, 0), 180);
    }

    #[test]
    fn sizes_out_of_range_are_refused() {
        let p = Path::new("x.png");
        assert!(check_size(p, 0, 100).is_err());
        assert!(check_size(p, 100, MAX_SIDE_PX + 1).is_err());
        assert!(check_size(p, 640, 360).is_ok());
    }
}
