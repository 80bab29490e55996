//! A tiny SVG scene writer: panels of posed shapes laid out left to right, a title and a legend.
//!
//! SVG is written as text on purpose (no `svg` crate): the figures need fixed float formatting
//! for determinism, a y-up world mapped to SVG's y-down page, and only half a dozen element
//! kinds; a builder crate would format floats with `Display` (shortest round-trip, so output
//! depends on tiny float noise) and add nothing else we use.
//!
//! Coordinates: a panel point `(x, y)` (its own world or effector frame, y up) is drawn at
//! `(x + ox, -y + oy)` in the SVG user space, `(ox, oy)` being the panel's offset
//! ([`PanelFrame`]). The root `viewBox` is `0 0 W H` and carries no fixed pixel size.

use nalgebra::{Point2, Vector2};
use std::fmt::Write as _;

use super::geom::{bounds_of, Region};
use crate::geometry::Pose;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    /// Linear blend: `s = 0` gives `self`, `s = 1` gives `other`.
    pub(crate) fn lerp(self, other: Rgb, s: f64) -> Rgb {
        let s = s.clamp(0.0, 1.0);
        let m = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * s).round() as u8;
        Rgb(m(self.0, other.0), m(self.1, other.1), m(self.2, other.2))
    }
}

/// The thesis's colour scheme (Sec. 1.4).
pub mod palette {
    use super::Rgb;
    /// Object snapshots start white ...
    pub const OBJECT_START: Rgb = Rgb(255, 255, 255);
    /// ... and end blue (progression in time, or object index in grasp figures).
    pub const OBJECT_END: Rgb = Rgb(31, 90, 200);
    /// Object outlines.
    pub const OBJECT_STROKE: Rgb = Rgb(20, 50, 120);
    /// Contact points, tangents and effector contact surfaces.
    pub const ORANGE: Rgb = Rgb(255, 140, 0);
    /// Jaw 0 (the left jaw).
    pub const RED: Rgb = Rgb(210, 30, 30);
    /// Obstacles.
    pub const OBSTACLE: Rgb = Rgb(150, 150, 150);
    /// Object snapshots in the effector frame.
    pub const GREY: Rgb = Rgb(175, 175, 175);
    /// Outlines of composites and grey snapshots.
    pub const DARK_GREY: Rgb = Rgb(90, 90, 90);
    /// Frame axes and text.
    pub const BLACK: Rgb = Rgb(0, 0, 0);
}

/// One drawable thing, in its panel's frame.
#[derive(Debug, Clone)]
pub(crate) enum Item {
    /// A closed polygon or region (holes drawn with the even-odd rule).
    Shape {
        region: Region,
        fill: Option<(Rgb, f64)>,
        stroke: Option<Rgb>,
        width: f64,
    },
    /// An open polyline.
    Line {
        points: Vec<Point2<f64>>,
        stroke: Rgb,
        width: f64,
        dashed: bool,
    },
    /// A filled dot of radius `r` (panel units).
    Dot {
        center: Point2<f64>,
        r: f64,
        fill: Rgb,
    },
    /// An arrow from `from` along `vector`.
    Arrow {
        from: Point2<f64>,
        vector: Vector2<f64>,
        stroke: Rgb,
        width: f64,
    },
    /// The x and y axes of a frame posed in the panel, arrows of length `len`.
    Axes { pose: Pose, len: f64, width: f64 },
    /// Draws nothing; widens the panel to hold these points (animated content).
    Bounds(Vec<Point2<f64>>),
}

impl Item {
    /// A plain polygon from its vertices.
    pub fn polygon(
        points: Vec<Point2<f64>>,
        fill: Option<(Rgb, f64)>,
        stroke: Option<Rgb>,
        width: f64,
    ) -> Item {
        Item::Shape {
            region: Region {
                outer: points,
                holes: Vec::new(),
            },
            fill,
            stroke,
            width,
        }
    }

