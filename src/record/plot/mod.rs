//! Line charts written as SVG text by hand, rasterised to PNG with resvg, and the plots
//! of a triaxial run.
//!
//! ```text
//!  Chart { title, x_label, y_label, series: [Series { name, points, style }] }
//!     |-> to_svg(width, height): frame, nice ticks with labels, grid, axis titles,
//!     |                          lines / dashed lines / markers, legend, title
//!     |-> to_png(svg, path):     resvg + system fonts (fontdb) -> PNG of the SVG's size
//!     '-> save(stem):            stem.svg and stem.png
//!  triaxial_plots(run_dir): series.csv (stage 2 rows) -> q, void_ratio, eps_v (.svg, .png)
//! ```
//!
//! Robustness: non-finite points are skipped (a line is broken there, never joined
//! across the gap); a chart without a single finite point still renders, with the note
//! "no data"; a degenerate range (one value) is widened around it; sizes are clamped to
//! [`MIN_SIZE`, `MAX_SIZE`]. Nothing here panics on any input.
//!
//! Fonts: the PNG's text is drawn with the system fonts (`fontdb::Database::
//! load_system_fonts`, loaded once per process). DejaVu Sans is preferred, then Liberation
//! Sans, Arial, Helvetica, Noto Sans, FreeSans, then any face found. If the machine has
//! no font at all the PNG still renders, lines and markers included, but without any
//! text (see [`font_family`]); the SVG is unaffected and names the families for a
//! browser. CI installs DejaVu with `ci/install-fonts.sh`.

use resvg::tiny_skia;
use resvg::usvg::{self, fontdb};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// Width of the charts written by [`Chart::save`], px.
pub const DEFAULT_WIDTH: u32 = 800;
/// Height of the charts written by [`Chart::save`], px.
pub const DEFAULT_HEIGHT: u32 = 560;
/// Smallest width or height of a chart, px (smaller requests are raised to it).
pub const MIN_SIZE: u32 = 120;
/// Largest width or height of a chart, px (larger requests are lowered to it).
pub const MAX_SIZE: u32 = 8000;

/// The font families named in the SVG, in order of preference.
const FONT_FAMILIES: &[&str] = &[
    "DejaVu Sans",
    "Liberation Sans",
    "Arial",
    "Helvetica",
    "Noto Sans",
    "FreeSans",
];

/// Line colours, by series index (Tableau 10).
const PALETTE: &[&str] = &[
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
];

const TITLE_SIZE: f64 = 18.0;
const LABEL_SIZE: f64 = 15.0;
const TICK_SIZE: f64 = 13.0;
const LEGEND_SIZE: f64 = 13.0;
/// Mean advance of a character of the sans-serif fonts, in units of the font size
/// (used to size the legend box and the margin of the y tick labels).
const CHAR_WIDTH: f64 = 0.6;

/// Errors of the plots. Each renders as one line naming the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A file could not be read.
    #[error("cannot read {path}: {err}")]
    Read {
        /// File.
        path: String,
        /// OS error.
        err: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {path}: {err}")]
    Write {
        /// File.
        path: String,
        /// OS error.
        err: std::io::Error,
    },
    /// A CSV file is malformed (a ragged row, a cell that is not a number).
    #[error("{path}: {msg}")]
    Csv {
        /// File.
        path: String,
        /// What is wrong, with the line and the column.
        msg: String,
    },
    /// A CSV file lacks a column the plot needs.
    #[error("{path}: no column `{column}` in the header (has: {header})")]
    MissingColumn {
        /// File.
        path: String,
        /// Missing column.
        column: &'static str,
        /// The header as found.
        header: String,
    },
    /// A triaxial series has no shear rows.
    #[error("{path}: no shear rows (stage 2): the run did not reach the shear stage")]
    NoShearRows {
        /// File.
        path: String,
    },
    /// resvg could not parse the SVG (a bug of this module if it came from [`Chart::to_svg`]).
    #[error("cannot parse the SVG for {path}: {msg}")]
    Svg {
        /// Target PNG.
        path: String,
        /// Parser message.
        msg: String,
    },
    /// The SVG could not be rasterised or encoded.
    #[error("cannot render {path}: {msg}")]
    Render {
        /// Target PNG.
        path: String,
        /// What failed.
        msg: String,
    },
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A solid line through the points in their order.
    Line,
    /// A dashed line (e.g. a fitted line).
    Dashed,
    /// A marker at each point, no line (scatter points).
    Markers,
    /// A filled, translucent region: the points are its outline (for a band between two
    /// curves, the upper one forward and the lower one back, as [`Series::band`] makes).
    Band,
}

