//! Line plots of a [`Table`] as PNG: each chosen column against the first one, in one or more
//! panels stacked over a shared x axis (fig. 15/16 of the paper show a foot's x and y that way),
//! with a legend, axis labels, tick labels and optional horizontal reference lines such as the
//! -pi/20 posture threshold of fig. 23. Non-finite values break a line instead of being drawn.

use crate::font::{self, FontChoice, FontWarning};
use crate::raster::{draw_rgb, png_bytes, Area};
use crate::{atomic_write, ReportError, Table};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// Series colours (Tableau 10), used in turn.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// A horizontal line across a panel, e.g. a threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// Height of the line, in the panel's y units (those of its columns).
    pub y: f64,
    /// Name of the line in the legend.
    pub label: String,
}

/// One panel of a plot: which columns to draw and how to label the y axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Label of the panel's y axis.
    pub y_label: String,
    /// Column names to draw; empty means every column after the first.
    pub series: Vec<String>,
    /// Horizontal lines drawn dashed across the panel (thresholds).
    pub reference_lines: Vec<RefLine>,
    /// Columns drawn as a dot at each point instead of a line. A noisy series that turns
    /// sharply at every sample (Figure 26's rewards) drawn as a 2 px line gets the long
    /// mitred spikes of plotters' thick polylines, far beyond its values; dots stay where the
    /// values are.
    pub points: Vec<String>,
}

impl Panel {
    /// A panel drawing every column after the first.
    pub fn new(y_label: impl Into<String>) -> Self {
        Panel {
            y_label: y_label.into(),
            series: Vec::new(),
            reference_lines: Vec::new(),
            points: Vec::new(),
        }
    }

    /// Draws these columns (among those drawn) as dots, not lines.
    pub fn points(mut self, names: &[&str]) -> Self {
        self.points = names.iter().map(|s| s.to_string()).collect();
        self
    }

    /// Draws only these columns.
    pub fn series(mut self, names: &[&str]) -> Self {
        self.series = names.iter().map(|s| s.to_string()).collect();
        self
    }

    /// Adds a dashed horizontal line at `y`, named in the legend.
    pub fn reference_line(mut self, y: f64, label: impl Into<String>) -> Self {
        self.reference_lines.push(RefLine {
            y,
            label: label.into(),
        });
        self
    }
}

/// How to draw a table: title, x label, panels top to bottom, image size and font.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Title printed above the panels.
    pub title: String,
    /// Label of the shared x axis (the table's first column).
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Font for the title, labels and legend.
    pub font: FontChoice,
}

impl PlotSpec {
    /// A plot of the given panels, 900 px wide and 420 px tall for one panel, 300 px more for
    /// each further panel.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, panels: Vec<Panel>) -> Self {
        let extra = panels.len().saturating_sub(1).min(20) as u32;
        PlotSpec {
            title: title.into(),
            x_label: x_label.into(),
            panels,
            width_px: 900,
            height_px: 420 + 300 * extra,
            font: FontChoice::Auto,
        }
    }
}