    fn extent(&self, out: &mut Vec<Point2<f64>>) {
        match self {
            Item::Shape { region, .. } => out.extend(region.outer.iter().copied()),
            Item::Line { points, .. } => out.extend(points.iter().copied()),
            Item::Dot { center, r, .. } => {
                out.push(center + Vector2::new(*r, *r));
                out.push(center - Vector2::new(*r, *r));
            }
            Item::Arrow { from, vector, .. } => {
                out.push(*from);
                out.push(from + vector);
            }
            Item::Bounds(points) => out.extend(points.iter().copied()),
            Item::Axes { pose, len, .. } => {
                out.push(Point2::new(pose.x, pose.y));
                out.push(pose.transform_point(&Point2::new(*len * 1.2, 0.0)));
                out.push(pose.transform_point(&Point2::new(0.0, *len * 1.2)));
            }
        }
    }
}

/// One panel: a titled view in its own frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct Panel {
    pub title: String,
    pub items: Vec<Item>,
}

/// How a legend entry's swatch is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Swatch {
    Fill(Rgb),
    Line(Rgb),
    Dot(Rgb),
}

/// Where a panel landed in the SVG user space.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelFrame {
    /// The panel's title.
    pub title: String,
    /// The offset `(ox, oy)`: a panel point `(x, y)` is drawn at `(x + ox, -y + oy)`.
    pub offset: Vector2<f64>,
}

/// A finished figure: the SVG text and where each panel went.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The SVG document.
    pub svg: String,
    /// The panels, left to right.
    pub panels: Vec<PanelFrame>,
    /// The root viewBox `[0, 0, width, height]`.
    pub view_box: [f64; 4],
}

impl Figure {
    /// The SVG user-space position of point `p` of panel `panel`.
    pub fn svg_point(&self, panel: usize, p: &Point2<f64>) -> [f64; 2] {
        let o = self.panels[panel].offset;
        [p.x + o.x, -p.y + o.y]
    }
}

/// Fixed-decimal number formatting; `-0` is written `0`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Num(pub usize);

impl Num {
    /// Decimals for a scene of size `scale`: about six significant digits.
    pub(crate) fn for_scale(scale: f64) -> Num {
        let mag = if scale > 0.0 && scale.is_finite() {
            scale.log10().floor() as i64
        } else {
            0
        };
        Num((5 - mag).clamp(2, 9) as usize)
    }

    pub fn f(self, v: f64) -> String {
        let s = format!("{:.*}", self.0, v);
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

/// Escapes text for XML content and attributes: `&`, `<`, `>`, `"` and `'` as entities, and
/// every character XML 1.0 does not allow even as a reference (control characters, U+FFFE,
/// U+FFFF) shown as its escape text (`\u{1b}`), so that any `name` gives a well-formed file.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() || c == '\u{fffe}' || c == '\u{ffff}' => {
                out.extend(c.escape_default())
            }
            c => out.push(c),
        }
    }
    out
}

/// The fill of black labels.
const BLACK: &str = r##"fill="#000000""##;
/// The attributes of black labels centred on their anchor.
const CENTRED_BLACK: &str = r##"text-anchor="middle" dominant-baseline="middle" fill="#000000""##;

/// The font size every label is written at; its size in the scene is a scale (see [`text`]).
const TEXT_EM: f64 = 10.0;

/// A `<text>` element `size` tall (user units) anchored at `at`, written at font size 10 under
/// `transform="translate(x y) scale(size / 10)"`: a renderer that rounds font sizes (librsvg's
/// Pango keeps 1/1024 of a unit) then draws the labels of a scene 0.05 wide, in metres, as
/// well as those of the same scene in millimetres. `attrs` are further attributes.
pub(crate) fn text(num: Num, at: [f64; 2], size: f64, attrs: &str, content: &str) -> String {
    format!(
        r##"<text transform="translate({} {}) scale({:.6e})" font-size="{TEXT_EM}" {attrs}>{content}</text>"##,
        num.f(at[0]),
        num.f(at[1]),
        size / TEXT_EM
    )
}