/// One named series of (x, y) points.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points, in drawing order; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
    /// Palette index of its colour; `None` = its index in the chart (so series that
    /// belong together, e.g. a code's points and its fitted line, can share a colour).
    pub color: Option<usize>,
}

impl Series {
    /// A solid line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Line,
            color: None,
        }
    }

    /// A dashed line.
    pub fn dashed(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Dashed,
            color: None,
        }
    }

    /// Markers only.
    pub fn markers(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Markers,
            color: None,
        }
    }

    /// The region between `lower` and `upper`, two curves sampled at the same x (a
    /// replica envelope); drawn under the lines.
    pub fn band(name: impl Into<String>, lower: &[(f64, f64)], upper: &[(f64, f64)]) -> Self {
        let points = upper.iter().copied().chain(lower.iter().rev().copied()).collect();
        Series {
            name: name.into(),
            points,
            style: Style::Band,
            color: None,
        }
    }

    /// The same series drawn in palette colour `index`.
    pub fn colored(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    fn finite(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    }
}

/// A line chart: title, axis titles (with their units, e.g. "q (MPa)"), series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// Title of the x axis, with its unit.
    pub x_label: String,
    /// Title of the y axis, with its unit.
    pub y_label: String,
    /// Series, coloured and listed in the legend by index; drawn in order, lines first
    /// and markers over them.
    pub series: Vec<Series>,
    /// Fixed x range; `None` (or an invalid range: not finite, or lo >= hi, or a span
    /// below 1e-9 of the magnitude) = from the data, widened to ticks.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` (or an invalid range) = from the data, widened to ticks.
    pub y_range: Option<(f64, f64)>,
}