/// Draws `table` as described by `spec` and writes the PNG atomically. Returns a warning,
/// not an error, when no font could be loaded: the plot is then written without any text.
pub fn plot_table(
    path: impl AsRef<Path>,
    table: &Table,
    spec: &PlotSpec,
) -> Result<Option<FontWarning>, ReportError> {
    let path = path.as_ref();
    let spec_err = |message: String| ReportError::Spec {
        path: path.to_path_buf(),
        message,
    };
    table.check().map_err(spec_err)?;
    if spec.panels.is_empty() {
        return Err(spec_err("a plot needs at least one panel".into()));
    }
    // Resolve every panel's columns first so that a typo fails before anything is drawn.
    let mut panel_columns = Vec::with_capacity(spec.panels.len());
    for panel in &spec.panels {
        let cols: Vec<usize> = if panel.series.is_empty() {
            (1..table.columns.len()).collect()
        } else {
            let mut cols = Vec::new();
            for name in &panel.series {
                let i = table.column_index(name).ok_or_else(|| {
                    spec_err(format!(
                        "no column {name:?} (columns: {})",
                        table.columns.join(", ")
                    ))
                })?;
                cols.push(i);
            }
            cols
        };
        panel_columns.push(cols);
    }

    let text = font::resolve(&spec.font);
    let (w, h) = (spec.width_px, spec.height_px);
    let rgb = draw_rgb(path, w, h, |root| {
        draw_plot(root, table, spec, &panel_columns, text.family).map_err(|e| e.to_string())
    })?;
    atomic_write(path, &png_bytes(path, w, h, &rgb)?)?;
    Ok(text.warning)
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// One panel's chart: x and y in the table's units.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draw the whole figure: the white background, the title (when there is a font) and each
/// panel in turn, stacked over the shared x range.
fn draw_plot(
    root: &Area,
    table: &Table,
    spec: &PlotSpec,
    panel_columns: &[Vec<usize>],
    family: Option<&str>,
) -> DrawResult {
    root.fill(&WHITE)?;
    let body = match family {
        Some(f) => root.titled(&spec.title, (f, 22))?,
        None => root.clone(),
    };
    let areas = body.split_evenly((spec.panels.len(), 1));
    let x_range = padded_range(table.rows.iter().map(|r| r[0]));
    for (k, ((panel, cols), area)) in spec
        .panels
        .iter()
        .zip(panel_columns)
        .zip(&areas)
        .enumerate()
    {
        let last = k + 1 == spec.panels.len();
        draw_panel(area, table, spec, panel, cols, x_range, last, family)?;
    }
    Ok(())
}

/// Draw one panel: its axes and mesh, its columns, its reference lines and its legend. `last`
/// says it is the bottom panel, the one that carries the x axis description.
#[allow(clippy::too_many_arguments)]
fn draw_panel(
    area: &Area,
    table: &Table,
    spec: &PlotSpec,
    panel: &Panel,
    cols: &[usize],
    x_range: (f64, f64),
    last: bool,
    family: Option<&str>,
) -> DrawResult {
    let ys = cols
        .iter()
        .flat_map(|&c| table.rows.iter().map(move |r| r[c]))
        .chain(panel.reference_lines.iter().map(|l| l.y));
    let y_range = padded_range(ys);
    let mut chart = build_panel_chart(area, x_range, y_range, last, family)?;
    draw_panel_mesh(&mut chart, spec, panel, last, family)?;
    draw_panel_columns(&mut chart, table, panel, cols)?;
    draw_reference_lines(&mut chart, panel, x_range)?;
    if let Some(f) = family {
        chart
            .configure_series_labels()
            .label_font((f, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// The panel's chart over `x_range` by `y_range`, with label areas sized for text when there
/// is a font.
fn build_panel_chart<'a, 'b>(
    area: &'a Area<'b>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    last: bool,
    family: Option<&str>,
) -> Result<Chart<'a, 'b>, Box<dyn std::error::Error>> {
    let mut builder = ChartBuilder::on(area);
    builder.margin(12);
    // Without text there is nothing to put in the label areas, but a few pixels keep the
    // axis lines visible.
    if family.is_some() {
        builder
            .x_label_area_size(if last { 45 } else { 28 })
            .y_label_area_size(75);
    } else {
        builder.x_label_area_size(4).y_label_area_size(4);
    }
    Ok(builder.build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?)
}

/// Draw the panel's mesh, with tick labels and axis descriptions when there is a font.
fn draw_panel_mesh(
    chart: &mut Chart,
    spec: &PlotSpec,
    panel: &Panel,
    last: bool,
    family: Option<&str>,
) -> DrawResult {
    let mut mesh = chart.configure_mesh();
    // A few faint lines between labelled ones; plotters' default of ten is a dense mesh.
    mesh.light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(2);
    match family {
        Some(f) => {
            mesh.y_desc(panel.y_label.as_str())
                .label_style((f, 14))
                .axis_desc_style((f, 16));
            if last {
                mesh.x_desc(spec.x_label.as_str());
            }
        }
        // Tick labels are text; with no font plotters would fail drawing them.
        None => {
            mesh.x_labels(0).y_labels(0);
        }
    }
    mesh.draw()?;
    Ok(())
}

/// Draw each of the panel's columns against column 0, as dots if the panel lists it among its
/// points, else as lines broken at non-finite values; each gets a legend entry.
fn draw_panel_columns(
    chart: &mut Chart,
    table: &Table,
    panel: &Panel,
    cols: &[usize],
) -> DrawResult {
    for (n, &c) in cols.iter().enumerate() {
        let colour = COLOURS[n % COLOURS.len()];
        let runs = finite_runs(table, c);
        if panel.points.iter().any(|p| *p == table.columns[c]) {
            let dots = runs
                .into_iter()
                .flatten()
                .map(|p| Circle::new(p, 1, colour.filled()));
            chart
                .draw_series(dots)?
                .label(table.columns[c].as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
            continue;
        }
        // The first run carries the legend entry, even when empty, so that a column with no
        // finite values still shows up in the legend.
        for (j, run) in runs.into_iter().enumerate() {
            // Segment by segment: a 2-pixel path is drawn as one polygon with mitred joins,
            // and where a dense curve turns sharply (a learning curve of hundreds of episodes)
            // the mitres shoot far past the data, even past the frame. Separate segments have
            // no joins.
            let segments = run
                .windows(2)
                .map(|w| PathElement::new(vec![w[0], w[1]], colour.stroke_width(2)))
                .collect::<Vec<_>>();
            let drawn = chart.draw_series(segments)?;
            if j == 0 {
                drawn
                    .label(table.columns[c].as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
        }
    }
    Ok(())
}

/// Draw the panel's finite reference lines dashed across `x_range`, each with a legend entry.
fn draw_reference_lines(chart: &mut Chart, panel: &Panel, x_range: (f64, f64)) -> DrawResult {
    for line in &panel.reference_lines {
        if !line.y.is_finite() {
            continue;
        }
        let style = RGBColor(90, 90, 90).stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x_range.0, line.y), (x_range.1, line.y)],
                8,
                5,
                style,
            ))?
            .label(line.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    Ok(())
}

/// The points of column `c` against column 0, split wherever either value is not finite.
/// Always returns at least one (possibly empty) run.
fn finite_runs(table: &Table, c: usize) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for row in &table.rows {
        let (x, y) = (row[0], row[c]);
        if x.is_finite() && y.is_finite() {
            if let Some(run) = runs.last_mut() {
                run.push((x, y));
            }
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs
}

/// The range of the finite `values` with 5 % room each side; a sensible range when there are
/// none or all are equal, and clamped so that its width stays finite.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    const LIMIT: f64 = 1e300;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v.clamp(-LIMIT, LIMIT));
        hi = hi.max(v.clamp(-LIMIT, LIMIT));
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    if lo == hi {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - half, hi + half);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::test_dir;
    use std::f64::consts::PI;

    fn posture_table() -> Table {
        let rows = (0..400)
            .map(|i| {
                let t = i as f64 * 0.045;
                let p = -0.05 + 0.08 * (t * 5.2).sin() * (-t / 9.0).exp();
                let missing = if (100..120).contains(&i) {
                    f64::NAN
                } else {
                    p * 0.5
                };
                vec![t, p, missing]
            })
            .collect();
        Table::new(["t_s", "posture_rad", "half_rad"], rows).unwrap()
    }

    fn posture_spec(font: FontChoice) -> PlotSpec {
        let mut spec = PlotSpec::new(
            "Body posture",
            "t_s",
            vec![Panel::new("posture_rad").reference_line(-PI / 20.0, "-pi/20")],
        );
        spec.font = font;
        spec
    }

    /// Decodes a PNG and returns (width, height, RGB pixels).
    pub(crate) fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let mut reader = png::Decoder::new(bytes).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    #[test]
    fn plot_with_and_without_font() {
        let dir = test_dir("plot_fonts");
        let t = posture_table();
        let off = dir.join("off.png");
        let missing = dir.join("missing.png");
        assert_eq!(
            plot_table(&off, &t, &posture_spec(FontChoice::Off)).unwrap(),
            None
        );
        let warning = plot_table(
            &missing,
            &t,
            &posture_spec(FontChoice::File(dir.join("no-such-font.ttf"))),
        )
        .unwrap()
        .expect("a missing font must give a warning");
        assert!(warning.to_string().contains("no-such-font.ttf"));
        let (w, h, off_px) = decode_png(&std::fs::read(&off).unwrap());
        assert_eq!((w, h), (900, 420));
        // Lines and axes were drawn: the picture is not blank.
        assert!(off_px.iter().any(|&c| c < 128));
        // "No font found" draws exactly what "no text wanted" draws.
        assert_eq!(decode_png(&std::fs::read(&missing).unwrap()).2, off_px);

        let Some(font) = crate::test_font() else {
            eprintln!("skipped the with-font half: no system font found");
            return;
        };
        let with = dir.join("with.png");
        assert_eq!(
            plot_table(&with, &t, &posture_spec(FontChoice::File(font))).unwrap(),
            None
        );
        let (_, _, with_px) = decode_png(&std::fs::read(&with).unwrap());
        assert_ne!(with_px, off_px, "text should change the picture");
    }

    /// The rows of the picture holding a pixel of `colour`.
    fn rows_of(w: u32, px: &[u8], colour: RGBColor) -> Vec<usize> {
        let mut rows: Vec<usize> = px
            .chunks(3)
            .enumerate()
            .filter(|(_, p)| p[0] == colour.0 && p[1] == colour.1 && p[2] == colour.2)
            .map(|(i, _)| i / w as usize)
            .collect();
        rows.dedup();
        rows
    }

    /// A series that jumps between -1 and +1 at every sample, as Figure 26's rewards do,
    /// drawn between two lines at -1 and +1: as dots, and as a thick line too, it stays between
    /// them (drawn as one path, plotters mitred its sharp turns into spikes far outside them).
    #[test]
    fn lines_and_points_draw_no_spikes_outside_the_values() {
        let dir = test_dir("plot_points");
        let rows = (0..2000)
            .map(|i| vec![i as f64, if i % 2 == 0 { 1.0 } else { -1.0 }, 1.0, -1.0])
            .collect();
        let t = Table::new(["step", "r", "rmax", "rmin"], rows).unwrap();
        let band = |panel: Panel| {
            let mut spec = PlotSpec::new("zigzag", "step", vec![panel]);
            spec.font = FontChoice::Off;
            let path = dir.join("zigzag.png");
            plot_table(&path, &t, &spec).unwrap();
            let (w, _, px) = decode_png(&std::fs::read(&path).unwrap());
            let (r, hi, lo) = (
                rows_of(w, &px, COLOURS[0]),
                rows_of(w, &px, COLOURS[1]),
                rows_of(w, &px, COLOURS[2]),
            );
            let (top, bottom) = (hi[0], *lo.last().unwrap());
            (r, top, bottom)
        };
        let (r, top, bottom) = band(Panel::new("r").points(&["r"]));
        assert!(!r.is_empty());
        assert!(
            r.iter().all(|&y| y + 2 >= top && y <= bottom + 2),
            "dots from row {} to {}, the lines at rows {top} and {bottom}",
            r[0],
            r.last().unwrap()
        );
        let (r, top, bottom) = band(Panel::new("r"));
        assert!(
            r.iter().all(|&y| y + 2 >= top && y <= bottom + 2),
            "a thick zigzag line from row {} to {}, the lines at rows {top} and {bottom}",
            r[0],
            r.last().unwrap()
        );
    }

    #[test]
    fn stacked_panels_and_selected_series() {
        let dir = test_dir("plot_panels");
        let rows = (0..100)
            .map(|i| {
                let t = i as f64 * 0.012;
                vec![t, 0.05 * (t * 5.0).sin(), 0.03 * (t * 5.0).cos().max(0.0)]
            })
            .collect();
        let t = Table::new(["t_s", "x_r_m", "y_r_m"], rows).unwrap();
        let mut spec = PlotSpec::new(
            "Right foot",
            "t_s",
            vec![
                Panel::new("x_r_m").series(&["x_r_m"]),
                Panel::new("y_r_m").series(&["y_r_m"]),
            ],
        );
        spec.font = FontChoice::Off;
        let path = dir.join("fig15.png");
        plot_table(&path, &t, &spec).unwrap();
        let (w, h, _) = decode_png(&std::fs::read(&path).unwrap());
        assert_eq!((w, h), (900, 720));
    }

    #[test]
    fn bad_specs_fail_before_touching_the_file() {
        let dir = test_dir("plot_bad_spec");
        let path = dir.join("fig.png");
        std::fs::write(&path, b"previous").unwrap();
        let t = posture_table();
        let mut spec = posture_spec(FontChoice::Off);
        spec.panels[0] = Panel::new("y").series(&["no_such_column"]);
        let err = plot_table(&path, &t, &spec).unwrap_err().to_string();
        assert!(
            err.contains("fig.png") && err.contains("no_such_column"),
            "{err}"
        );
        spec.panels.clear();
        assert!(plot_table(&path, &t, &spec).is_err());
        let mut spec = posture_spec(FontChoice::Off);
        spec.width_px = 0;
        assert!(plot_table(&path, &t, &spec).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"previous");
        let err = plot_table(
            dir.join("nodir").join("f.png"),
            &t,
            &posture_spec(FontChoice::Off),
        )
        .unwrap_err();
        assert!(err.to_string().contains("nodir"), "{err}");
    }

    #[test]
    fn degenerate_data_still_draws() {
        let dir = test_dir("plot_degenerate");
        let cases = [
            Table::new(["t_s", "y"], vec![]).unwrap(),
            Table::new(["t_s"], vec![vec![1.0], vec![2.0]]).unwrap(),
            Table::new(["t_s", "y"], vec![vec![0.0, 3.0], vec![0.0, 3.0]]).unwrap(),
            Table::new(["t_s", "y"], vec![vec![f64::NAN, f64::INFINITY]]).unwrap(),
            Table::new(
                ["t_s", "y"],
                vec![vec![-f64::MAX, f64::MAX], vec![f64::MAX, -f64::MAX]],
            )
            .unwrap(),
        ];
        for (i, t) in cases.iter().enumerate() {
            let path = dir.join(format!("case{i}.png"));
            let mut spec = PlotSpec::new("degenerate", "t_s", vec![Panel::new("y")]);
            spec.font = FontChoice::Off;
            plot_table(&path, t, &spec).unwrap();
            decode_png(&std::fs::read(&path).unwrap());
        }
    }

    #[test]
    fn ranges() {
        assert_eq!(padded_range([].into_iter()), (0.0, 1.0));
        assert_eq!(padded_range([0.0].into_iter()), (-1.0, 1.0));
        assert_eq!(
            padded_range([0.0, 10.0, f64::NAN].into_iter()),
            (-0.5, 10.5)
        );
        let (lo, hi) = padded_range([-f64::MAX, f64::MAX].into_iter());
        assert!((hi - lo).is_finite());
    }
}
