//! The pictures of an evaluation walk (`biped eval`; the walks of section 4.3, which the
//! paper shows as plots only): a chronophotograph of two gait periods from the middle of the
//! walk, as gait papers show one, an overview of the whole walk, and an animated GIF, drawn
//! from the skeletons a [`crate::Recording`] took. The right leg is red, the left blue, the
//! cart grey and the torso black and thicker.

use biped_report::{Dot, Frame, PictureSpec, Segment, MAX_GIF_FRAMES};
use biped_sim::Skeleton;

/// Skeletons are recorded this often (every 10 control periods of 10 ms) for the pictures.
pub const SKELETON_INTERVAL_S: f64 = 0.1;

/// A part's colour: by side for the legs, grey for the cart, black otherwise.
fn part_color(name: &str) -> (u8, u8, u8) {
    if name.starts_with("right") {
        (200, 40, 40)
    } else if name.starts_with("left") {
        (40, 70, 200)
    } else if name == "cart" {
        (120, 120, 120)
    } else {
        (20, 20, 20)
    }
}

/// One skeleton at `t_s` as a picture's frame.
pub fn frame(t_s: f64, skeleton: &Skeleton) -> Frame {
    let segments = skeleton
        .segments
        .iter()
        .map(|(name, a, b)| Segment {
            a: (a[0], a[1]),
            b: (b[0], b[1]),
            width_px: if *name == "torso" { 5 } else { 3 },
            color: part_color(name),
        })
        .collect();
    let dots = skeleton
        .wheels
        .iter()
        .map(|(c, _r)| Dot {
            at: (c[0], c[1]),
            radius_px: 6,
            color: (90, 90, 90),
        })
        .collect();
    Frame {
        t_s,
        segments,
        dots,
    }
}

/// Two gait periods of `period_s` from the middle of the walk, a frame every skeleton
/// (0.1 s): the first frame's time and the frames. `skeletons` must not be empty.
pub fn close_up(skeletons: &[(f64, Skeleton)], period_s: f64) -> (f64, Vec<Frame>) {
    let mid = skeletons.len() / 2;
    let span = ((2.0 * period_s) / SKELETON_INTERVAL_S).round() as usize;
    let start = mid.saturating_sub(span / 2);
    let frames = skeletons[start..(start + span).min(skeletons.len())]
        .iter()
        .map(|(t, s)| frame(*t, s))
        .collect();
    (skeletons[start].0, frames)
}

/// About `count` frames evenly spread over the whole walk: the skeletons taken (one every
/// how many) and the frames.
pub fn spread(skeletons: &[(f64, Skeleton)], count: usize) -> (usize, Vec<Frame>) {
    let every = (skeletons.len() / count).max(1);
    let frames = skeletons
        .iter()
        .step_by(every)
        .map(|(t, s)| frame(*t, s))
        .collect();
    (every, frames)
}

/// One picture of a walk: the file it is written to, its frames and how it is drawn.
pub struct Picture {
    /// The file name (`walk.png`).
    pub file: &'static str,
    /// The stick figures drawn.
    pub frames: Vec<Frame>,
    /// The title and scale.
    pub spec: PictureSpec,
    /// `None` for a chronophotograph (every frame in one image), or an animated GIF's delay
    /// between frames, in ms.
    pub animation_delay_ms: Option<u32>,
}

/// The pictures of a walk of `walk_s` seconds whose gait period is `period_s`, from its
/// skeletons (which must not be empty): a chronophotograph as gait papers show one (two gait
/// periods from the middle of the walk, a frame every 0.1 s), an overview of the whole walk
/// (about 40 frames), and an animated GIF of the whole walk.
pub fn walk_pictures(skeletons: &[(f64, Skeleton)], period_s: f64, walk_s: f64) -> [Picture; 3] {
    let (start_s, close) = close_up(skeletons, period_s);
    let mut close_spec = PictureSpec::new(format!(
        "biped walk: two gait periods from t = {start_s:.1} s, a frame every 0.1 s"
    ));
    close_spec.px_per_m = 600.0;
    let (every, overview) = spread(skeletons, 40);
    let mut overview_spec = PictureSpec::new(format!(
        "biped walk, {} s (a frame every {:.1} s)",
        walk_s,
        every as f64 * SKELETON_INTERVAL_S
    ));
    overview_spec.px_per_m = 300.0;
    let (gif_every, animation) = spread(skeletons, MAX_GIF_FRAMES);
    [
        Picture {
            file: "walk.png",
            frames: close,
            spec: close_spec,
            animation_delay_ms: None,
        },
        Picture {
            file: "walk-overview.png",
            frames: overview,
            spec: overview_spec,
            animation_delay_ms: None,
        },
        Picture {
            file: "walk.gif",
            frames: animation,
            spec: PictureSpec::new("biped walk"),
            animation_delay_ms: Some((gif_every as f64 * 100.0) as u32),
        },
    ]
}