impl Chart {
    /// A chart without series.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Chart::default()
        }
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// The chart as a standalone SVG document of `width` x `height` px (each clamped to
    /// [`MIN_SIZE`, `MAX_SIZE`]).
    pub fn to_svg(&self, width: u32, height: u32) -> String {
        let w = f64::from(width.clamp(MIN_SIZE, MAX_SIZE));
        let h = f64::from(height.clamp(MIN_SIZE, MAX_SIZE));
        let (xb, yb) = self.data_bounds();
        let has_data = xb.is_some();
        let xa = Axis::new(self.x_range, xb);
        let ya = Axis::new(self.y_range, yb);

        // Layout: the left margin holds the y tick labels and the y title.
        let y_tick_chars = ya.ticks.iter().map(|(_, s)| s.chars().count()).max().unwrap_or(1);
        let left = (8.0 + LABEL_SIZE * 1.4 + 10.0 + y_tick_chars as f64 * TICK_SIZE * CHAR_WIDTH).min(0.4 * w);
        let right = 24.0_f64.min(0.1 * w);
        let top = if self.title.is_empty() {
            16.0
        } else {
            14.0 + TITLE_SIZE * 1.6
        };
        let bottom = 10.0 + TICK_SIZE * 1.5 + LABEL_SIZE * 1.6;
        let plot = Rect {
            x0: left,
            x1: (w - right).max(left + 10.0),
            y0: top.min(0.3 * h),
            y1: (h - bottom).max(top.min(0.3 * h) + 10.0),
        };
        let sx = |x: f64| clamp_px(plot.x0 + (x - xa.lo) / (xa.hi - xa.lo) * (plot.x1 - plot.x0));
        let sy = |y: f64| clamp_px(plot.y1 - (y - ya.lo) / (ya.hi - ya.lo) * (plot.y1 - plot.y0));

        let fonts = FONT_FAMILIES
            .iter()
            .map(|f| format!("'{f}'"))
            .chain(std::iter::once("sans-serif".to_string()))
            .collect::<Vec<_>>()
            .join(", ");
        let mut s = String::with_capacity(16 * 1024);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{fonts}">"#
        );
        let _ = writeln!(s, "<title>{}</title>", esc(&self.title));
        let _ = writeln!(s, r#"<rect x="0" y="0" width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<defs><clipPath id="plot-area"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath></defs>"#,
            plot.x0,
            plot.y0,
            plot.x1 - plot.x0,
            plot.y1 - plot.y0
        );

        // Grid and ticks.
        let _ = writeln!(s, r##"<g class="grid" stroke="#e0e0e0" stroke-width="1">"##);
        for (v, _) in &xa.ticks {
            let x = sx(*v);
            let _ = writeln!(
                s,
                r#"<line x1="{x:.2}" y1="{:.2}" x2="{x:.2}" y2="{:.2}"/>"#,
                plot.y0, plot.y1
            );
        }
        for (v, _) in &ya.ticks {
            let y = sy(*v);
            let _ = writeln!(
                s,
                r#"<line x1="{:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}"/>"#,
                plot.x0, plot.x1
            );
        }
        s.push_str("</g>\n");
        let _ = writeln!(
            s,
            r#"<g class="ticks" stroke="black" stroke-width="1" font-size="{TICK_SIZE}" fill="black">"#
        );
        for (v, label) in &xa.ticks {
            let x = sx(*v);
            let _ = writeln!(
                s,
                r#"<line x1="{x:.2}" y1="{:.2}" x2="{x:.2}" y2="{:.2}"/><text x="{x:.2}" y="{:.2}" text-anchor="middle" stroke="none">{}</text>"#,
                plot.y1,
                plot.y1 + 5.0,
                plot.y1 + 6.0 + TICK_SIZE,
                esc(label)
            );
        }
        for (v, label) in &ya.ticks {
            let y = sy(*v);
            let _ = writeln!(
                s,
                r#"<line x1="{:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}"/><text x="{:.2}" y="{:.2}" text-anchor="end" stroke="none">{}</text>"#,
                plot.x0 - 5.0,
                plot.x0,
                plot.x0 - 8.0,
                y + 0.35 * TICK_SIZE,
                esc(label)
            );
        }
        s.push_str("</g>\n");

        // Series, clipped to the plot area.
        s.push_str("<g class=\"series\" clip-path=\"url(#plot-area)\">\n");
        // Bands first, then lines, markers on top; colours and classes by series index.
        let bands = self.series.iter().enumerate().filter(|(_, se)| se.style == Style::Band);
        let lines = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, se)| matches!(se.style, Style::Line | Style::Dashed));
        let markers = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, se)| se.style == Style::Markers);
        for (k, se) in bands.chain(lines).chain(markers) {
            let color = PALETTE[se.color.unwrap_or(k) % PALETTE.len()];
            let _ = writeln!(s, r#"<g class="series-{k}"><desc>{}</desc>"#, esc(&se.name));
            match se.style {
                Style::Band => {
                    let mut pts = String::with_capacity(se.points.len() * 16);
                    for (x, y) in se.finite() {
                        let _ = write!(pts, "{:.2},{:.2} ", sx(x), sy(y));
                    }
                    let _ = writeln!(
                        s,
                        r#"<polygon points="{}" fill="{color}" fill-opacity="0.18" stroke="none"/>"#,
                        pts.trim_end()
                    );
                }
                Style::Markers => {
                    for (x, y) in se.finite() {
                        let _ = writeln!(
                            s,
                            r#"<circle cx="{:.2}" cy="{:.2}" r="4.5" fill="{color}" fill-opacity="0.75" stroke="{color}" stroke-width="1.2"/>"#,
                            sx(x),
                            sy(y)
                        );
                    }
                }
                Style::Line | Style::Dashed => {
                    let dash = if se.style == Style::Dashed {
                        r#" stroke-dasharray="7 5""#
                    } else {
                        ""
                    };
                    for seg in segments(&se.points) {
                        if seg.len() == 1 {
                            let (x, y) = seg[0];
                            let _ = writeln!(
                                s,
                                r#"<circle cx="{:.2}" cy="{:.2}" r="2" fill="{color}"/>"#,
                                sx(x),
                                sy(y)
                            );
                            continue;
                        }
                        let mut pts = String::with_capacity(seg.len() * 16);
                        for &(x, y) in seg {
                            let _ = write!(pts, "{:.2},{:.2} ", sx(x), sy(y));
                        }
                        let _ = writeln!(
                            s,
                            r#"<polyline points="{}" fill="none" stroke="{color}" stroke-width="2" stroke-linejoin="round"{dash}/>"#,
                            pts.trim_end()
                        );
                    }
                }
            }
            s.push_str("</g>\n");
        }
        s.push_str("</g>\n");

        // Frame.
        let _ = writeln!(
            s,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="black" stroke-width="1.2"/>"#,
            plot.x0,
            plot.y0,
            plot.x1 - plot.x0,
            plot.y1 - plot.y0
        );
        if !has_data {
            let _ = writeln!(
                s,
                r##"<text class="note" x="{:.2}" y="{:.2}" text-anchor="middle" font-size="{LABEL_SIZE}" fill="#555555">no data</text>"##,
                0.5 * (plot.x0 + plot.x1),
                0.5 * (plot.y0 + plot.y1)
            );
        }

        // Titles.
        if !self.title.is_empty() {
            let _ = writeln!(
                s,
                r#"<text class="title" x="{:.2}" y="{:.2}" text-anchor="middle" font-size="{TITLE_SIZE}" font-weight="bold">{}</text>"#,
                0.5 * w,
                10.0 + TITLE_SIZE,
                esc(&self.title)
            );
        }
        let _ = writeln!(
            s,
            r#"<text class="x-label" x="{:.2}" y="{:.2}" text-anchor="middle" font-size="{LABEL_SIZE}">{}</text>"#,
            0.5 * (plot.x0 + plot.x1),
            (h - 10.0).max(plot.y1 + 1.0),
            esc(&self.x_label)
        );
        let (lx, ly) = (8.0 + LABEL_SIZE, 0.5 * (plot.y0 + plot.y1));
        let _ = writeln!(
            s,
            r#"<text class="y-label" x="{lx:.2}" y="{ly:.2}" text-anchor="middle" font-size="{LABEL_SIZE}" transform="rotate(-90 {lx:.2} {ly:.2})">{}</text>"#,
            esc(&self.y_label)
        );

        self.legend(&mut s, &plot, &sx, &sy);
        s.push_str("</svg>\n");
        s
    }

    /// Write `stem.svg` and `stem.png` at [`DEFAULT_WIDTH`] x [`DEFAULT_HEIGHT`]; returns
    /// both paths.
    pub fn save(&self, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
        self.save_sized(stem, DEFAULT_WIDTH, DEFAULT_HEIGHT)
    }

    /// Write `stem.svg` and `stem.png` at the given size; returns both paths.
    pub fn save_sized(&self, stem: &Path, width: u32, height: u32) -> Result<Vec<PathBuf>, PlotError> {
        let svg = self.to_svg(width, height);
        let svg_path = with_suffix(stem, ".svg");
        let png_path = with_suffix(stem, ".png");
        crate::atomic::write(&svg_path, &svg).map_err(|err| PlotError::Write {
            path: svg_path.display().to_string(),
            err,
        })?;
        to_png(&svg, &png_path)?;
        Ok(vec![svg_path, png_path])
    }

    /// Smallest and largest x and y over the finite points of all series.
    #[allow(clippy::type_complexity)]
    fn data_bounds(&self) -> (Option<(f64, f64)>, Option<(f64, f64)>) {
        let mut b: Option<(f64, f64, f64, f64)> = None;
        for (x, y) in self.series.iter().flat_map(|s| s.finite()) {
            b = Some(match b {
                None => (x, x, y, y),
                Some((a, c, d, e)) => (a.min(x), c.max(x), d.min(y), e.max(y)),
            });
        }
        match b {
            Some((x0, x1, y0, y1)) => (Some((x0, x1)), Some((y0, y1))),
            None => (None, None),
        }
    }

    /// The legend, in the corner of the plot area that covers the fewest points.
    fn legend(&self, s: &mut String, plot: &Rect, sx: &dyn Fn(f64) -> f64, sy: &dyn Fn(f64) -> f64) {
        if self.series.is_empty() {
            return;
        }
        let names: Vec<String> = self
            .series
            .iter()
            .map(|se| {
                if se.finite().next().is_none() {
                    format!("{} (no data)", se.name)
                } else {
                    se.name.clone()
                }
            })
            .collect();
        let row = LEGEND_SIZE * 1.5;
        let chars = names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
        let bw = (10.0 + 28.0 + 8.0 + chars as f64 * LEGEND_SIZE * CHAR_WIDTH + 10.0).min(plot.x1 - plot.x0);
        let bh = 8.0 + row * names.len() as f64;
        let pad = 8.0;
        let corners = [
            (plot.x1 - pad - bw, plot.y0 + pad),
            (plot.x0 + pad, plot.y0 + pad),
            (plot.x1 - pad - bw, plot.y1 - pad - bh),
            (plot.x0 + pad, plot.y1 - pad - bh),
        ];
        let covered = |&(cx, cy): &(f64, f64)| {
            let mut n = 0usize;
            for se in &self.series {
                for (x, y) in se.finite() {
                    let (px, py) = (sx(x), sy(y));
                    if px >= cx && px <= cx + bw && py >= cy && py <= cy + bh {
                        n += 1;
                    }
                }
            }
            n
        };
        let mut best = corners[0];
        let mut best_n = usize::MAX;
        for c in &corners {
            let n = covered(c);
            if n < best_n {
                best_n = n;
                best = *c;
            }
        }
        let (bx, by) = best;
        let _ = writeln!(
            s,
            r##"<g class="legend" font-size="{LEGEND_SIZE}"><rect x="{bx:.2}" y="{by:.2}" width="{bw:.2}" height="{bh:.2}" fill="white" fill-opacity="0.85" stroke="#999999" stroke-width="1"/>"##
        );
        for (k, (se, name)) in self.series.iter().zip(&names).enumerate() {
            let color = PALETTE[se.color.unwrap_or(k) % PALETTE.len()];
            let yc = by + 4.0 + row * (k as f64 + 0.5);
            let (x0, x1) = (bx + 10.0, bx + 38.0);
            match se.style {
                Style::Band => {
                    let _ = writeln!(
                        s,
                        r#"<rect x="{x0:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{color}" fill-opacity="0.18"/>"#,
                        yc - 0.4 * LEGEND_SIZE,
                        x1 - x0,
                        0.8 * LEGEND_SIZE
                    );
                }
                Style::Markers => {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{:.2}" cy="{yc:.2}" r="4.5" fill="{color}" fill-opacity="0.75" stroke="{color}" stroke-width="1.2"/>"#,
                        0.5 * (x0 + x1)
                    );
                }
                Style::Line | Style::Dashed => {
                    let dash = if se.style == Style::Dashed {
                        r#" stroke-dasharray="7 5""#
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        s,
                        r#"<line x1="{x0:.2}" y1="{yc:.2}" x2="{x1:.2}" y2="{yc:.2}" stroke="{color}" stroke-width="2"{dash}/>"#
                    );
                }
            }
            let _ = writeln!(
                s,
                r#"<text x="{:.2}" y="{:.2}">{}</text>"#,
                x1 + 8.0,
                yc + 0.35 * LEGEND_SIZE,
                esc(name)
            );
        }
        s.push_str("</g>\n");
    }
}

