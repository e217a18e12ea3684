//! Stick-figure pictures of a walk, knowing nothing of robots: a [`Frame`] is a set of line
//! segments and dots in world metres (x forward, y up, ground at y = 0) at one instant.
//! [`chronophotograph`] draws many frames in one PNG at their true x positions, older ones
//! lighter, as Marey's gait photographs and the gait papers do; [`animation_gif`] makes one GIF
//! frame per `Frame`. Both keep a 1:1 aspect ratio so that angles and lengths look right.

use crate::font::{self, FontChoice, FontWarning};
use crate::raster::{draw_rgb, gif_index, gif_palette, png_bytes, Area};
use crate::{atomic_write, ReportError};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::borrow::Cow;
use std::path::Path;

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// A straight limb from `a` to `b`, in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Start of the segment, world (x, y), m.
    pub a: (f64, f64),
    /// End of the segment, world (x, y), m.
    pub b: (f64, f64),
    /// Line width, pixels.
    pub width_px: u32,
    /// Line colour.
    pub color: Rgb,
}

/// A filled circle (a joint, a foot contact, the centre of mass), centred in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Dot {
    /// Centre, world (x, y), m.
    pub at: (f64, f64),
    /// Radius, pixels.
    pub radius_px: u32,
    /// Fill colour.
    pub color: Rgb,
}

/// What to draw at time `t_s`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Time of the frame, s; the GIF prints it and the chronophotograph labels frames with it.
    pub t_s: f64,
    /// Limbs to draw.
    pub segments: Vec<Segment>,
    /// Dots to draw over the limbs.
    pub dots: Vec<Dot>,
}

/// A rectangle of the world, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Left edge, m.
    pub x_min: f64,
    /// Right edge, m.
    pub x_max: f64,
    /// Bottom edge, m.
    pub y_min: f64,
    /// Top edge, m.
    pub y_max: f64,
}

/// How the GIF camera moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Camera {
    /// A window `gif_size_px / px_per_m` wide that follows the robot's (smoothed) x; the
    /// vertical range is fixed over the walk. Ground ticks show the motion. Best for long walks.
    #[default]
    Follow,
    /// One window over the whole walk (`window`, or all frames), scaled to fit the GIF.
    Fixed,
}

/// How to draw frames.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureSpec {
    /// Title printed at the top of the chronophotograph and in the GIF's top-right corner (no text
    /// when no font is loaded).
    pub title: String,
    /// Draw the ground line y = 0 with distance ticks (every 0.1 m or coarser).
    pub ground: bool,
    /// World window; `None` means the bounding box of all frames (and the ground) plus a margin.
    pub window: Option<Window>,
    /// Scale of the chronophotograph, and of the following camera (reduced if the walk's height
    /// would not fit the GIF).
    pub px_per_m: f64,
    /// Width and height of the GIF.
    pub gif_size_px: (u32, u32),
    /// How the GIF's window moves.
    pub camera: Camera,
    /// Font for the title and labels.
    pub font: FontChoice,
}

impl PictureSpec {
    /// Ground drawn, automatic window, 400 px/m, a 640x360 following GIF, system font.
    pub fn new(title: impl Into<String>) -> Self {
        PictureSpec {
            title: title.into(),
            ground: true,
            window: None,
            px_per_m: 400.0,
            gif_size_px: (640, 360),
            camera: Camera::Follow,
            font: FontChoice::Auto,
        }
    }
}

/// Longest side of a chronophotograph; the scale is reduced to fit.
pub const MAX_CHRONO_SIDE_PX: u32 = 4096;
/// Most frames one GIF may hold; subsample longer walks before calling.
pub const MAX_GIF_FRAMES: usize = 1000;

/// Blank border around the drawing, in pixels.
const PAD: f64 = 10.0;
const TITLE_BAND: f64 = 30.0;
const LABEL_BAND: f64 = 24.0;
/// Pixel coordinates are clamped to this so absurd inputs cannot make the rasteriser walk
/// billions of pixels.
const PX_LIMIT: f64 = 20_000.0;