/// The SVG path data of closed loops, mapped by `map`.
pub(crate) fn loops_path<'a>(
    loops: impl IntoIterator<Item = &'a [Point2<f64>]>,
    num: Num,
    map: &dyn Fn(&Point2<f64>) -> [f64; 2],
) -> String {
    let mut d = String::new();
    for l in loops {
        for (i, p) in l.iter().enumerate() {
            let q = map(p);
            let _ = write!(
                d,
                "{}{} {} ",
                if i == 0 { "M" } else { "L" },
                num.f(q[0]),
                num.f(q[1])
            );
        }
        d.push_str("Z ");
    }
    d.trim_end().to_string()
}

/// Layout sizes derived from the scene size.
pub(crate) struct Metrics {
    pub num: Num,
    pub font: f64,
    pub margin: f64,
    /// One hundredth of the scene size: the unit of line widths.
    pub unit: f64,
}

/// Extent of a panel's content, `(lo, hi)` in its frame.
pub(crate) fn panel_bounds(panel: &Panel) -> (Point2<f64>, Point2<f64>) {
    let mut pts = Vec::new();
    for it in &panel.items {
        it.extent(&mut pts);
    }
    bounds_of(pts.iter()).unwrap_or((Point2::origin(), Point2::new(1.0, 1.0)))
}

/// Lays out panels left to right under a title, with a legend column on the right.
pub(crate) fn compose(
    title: &str,
    panels: &[Panel],
    legend: &[(Swatch, String)],
    extra: &dyn Fn(&mut String, &Metrics, &[PanelFrame]),
) -> Figure {
    let bounds: Vec<_> = panels.iter().map(panel_bounds).collect();
    let size = bounds
        .iter()
        .map(|(lo, hi)| (hi.x - lo.x).max(hi.y - lo.y))
        .fold(0.0_f64, f64::max)
        .max(1e-9);
    let m = Metrics {
        num: Num::for_scale(size),
        font: 0.05 * size,
        margin: 0.06 * size,
        unit: 0.01 * size,
    };
    let header = m.margin + 2.4 * m.font;
    let mut frames = Vec::new();
    let mut cursor = m.margin;
    let mut height: f64 = 0.0;
    for (panel, (lo, hi)) in panels.iter().zip(&bounds) {
        let pad = m.unit * 2.0;
        frames.push(PanelFrame {
            title: panel.title.clone(),
            offset: Vector2::new(cursor + pad - lo.x, header + pad + hi.y),
        });
        cursor += (hi.x - lo.x) + 2.0 * pad + m.margin;
        height = height.max(hi.y - lo.y + 2.0 * pad);
    }
    let label_chars = legend
        .iter()
        .map(|(_, l)| l.chars().count())
        .max()
        .unwrap_or(0);
    let legend_w = if legend.is_empty() {
        0.0
    } else {
        m.font * (2.2 + 0.58 * label_chars as f64)
    };
    let legend_h = m.font * 1.5 * legend.len() as f64;
    let width = cursor + legend_w + m.margin;
    let total_h = header + height.max(legend_h) + m.margin;
    let n = m.num;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {} {}" font-family="sans-serif">"##,
        n.f(width),
        n.f(total_h)
    );
    let _ = writeln!(s, "<title>{}</title>", escape(title));
    let _ = writeln!(
        s,
        r##"<rect x="0" y="0" width="{}" height="{}" fill="#ffffff"/>"##,
        n.f(width),
        n.f(total_h)
    );
    let at = [m.margin, m.margin + m.font];
    let _ = writeln!(s, "{}", text(n, at, m.font * 1.1, BLACK, &escape(title)));
    for (panel, frame) in panels.iter().zip(&frames) {
        let _ = writeln!(s, r##"<g class="panel">"##);
        let (lo, hi) = panel_bounds(panel);
        let x0 = lo.x + frame.offset.x;
        // Shrink a long title to its panel's width (about 0.55 em per character).
        let chars = panel.title.chars().count().max(1) as f64;
        let title_font = (m.font * 0.8).min((hi.x - lo.x + m.margin * 0.8) / (0.55 * chars));
        let at = [x0, -hi.y + frame.offset.y - m.unit * 3.0];
        let _ = writeln!(
            s,
            "{}",
            text(n, at, title_font, BLACK, &escape(&panel.title))
        );
        let o = frame.offset;
        let map = move |p: &Point2<f64>| [p.x + o.x, -p.y + o.y];
        for it in &panel.items {
            write_item(&mut s, it, &m, &map);
        }
        let _ = writeln!(s, "</g>");
    }
    extra(&mut s, &m, &frames);
    // Legend column.
    let lx = cursor;
    let _ = writeln!(s, r##"<g class="legend">"##);
    for (i, (sw, label)) in legend.iter().enumerate() {
        let y = header + m.font * (1.5 * i as f64 + 0.8);
        let (sx, sy, w) = (lx, y - 0.7 * m.font, m.font * 1.4);
        match sw {
            Swatch::Fill(c) => {
                let _ = writeln!(
                    s,
                    r##"<rect x="{}" y="{}" width="{}" height="{}" fill="{}" stroke="{}" stroke-width="{}"/>"##,
                    n.f(sx),
                    n.f(sy),
                    n.f(w),
                    n.f(0.8 * m.font),
                    c.hex(),
                    palette::DARK_GREY.hex(),
                    n.f(m.unit * 0.2)
                );
            }
            Swatch::Line(c) => {
                let _ = writeln!(
                    s,
                    r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}"/>"##,
                    n.f(sx),
                    n.f(sy + 0.4 * m.font),
                    n.f(sx + w),
                    n.f(sy + 0.4 * m.font),
                    c.hex(),
                    n.f(m.unit * 0.8)
                );
            }
            Swatch::Dot(c) => {
                let _ = writeln!(
                    s,
                    r##"<circle cx="{}" cy="{}" r="{}" fill="{}"/>"##,
                    n.f(sx + w / 2.0),
                    n.f(sy + 0.4 * m.font),
                    n.f(0.3 * m.font),
                    c.hex()
                );
            }
        }
        let at = [sx + w + 0.4 * m.font, y];
        let _ = writeln!(s, "{}", text(n, at, m.font * 0.75, BLACK, &escape(label)));
    }
    let _ = writeln!(s, "</g>");
    s.push_str("</svg>\n");
    Figure {
        svg: s,
        panels: frames,
        view_box: [0.0, 0.0, width, total_h],
    }
}