#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

/// Keep pixel coordinates printable and within what a rasteriser handles.
fn clamp_px(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-1.0e6, 1.0e6)
    }
}

/// Runs of consecutive finite points.
fn segments(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|s| !s.is_empty())
        .collect()
}

/// `stem` with `suffix` appended to its last component (so `run.1/q` gives `run.1/q.svg`).
fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Text for XML character data and attributes: the five special characters escaped,
/// characters XML 1.0 does not allow replaced by a space.
fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// The system fonts, loaded once per process, with the sans-serif and serif generic
/// families (and so usvg's fallback) pointed at the chosen family.
fn fonts() -> &'static (Arc<fontdb::Database>, Option<String>) {
    static FONTS: OnceLock<(Arc<fontdb::Database>, Option<String>)> = OnceLock::new();
    FONTS.get_or_init(|| {
        let mut db = fontdb::Database::new();
        db.load_system_fonts();
        let has = |name: &str| {
            db.faces()
                .any(|f| f.families.iter().any(|(n, _)| n.eq_ignore_ascii_case(name)))
        };
        let family = FONT_FAMILIES
            .iter()
            .find(|f| has(f))
            .map(|f| f.to_string())
            .or_else(|| db.faces().find_map(|f| f.families.first().map(|(n, _)| n.clone())));
        if let Some(f) = &family {
            db.set_sans_serif_family(f.clone());
            db.set_serif_family(f.clone());
        }
        (Arc::new(db), family)
    })
}