/// Maps world metres to pixels: `x_px = left + (x - x0) * scale`, `y_px = top + (y1 - y) * scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct View {
    x0: f64,
    y1: f64,
    scale: f64,
    left: f64,
    top: f64,
}

impl View {
    fn px(&self, (x, y): (f64, f64)) -> Option<(i32, i32)> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let px = (self.left + (x - self.x0) * self.scale).clamp(-PX_LIMIT, PX_LIMIT);
        let py = (self.top + (self.y1 - y) * self.scale).clamp(-PX_LIMIT, PX_LIMIT);
        Some((px.round() as i32, py.round() as i32))
    }
}

/// Draws all `frames` in one PNG at their real positions, older frames lighter, with the
/// ground and the time under some frames (as many as fit without overlapping).
pub fn chronophotograph(
    path: impl AsRef<Path>,
    frames: &[Frame],
    spec: &PictureSpec,
) -> Result<Option<FontWarning>, ReportError> {
    let path = path.as_ref();
    if frames.is_empty() {
        return Err(spec_err(path, "no frames to draw"));
    }
    check_scale(path, spec.px_per_m)?;
    let win = window_for(path, spec, frames)?;
    let text = font::resolve(&spec.font);
    let (w, h, view) = chrono_layout(&win, spec.px_per_m, text.family.is_some());
    let rgb = draw_rgb(path, w, h, |root| {
        draw_chrono(root, frames, spec, &win, &view, w, text.family).map_err(|e| e.to_string())
    })?;
    atomic_write(path, &png_bytes(path, w, h, &rgb)?)?;
    Ok(text.warning)
}

/// Writes an animated GIF, one GIF frame per `Frame`, each shown `frame_delay_ms` (rounded to
/// the GIF's 10 ms unit), looping, with the time in the top-left corner.
pub fn animation_gif(
    path: impl AsRef<Path>,
    frames: &[Frame],
    spec: &PictureSpec,
    frame_delay_ms: u32,
) -> Result<Option<FontWarning>, ReportError> {
    let path = path.as_ref();
    if frames.is_empty() {
        return Err(spec_err(path, "no frames to draw"));
    }
    if frames.len() > MAX_GIF_FRAMES {
        return Err(spec_err(
            path,
            &format!(
                "{} frames is more than {MAX_GIF_FRAMES}; subsample the walk",
                frames.len()
            ),
        ));
    }
    check_scale(path, spec.px_per_m)?;
    let (w, h) = spec.gif_size_px;
    crate::raster::check_size(path, w, h)?;
    let win = window_for(path, spec, frames)?;
    let text = font::resolve(&spec.font);
    let views = gif_views(&win, frames, spec, text.family.is_some());

    let palette = gif_palette();
    let render = |e: &dyn std::fmt::Display| crate::raster::render_err(path, e);
    let mut out = Vec::new();
    {
        // Sizes were checked against MAX_SIDE_PX, well under u16::MAX.
        let mut enc =
            gif::Encoder::new(&mut out, w as u16, h as u16, &palette).map_err(|e| render(&e))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| render(&e))?;
        let delay = ((frame_delay_ms as u64 + 5) / 10).clamp(1, u16::MAX as u64) as u16;
        for (frame, view) in frames.iter().zip(&views) {
            let rgb = draw_rgb(path, w, h, |root| {
                draw_gif_frame(root, frame, spec, view, (w, h), text.family)
                    .map_err(|e| e.to_string())
            })?;
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .map(|p| gif_index(p[0], p[1], p[2]))
                .collect();
            let gif_frame = gif::Frame {
                width: w as u16,
                height: h as u16,
                delay,
                buffer: Cow::Owned(indices),
                ..gif::Frame::default()
            };
            enc.write_frame(&gif_frame).map_err(|e| render(&e))?;
        }
        enc.into_inner().map_err(|e| render(&e))?;
    }
    atomic_write(path, &out)?;
    Ok(text.warning)
}