/// Writes one item's SVG element(s).
pub(crate) fn write_item(
    s: &mut String,
    it: &Item,
    m: &Metrics,
    map: &dyn Fn(&Point2<f64>) -> [f64; 2],
) {
    let n = m.num;
    match it {
        Item::Shape {
            region,
            fill,
            stroke,
            width,
        } => {
            let d = loops_path(region.loops(), n, map);
            let fill_attr = match fill {
                Some((c, op)) if *op < 1.0 => {
                    format!(r##"fill="{}" fill-opacity="{}""##, c.hex(), n.f(*op))
                }
                Some((c, _)) => format!(r##"fill="{}""##, c.hex()),
                None => r##"fill="none""##.to_string(),
            };
            let stroke_attr = match stroke {
                Some(c) => format!(
                    r##" stroke="{}" stroke-width="{}" stroke-linejoin="round""##,
                    c.hex(),
                    n.f(width * m.unit)
                ),
                None => String::new(),
            };
            let _ = writeln!(
                s,
                r##"<path d="{d}" fill-rule="evenodd" {fill_attr}{stroke_attr}/>"##
            );
        }
        Item::Line {
            points,
            stroke,
            width,
            dashed,
        } => {
            if points.len() < 2 {
                return;
            }
            let pts: Vec<String> = points
                .iter()
                .map(|p| {
                    let q = map(p);
                    format!("{},{}", n.f(q[0]), n.f(q[1]))
                })
                .collect();
            let dash = if *dashed {
                format!(
                    r##" stroke-dasharray="{} {}""##,
                    n.f(2.0 * m.unit),
                    n.f(m.unit)
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                r##"<polyline points="{}" fill="none" stroke="{}" stroke-width="{}" stroke-linejoin="round" stroke-linecap="round"{dash}/>"##,
                pts.join(" "),
                stroke.hex(),
                n.f(width * m.unit)
            );
        }
        Item::Dot { center, r, fill } => {
            let q = map(center);
            let _ = writeln!(
                s,
                r##"<circle cx="{}" cy="{}" r="{}" fill="{}"/>"##,
                n.f(q[0]),
                n.f(q[1]),
                n.f(*r),
                fill.hex()
            );
        }
        Item::Arrow {
            from,
            vector,
            stroke,
            width,
        } => write_arrow(s, from, vector, *stroke, *width, m, map),
        Item::Bounds(_) => {}
        Item::Axes { pose, len, width } => {
            let o = Point2::new(pose.x, pose.y);
            let ex = pose.transform_vector(&Vector2::new(*len, 0.0));
            let ey = pose.transform_vector(&Vector2::new(0.0, *len));
            write_arrow(s, &o, &ex, palette::BLACK, *width, m, map);
            write_arrow(s, &o, &ey, palette::DARK_GREY, *width, m, map);
            for (v, label) in [(ex, "x"), (ey, "y")] {
                let q = map(&(o + v * 1.15));
                let _ = writeln!(s, "{}", text(n, q, 0.6 * m.font, CENTRED_BLACK, label));
            }
        }
    }
}

fn write_arrow(
    s: &mut String,
    from: &Point2<f64>,
    vector: &Vector2<f64>,
    stroke: Rgb,
    width: f64,
    m: &Metrics,
    map: &dyn Fn(&Point2<f64>) -> [f64; 2],
) {
    let len = vector.norm();
    if len <= 0.0 {
        return;
    }
    let n = m.num;
    let u = vector / len;
    let head = (0.3 * len).min(3.0 * m.unit);
    let tip = from + vector;
    let base = tip - u * head;
    let side = Vector2::new(-u.y, u.x) * (0.45 * head);
    let (a, b) = (map(from), map(&base));
    let _ = writeln!(
        s,
        r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}" stroke-linecap="round"/>"##,
        n.f(a[0]),
        n.f(a[1]),
        n.f(b[0]),
        n.f(b[1]),
        stroke.hex(),
        n.f(width * m.unit)
    );
    let tri = [map(&tip), map(&(base + side)), map(&(base - side))];
    let _ = writeln!(
        s,
        r##"<path d="M{} {} L{} {} L{} {} Z" fill="{}"/>"##,
        n.f(tri[0][0]),
        n.f(tri[0][1]),
        n.f(tri[1][0]),
        n.f(tri[1][1]),
        n.f(tri[2][0]),
        n.f(tri[2][1]),
        stroke.hex()
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_fixed_and_never_negative_zero() {
        let n = Num(3);
        assert_eq!(n.f(-0.0001), "0.000");
        assert_eq!(n.f(1.23456), "1.235");
        assert_eq!(n.f(-2.5), "-2.500");
        assert_eq!(Num::for_scale(3.0).0, 5);
        assert_eq!(Num::for_scale(300.0).0, 3);
    }

    #[test]
    fn escaped_text_is_well_formed_xml_whatever_the_name() {
        let name = "cam \u{1b}[31m<b>&\"'\u{0}\u{7f}\u{fffe}";
        let e = escape(name);
        assert_eq!(
            e,
            "cam \\u{1b}[31m&lt;b&gt;&amp;&quot;&apos;\\u{0}\\u{7f}\\u{fffe}"
        );
        let doc = format!("<svg xmlns=\"http://www.w3.org/2000/svg\"><title>{e}</title></svg>");
        let parsed = roxmltree::Document::parse(&doc).unwrap();
        assert!(parsed.root_element().has_children());
    }

    #[test]
    fn lerp_ends() {
        assert_eq!(
            palette::OBJECT_START.lerp(palette::OBJECT_END, 0.0),
            palette::OBJECT_START
        );
        assert_eq!(
            palette::OBJECT_START.lerp(palette::OBJECT_END, 1.0),
            palette::OBJECT_END
        );
    }
}