/// The font family the PNGs' text is drawn with; `None` when the machine has no font,
/// in which case PNGs are drawn without text.
pub fn font_family() -> Option<String> {
    fonts().1.clone()
}

/// Render an SVG document to a PNG file of the SVG's size (its `width` and `height`),
/// on white, with the system fonts (see the module documentation).
pub fn to_png(svg: &str, path: &Path) -> Result<(), PlotError> {
    let shown = || path.display().to_string();
    let (db, family) = fonts();
    let mut opt = usvg::Options {
        fontdb: db.clone(),
        ..usvg::Options::default()
    };
    if let Some(f) = family {
        opt.font_family = f.clone();
    }
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| PlotError::Svg {
        path: shown(),
        msg: e.to_string(),
    })?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| PlotError::Render {
        path: shown(),
        msg: format!("cannot allocate a {} x {} pixmap", size.width(), size.height()),
    })?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    let data = pixmap.encode_png().map_err(|e| PlotError::Render {
        path: shown(),
        msg: format!("PNG encoding: {e}"),
    })?;
    crate::atomic::write(path, data).map_err(|err| PlotError::Write { path: shown(), err })
}

// ---------------------------------------------------------------- triaxial plots

#[cfg(test)]
mod tests;

mod axis;
mod triaxial;
use axis::*;
pub use triaxial::*;