fn spec_err(path: &Path, message: &str) -> ReportError {
    ReportError::Spec {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

fn check_scale(path: &Path, px_per_m: f64) -> Result<(), ReportError> {
    if !(px_per_m.is_finite() && px_per_m > 0.0) {
        return Err(spec_err(
            path,
            &format!("px_per_m must be positive, not {px_per_m}"),
        ));
    }
    Ok(())
}

/// The finite bounding box of some frames' segment ends and dot centres.
fn bounds<'a>(frames: impl IntoIterator<Item = &'a Frame>) -> Option<Window> {
    let mut b: Option<Window> = None;
    for f in frames {
        let ends = f.segments.iter().flat_map(|s| [s.a, s.b]);
        for (x, y) in ends.chain(f.dots.iter().map(|d| d.at)) {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            b = Some(match b {
                None => Window {
                    x_min: x,
                    x_max: x,
                    y_min: y,
                    y_max: y,
                },
                Some(w) => Window {
                    x_min: w.x_min.min(x),
                    x_max: w.x_max.max(x),
                    y_min: w.y_min.min(y),
                    y_max: w.y_max.max(y),
                },
            });
        }
    }
    b
}

/// The spec's window, checked, or the frames' bounding box (with the ground) plus a margin.
fn window_for(path: &Path, spec: &PictureSpec, frames: &[Frame]) -> Result<Window, ReportError> {
    if let Some(w) = spec.window {
        let ok = [w.x_min, w.x_max, w.y_min, w.y_max]
            .iter()
            .all(|v| v.is_finite())
            && w.x_max > w.x_min
            && w.y_max > w.y_min;
        if !ok {
            return Err(spec_err(path, &format!("bad window {w:?}")));
        }
        return Ok(w);
    }
    let Some(mut b) = bounds(frames) else {
        // Nothing finite to show: a 1 m square over the origin still shows the ground.
        return Ok(Window {
            x_min: -0.5,
            x_max: 0.5,
            y_min: -0.1,
            y_max: 0.9,
        });
    };
    if spec.ground {
        b.y_min = b.y_min.min(0.0);
        b.y_max = b.y_max.max(0.0);
    }
    // From the height only: a margin from the width would be metres of empty sky and soil
    // above and below a long walk.
    let margin = (0.15 * (b.y_max - b.y_min)).max(0.05);
    Ok(Window {
        x_min: b.x_min - margin,
        x_max: b.x_max + margin,
        y_min: b.y_min - margin,
        y_max: b.y_max + margin,
    })
}

/// Image size and view of a chronophotograph: the window at `px_per_m` (less if the long side
/// would pass MAX_CHRONO_SIDE_PX), centred, with bands for the title and the time labels.
fn chrono_layout(win: &Window, px_per_m: f64, text: bool) -> (u32, u32, View) {
    let (ww, wh) = (win.x_max - win.x_min, win.y_max - win.y_min);
    let max_content = MAX_CHRONO_SIDE_PX as f64 - 2.0 * PAD - TITLE_BAND - LABEL_BAND;
    let scale = px_per_m.min(max_content / ww).min(max_content / wh);
    let (top_band, bottom_band) = if text {
        (TITLE_BAND, LABEL_BAND)
    } else {
        (0.0, 0.0)
    };
    // A tiny window still gets a picture big enough to see; the content is centred in it.
    let w = (ww * scale + 2.0 * PAD).ceil().max(160.0);
    let content_h = (wh * scale).ceil();
    let h = (content_h + 2.0 * PAD + top_band + bottom_band).max(64.0);
    let view = View {
        x0: win.x_min,
        y1: win.y_max,
        scale,
        left: ((w - ww * scale) / 2.0).floor(),
        top: top_band + PAD,
    };
    (w as u32, h as u32, view)
}

/// One view per frame: fixed, or following the robot's smoothed x.
fn gif_views(win: &Window, frames: &[Frame], spec: &PictureSpec, text: bool) -> Vec<View> {
    let (w, h) = (spec.gif_size_px.0 as f64, spec.gif_size_px.1 as f64);
    let top_band = if text { TITLE_BAND } else { 0.0 };
    let (avail_w, avail_h) = (w - 2.0 * PAD, h - 2.0 * PAD - top_band);
    let (ww, wh) = (win.x_max - win.x_min, win.y_max - win.y_min);
    // Both are positive: sizes are at least 16 px and windows have positive extent.
    let (avail_w, avail_h) = (avail_w.max(1.0), avail_h.max(1.0));
    match spec.camera {
        Camera::Fixed => {
            let scale = (avail_w / ww).min(avail_h / wh);
            let view = View {
                x0: win.x_min,
                y1: win.y_max,
                scale,
                left: PAD + (avail_w - ww * scale) / 2.0,
                top: top_band + PAD + (avail_h - wh * scale) / 2.0,
            };
            vec![view; frames.len()]
        }
        Camera::Follow => {
            let scale = spec.px_per_m.min(avail_h / wh);
            let top = top_band + PAD + (avail_h - wh * scale) / 2.0;
            follow_centres(frames, (win.x_min + win.x_max) / 2.0)
                .into_iter()
                .map(|cx| View {
                    x0: cx - (w / 2.0) / scale,
                    y1: win.y_max,
                    scale,
                    left: 0.0,
                    top,
                })
                .collect()
        }
    }
}

/// Each frame's horizontal centre, averaged over neighbouring frames: the raw centre swings
/// with every step and would make the picture shake. Frames with nothing finite keep the
/// previous centre (or `fallback` at the start).
fn follow_centres(frames: &[Frame], fallback: f64) -> Vec<f64> {
    const HALF_SPAN: usize = 7;
    let mut raw = Vec::with_capacity(frames.len());
    let mut last = fallback;
    for f in frames {
        if let Some(b) = bounds([f]) {
            last = (b.x_min + b.x_max) / 2.0;
        }
        raw.push(last);
    }
    let n = raw.len();
    (0..n)
        .map(|i| {
            // Symmetric about i, narrower near the ends: a one-sided window would put the
            // robot off centre at the start and end of the walk.
            let k = HALF_SPAN.min(i).min(n - 1 - i);
            raw[i - k..=i + k].iter().sum::<f64>() / (2 * k + 1) as f64
        })
        .collect()
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// `c` moved toward white: `weight` 1 keeps it, 0 gives white.
fn faded(c: Rgb, weight: f64) -> Rgb {
    let f = |v: u8| {
        (255.0 - (255.0 - v as f64) * weight)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    (f(c.0), f(c.1), f(c.2))
}

fn draw_figure(area: &Area, frame: &Frame, view: &View, weight: f64) -> DrawResult {
    for s in &frame.segments {
        let (Some(a), Some(b)) = (view.px(s.a), view.px(s.b)) else {
            continue;
        };
        let colour = rgb(faded(s.color, weight));
        let width = s.width_px.clamp(1, 64);
        area.draw(&PathElement::new(vec![a, b], colour.stroke_width(width)))?;
        // Round caps, so that thick limbs meet cleanly at the joints.
        if width >= 3 {
            for p in [a, b] {
                area.draw(&Circle::new(p, (width / 2) as i32, colour.filled()))?;
            }
        }
    }
    for d in &frame.dots {
        if let Some(p) = view.px(d.at) {
            let colour = rgb(faded(d.color, weight));
            area.draw(&Circle::new(
                p,
                d.radius_px.clamp(1, 64) as i32,
                colour.filled(),
            ))?;
        }
    }
    Ok(())
}

/// The ground line, the soil under it, and distance ticks; tick labels if `family` is given.
fn draw_ground(
    area: &Area,
    view: &View,
    x_range: (f64, f64),
    bottom_px: i32,
    family: Option<&str>,
) -> DrawResult {
    let (Some(l), Some(r)) = (view.px((x_range.0, 0.0)), view.px((x_range.1, 0.0))) else {
        return Ok(());
    };
    if l.1 < bottom_px {
        area.draw(&Rectangle::new(
            [(l.0, l.1), (r.0, bottom_px)],
            RGBColor(232, 228, 220).filled(),
        ))?;
    }
    // Ticks at least 8 px apart: 0.1 m, 1 m, 10 m, ...
    let mut step = 0.1;
    while step * view.scale < 8.0 && step < 1e9 {
        step *= 10.0;
    }
    let first = (x_range.0 / step).ceil();
    let last = (x_range.1 / step).floor();
    if first.is_finite() && last.is_finite() && last - first < 5000.0 {
        let mut k = first;
        while k <= last {
            let major = (k.rem_euclid(5.0)).abs() < 0.5;
            if let Some(p) = view.px((k * step, 0.0)) {
                let len = if major { 8 } else { 4 };
                area.draw(&PathElement::new(
                    vec![p, (p.0, p.1 + len)],
                    RGBColor(90, 90, 90).stroke_width(1),
                ))?;
                if let (true, Some(f)) = (major, family) {
                    let label = format!("{} m", round_label(k * step));
                    let style = TextStyle::from((f, 12).into_font())
                        .color(&RGBColor(90, 90, 90))
                        .pos(Pos::new(HPos::Center, VPos::Top));
                    area.draw(&Text::new(label, (p.0, p.1 + 10), style))?;
                }
            }
            k += 1.0;
        }
    }
    area.draw(&PathElement::new(
        vec![l, r],
        RGBColor(60, 60, 60).stroke_width(2),
    ))?;
    Ok(())
}

/// Tick positions are k * step, which float arithmetic makes 0.30000000000000004.
fn round_label(v: f64) -> String {
    let r = (v * 10.0).round() / 10.0;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

fn draw_chrono(
    root: &Area,
    frames: &[Frame],
    spec: &PictureSpec,
    win: &Window,
    view: &View,
    width_px: u32,
    family: Option<&str>,
) -> DrawResult {
    root.fill(&WHITE)?;
    let (_, h) = root.dim_in_pixel();
    let content_bottom = (view.top + (win.y_max - win.y_min) * view.scale).round() as i32;
    if spec.ground {
        draw_ground(root, view, (win.x_min, win.x_max), content_bottom, None)?;
    }
    let n = frames.len();
    for (i, frame) in frames.iter().enumerate() {
        // Oldest at a quarter strength, newest at full, drawn last so it is on top.
        let weight = if n == 1 {
            1.0
        } else {
            0.25 + 0.75 * i as f64 / (n - 1) as f64
        };
        draw_figure(root, frame, view, weight)?;
    }
    let Some(f) = family else { return Ok(()) };
    let title = TextStyle::from((f, 20).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    root.draw(&Text::new(
        spec.title.as_str(),
        (width_px as i32 / 2, 6),
        title,
    ))?;
    // Time labels under the frames, skipping any that would overlap the previous one.
    let label_style =
        TextStyle::from((f, 13).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
    let mut last_x = i32::MIN;
    for frame in frames {
        let Some(b) = bounds([frame]) else { continue };
        let Some((x, _)) = view.px(((b.x_min + b.x_max) / 2.0, 0.0)) else {
            continue;
        };
        if x.saturating_sub(last_x) < 64 || x < 0 || x > width_px as i32 {
            continue;
        }
        last_x = x;
        root.draw(&Text::new(
            format!("{:.2} s", frame.t_s),
            (x, h as i32 - 4),
            label_style.clone(),
        ))?;
    }
    Ok(())
}

fn draw_gif_frame(
    root: &Area,
    frame: &Frame,
    spec: &PictureSpec,
    view: &View,
    (w, h): (u32, u32),
    family: Option<&str>,
) -> DrawResult {
    root.fill(&WHITE)?;
    if spec.ground {
        // The visible world x range of this frame's view.
        let x_range = (
            view.x0 - view.left / view.scale,
            view.x0 + (w as f64 - view.left) / view.scale,
        );
        draw_ground(root, view, x_range, h as i32, family)?;
    }
    draw_figure(root, frame, view, 1.0)?;
    if let Some(f) = family {
        let style = TextStyle::from((f, 16).into_font()).pos(Pos::new(HPos::Left, VPos::Top));
        root.draw(&Text::new(format!("t = {:.2} s", frame.t_s), (8, 6), style))?;
        let title = TextStyle::from((f, 16).into_font()).pos(Pos::new(HPos::Right, VPos::Top));
        root.draw(&Text::new(spec.title.as_str(), (w as i32 - 8, 6), title))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::tests::decode_png;
    use crate::test_dir;

    const BLACK_RGB: Rgb = (0, 0, 0);

    /// A stick figure: a 0.5 m leg pair and a trunk, hip at `x`.
    fn walker(t_s: f64, x: f64) -> Frame {
        let hip = (x, 0.5);
        let seg = |a, b| Segment {
            a,
            b,
            width_px: 6,
            color: BLACK_RGB,
        };
        Frame {
            t_s,
            segments: vec![
                seg(hip, (x - 0.1, 0.0)),
                seg(hip, (x + 0.1, 0.0)),
                seg(hip, (x, 0.9)),
            ],
            dots: vec![Dot {
                at: hip,
                radius_px: 5,
                color: (200, 0, 0),
            }],
        }
    }

    fn walk(n: usize, distance_m: f64) -> Vec<Frame> {
        (0..n)
            .map(|i| {
                let s = i as f64 / (n - 1).max(1) as f64;
                walker(s * 10.0, s * distance_m)
            })
            .collect()
    }

    fn pixel(rgb: &[u8], w: u32, (x, y): (i32, i32)) -> [u8; 3] {
        let i = (y as usize * w as usize + x as usize) * 3;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    #[test]
    fn chronophotograph_fades_older_frames_at_true_positions() {
        let dir = test_dir("chrono_fade");
        let path = dir.join("chrono.png");
        let frames = [walker(0.0, 0.0), walker(1.0, 1.0)];
        let mut spec = PictureSpec::new("walk");
        spec.font = FontChoice::Off;
        spec.px_per_m = 100.0;
        assert_eq!(chronophotograph(&path, &frames, &spec).unwrap(), None);
        let (w, h, px) = decode_png(&std::fs::read(&path).unwrap());
        let win = window_for(&path, &spec, &frames).unwrap();
        let (ew, eh, view) = chrono_layout(&win, spec.px_per_m, false);
        assert_eq!((w, h), (ew, eh));
        // 1:1 aspect: the window's width and height map with the same scale.
        assert!((w as f64 - 2.0 * PAD - (win.x_max - win.x_min) * 100.0).abs() < 1.5);
        // The trunk of each figure, halfway up: the old one light grey, the new one black.
        let old = pixel(&px, w, view.px((0.0, 0.7)).unwrap());
        let new = pixel(&px, w, view.px((1.0, 0.7)).unwrap());
        assert!(old.iter().all(|&c| (150..250).contains(&c)), "{old:?}");
        assert!(new.iter().all(|&c| c < 40), "{new:?}");
        // Ground at y = 0 is drawn dark; the sky above the figures is white.
        let ground = pixel(&px, w, view.px((0.5, 0.0)).unwrap());
        assert!(ground.iter().all(|&c| c < 100), "{ground:?}");
        assert_eq!(pixel(&px, w, view.px((0.5, 0.95)).unwrap()), [255; 3]);
    }

    #[test]
    fn auto_window_fits_a_long_walk_and_caps_the_size() {
        let dir = test_dir("chrono_long");
        let path = dir.join("long.png");
        let frames = walk(40, 30.0);
        let mut spec = PictureSpec::new("long walk");
        spec.font = FontChoice::Off;
        chronophotograph(&path, &frames, &spec).unwrap();
        let (w, h, _) = decode_png(&std::fs::read(&path).unwrap());
        assert!(w <= MAX_CHRONO_SIDE_PX && w > 3000, "{w}");
        assert!(h < w / 10, "{w}x{h}");
    }

    #[test]
    fn chronophotograph_with_text_if_a_font_exists() {
        let Some(font) = crate::test_font() else {
            eprintln!("skipped: no system font found");
            return;
        };
        let dir = test_dir("chrono_text");
        let frames = walk(12, 1.5);
        let mut spec = PictureSpec::new("walk");
        spec.font = FontChoice::File(font);
        let with = dir.join("with.png");
        assert_eq!(chronophotograph(&with, &frames, &spec).unwrap(), None);
        spec.font = FontChoice::Off;
        let without = dir.join("without.png");
        chronophotograph(&without, &frames, &spec).unwrap();
        let (w1, h1, _) = decode_png(&std::fs::read(&with).unwrap());
        let (w2, h2, _) = decode_png(&std::fs::read(&without).unwrap());
        // Same width; the title and time-label bands make it taller.
        assert_eq!(w1, w2);
        assert_eq!(h1 as f64, h2 as f64 + TITLE_BAND + LABEL_BAND);
    }

    /// Decodes a GIF into (delay, palette indices) per frame.
    fn decode_gif(bytes: &[u8]) -> (u16, u16, Vec<(u16, Vec<u8>)>) {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(bytes).unwrap();
        let (w, h) = (d.width(), d.height());
        let mut frames = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!((f.width, f.height), (w, h));
            frames.push((f.delay, f.buffer.to_vec()));
        }
        (w, h, frames)
    }

    /// Mean column of the pure-black pixels of a GIF frame.
    fn dark_centre(w: u16, idx: &[u8]) -> f64 {
        let black = gif_index(0, 0, 0);
        let cols: Vec<usize> = idx
            .iter()
            .enumerate()
            .filter(|(_, &c)| c == black)
            .map(|(i, _)| i % w as usize)
            .collect();
        assert!(!cols.is_empty());
        cols.iter().sum::<usize>() as f64 / cols.len() as f64
    }

    #[test]
    fn gif_has_one_frame_per_frame_and_follows_the_robot() {
        let dir = test_dir("gif_follow");
        let path = dir.join("walk.gif");
        let frames = walk(30, 3.0);
        let mut spec = PictureSpec::new("walk");
        spec.font = FontChoice::Off;
        assert_eq!(animation_gif(&path, &frames, &spec, 40).unwrap(), None);
        let (w, h, decoded) = decode_gif(&std::fs::read(&path).unwrap());
        assert_eq!((w, h), (640, 360));
        assert_eq!(decoded.len(), 30);
        assert!(decoded.iter().all(|(delay, _)| *delay == 4));
        // The camera follows: the robot stays near the middle from first frame to last.
        for (_, idx) in [&decoded[0], &decoded[29]] {
            let c = dark_centre(w, idx);
            assert!((c - 320.0).abs() < 60.0, "{c}");
        }
    }

    #[test]
    fn fixed_gif_camera_shows_the_robot_moving() {
        let dir = test_dir("gif_fixed");
        let path = dir.join("walk.gif");
        let frames = walk(5, 3.0);
        let mut spec = PictureSpec::new("walk");
        spec.font = FontChoice::Off;
        spec.camera = Camera::Fixed;
        animation_gif(&path, &frames, &spec, 100).unwrap();
        let (w, _, decoded) = decode_gif(&std::fs::read(&path).unwrap());
        assert_eq!(decoded.len(), 5);
        let first = dark_centre(w, &decoded[0].1);
        let last = dark_centre(w, &decoded[4].1);
        assert!(first < 200.0 && last > 440.0, "{first} {last}");
    }

    #[test]
    fn gif_with_text_if_a_font_exists() {
        let Some(font) = crate::test_font() else {
            eprintln!("skipped: no system font found");
            return;
        };
        let dir = test_dir("gif_text");
        let frames = walk(3, 0.3);
        let mut spec = PictureSpec::new("walk");
        spec.font = FontChoice::File(font);
        let with = dir.join("with.gif");
        assert_eq!(animation_gif(&with, &frames, &spec, 50).unwrap(), None);
        spec.font = FontChoice::File(dir.join("missing.ttf"));
        let without = dir.join("without.gif");
        assert!(animation_gif(&without, &frames, &spec, 50)
            .unwrap()
            .is_some());
        let a = decode_gif(&std::fs::read(&with).unwrap()).2;
        let b = decode_gif(&std::fs::read(&without).unwrap()).2;
        assert_eq!(a.len(), 3);
        assert_ne!(a[0].1, b[0].1, "the time label should change the frame");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let dir = test_dir("picture_bad");
        let png = dir.join("c.png");
        let gif = dir.join("a.gif");
        let spec = PictureSpec {
            font: FontChoice::Off,
            ..PictureSpec::new("bad")
        };
        assert!(chronophotograph(&png, &[], &spec).is_err());
        assert!(animation_gif(&gif, &[], &spec, 40).is_err());
        let too_many = vec![Frame::default(); MAX_GIF_FRAMES + 1];
        let err = animation_gif(&gif, &too_many, &spec, 40).unwrap_err();
        assert!(err.to_string().contains("a.gif"), "{err}");
        let frames = walk(2, 1.0);
        let flat = Window {
            x_min: 1.0,
            x_max: 1.0,
            y_min: 0.0,
            y_max: 1.0,
        };
        for bad in [
            PictureSpec {
                px_per_m: 0.0,
                ..spec.clone()
            },
            PictureSpec {
                px_per_m: f64::NAN,
                ..spec.clone()
            },
            PictureSpec {
                window: Some(flat),
                ..spec.clone()
            },
        ] {
            assert!(chronophotograph(&png, &frames, &bad).is_err());
            assert!(animation_gif(&gif, &frames, &bad, 40).is_err());
        }
        let small = PictureSpec {
            gif_size_px: (0, 360),
            ..spec.clone()
        };
        assert!(animation_gif(&gif, &frames, &small, 40).is_err());
        assert!(!png.exists() && !gif.exists());
        // Frames with nothing finite, or absurd coordinates, still draw.
        let mut weird = walker(0.0, 0.0);
        weird.segments[0].a = (f64::NAN, 0.0);
        weird.segments[1].b = (1e12, -1e12);
        weird.dots[0].radius_px = u32::MAX;
        weird.segments[2].width_px = u32::MAX;
        let nothing = Frame {
            t_s: f64::NAN,
            ..Frame::default()
        };
        let fixed = PictureSpec {
            window: Some(Window {
                x_min: -1.0,
                x_max: 1.0,
                y_min: -0.1,
                y_max: 1.0,
            }),
            ..spec.clone()
        };
        chronophotograph(&png, &[nothing.clone(), weird.clone()], &fixed).unwrap();
        animation_gif(&gif, &[nothing.clone(), weird], &fixed, 40).unwrap();
        chronophotograph(&png, std::slice::from_ref(&nothing), &spec).unwrap();
        animation_gif(&gif, &[nothing], &spec, 0).unwrap();
    }
}
