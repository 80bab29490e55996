//! The robustness figure (`robustness.svg`): per object a column with its success
//! probability (bar with its 95% Wilson interval), the object outline with the jaws' first
//! touching points in the failing samples (object frame), and the histogram of the successful
//! samples' grasp quality.

use std::fmt::Write as _;

use crate::grasp::problem::GraspProblem;
use crate::grasp::robustness::RobustnessReport;

/// Width of one object's column.
const COLUMN: f64 = 220.0;
/// Heights of the three rows.
const ROWS: [f64; 3] = [170.0, 220.0, 150.0];
/// Margin around the figure and inside cells.
const PAD: f64 = 16.0;

/// Numbers in the SVG: 2 decimals are far below a pixel.
fn n(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "0".to_owned()
    }
}

/// XML-escapes text.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The title line of a gripper's robustness figure.
fn grasp_title(problem: &GraspProblem, report: &RobustnessReport) -> String {
    let a = report.all_objects;
    format!(
        "{}robustness: {} samples, seed {}; all objects {:.1}% [{:.1}, {:.1}]{}",
        problem
            .name
            .as_deref()
            .map(|v| format!("{v}: "))
            .unwrap_or_default(),
        report.samples,
        report.seed,
        100.0 * a.probability,
        100.0 * a.wilson95[0],
        100.0 * a.wilson95[1],
        if report.stopped { " (stopped)" } else { "" }
    )
}

/// The figure of `report` for `problem` (its objects in the report's order).
pub fn robustness_svg(problem: &GraspProblem, report: &RobustnessReport) -> String {
    let k = report.objects.len().max(1);
    let title = grasp_title(problem, report);
    // Wide enough for the title too (13 px sans-serif: at most ~7.5 px a character).
    let width = (PAD * 2.0 + COLUMN * k as f64).max(PAD * 2.0 + 7.5 * title.chars().count() as f64);
    let title_h = 28.0;
    let height = PAD * 2.0 + title_h + ROWS.iter().sum::<f64>();
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" font-family="sans-serif" font-size="11">"#,
        n(width),
        n(height),
        n(width),
        n(height)
    );
    let _ = write!(
        s,
        r#"<rect width="{}" height="{}" fill="white"/>"#,
        n(width),
        n(height)
    );
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" font-size="13">{}</text>"#,
        n(PAD),
        n(PAD + 14.0),
        escape(&title)
    );
    let top = PAD + title_h;
    for (i, o) in report.objects.iter().enumerate() {
        let x0 = PAD + COLUMN * i as f64;
        // Row 1: success bar with its Wilson interval.
        let (bx, bw) = (x0 + COLUMN * 0.35, COLUMN * 0.3);
        let (by, bh) = (top + 20.0, ROWS[0] - 40.0);
        let y_of = |p: f64| by + bh * (1.0 - p);
        let _ = write!(
            s,
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#999"/>"##,
            n(bx),
            n(by),
            n(bw),
            n(bh)
        );
        let p = o.success.probability;
        let _ = write!(
            s,
            r##"<rect class="success" x="{}" y="{}" width="{}" height="{}" fill="#4a7fc1"/>"##,
            n(bx),
            n(y_of(p)),
            n(bw),
            n(bh * p)
        );
        let [lo, hi] = o.success.wilson95;
        let cx = bx + bw / 2.0;
        let _ = write!(
            s,
            r##"<path d="M{} {}V{}M{} {}h10M{} {}h10" stroke="black"/>"##,
            n(cx),
            n(y_of(lo)),
            n(y_of(hi)),
            n(cx - 5.0),
            n(y_of(lo)),
            n(cx - 5.0),
            n(y_of(hi))
        );
        let f = o.failures;
        let _ = write!(
            s,
            r#"<text x="{}" y="{}">object {i}: {:.1}%</text><text x="{}" y="{}" font-size="9">missed {} wrong {} unstable {} pen. {}</text>"#,
            n(x0 + 8.0),
            n(top + 12.0),
            100.0 * p,
            n(x0 + 8.0),
            n(top + ROWS[0] - 6.0),
            f.contact_missed,
            f.wrong_contact,
            f.unstable,
            f.penetration
        );
        // Row 2: the object and the failing first touches.
        let Some(object) = problem.objects.get(i) else {
            continue;
        };
        let verts = &object.object.vertices_as_written;
        let (mut lo_x, mut lo_y, mut hi_x, mut hi_y) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for v in verts.iter().map(|v| [v.x, v.y]).chain(
            o.failing_first_touches
                .iter()
                .copied()
                .filter(|p| p.iter().all(|c| c.is_finite())),
        ) {
            lo_x = lo_x.min(v[0]);
            lo_y = lo_y.min(v[1]);
            hi_x = hi_x.max(v[0]);
            hi_y = hi_y.max(v[1]);
        }
        let span = (hi_x - lo_x).max(hi_y - lo_y).max(f64::MIN_POSITIVE);
        let cell = COLUMN - 2.0 * PAD;
        let scale = cell / span;
        let oy = top + ROWS[0];
        let map = |p: [f64; 2]| {
            [
                x0 + PAD + (p[0] - lo_x) * scale + (cell - (hi_x - lo_x) * scale) / 2.0,
                oy + PAD + (hi_y - p[1]) * scale + (cell - (hi_y - lo_y) * scale) / 2.0,
            ]
        };
        let mut d = String::new();
        for (j, v) in verts.iter().enumerate() {
            let q = map([v.x, v.y]);
            let _ = write!(
                d,
                "{}{} {}",
                if j == 0 { "M" } else { "L" },
                n(q[0]),
                n(q[1])
            );
        }
        let _ = write!(
            s,
            r##"<path class="object" d="{d}Z" fill="#dbe6f4" stroke="#3b5b8c"/>"##
        );
        s.push_str(r##"<g fill="#c0392b" fill-opacity="0.5">"##);
        for p in &o.failing_first_touches {
            let q = map(*p);
            let _ = write!(
                s,
                r#"<circle class="failing-touch" cx="{}" cy="{}" r="1.5"/>"#,
                n(q[0]),
                n(q[1])
            );
        }
        s.push_str("</g>");
        // Row 3: the quality histogram of the successful samples.
        let hy = top + ROWS[0] + ROWS[1];
        let (hx, hw, hh) = (x0 + PAD, COLUMN - 2.0 * PAD, ROWS[2] - 40.0);
        let h = &o.quality_histogram;
        let peak = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
        let bins = h.counts.len().max(1) as f64;
        for (b, &c) in h.counts.iter().enumerate() {
            let bh2 = hh * c as f64 / peak;
            let _ = write!(
                s,
                r##"<rect class="bin" x="{}" y="{}" width="{}" height="{}" fill="#7fb77e"/>"##,
                n(hx + hw * b as f64 / bins),
                n(hy + 10.0 + hh - bh2),
                n(hw / bins),
                n(bh2)
            );
        }
        let label = match (h.edges.first(), h.edges.last()) {
            (Some(a), Some(b)) => format!("quality {a:.3} .. {b:.3}"),
            _ => "no successful sample".to_owned(),
        };
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="9">{}</text>"#,
            n(hx),
            n(hy + hh + 24.0),
            escape(&label)
        );
    }
    s.push_str("</svg>");
    s
}

/// A line of the contact figure: label, colour, value per step.
type Series = (
    &'static str,
    &'static str,
    fn(&crate::contact::robustness::StepRobustness) -> f64,
);

/// The figure of a contact effector's robustness report: per step the probability of keeping
/// contact (bars), the median and 95% gap and the 95% penetration depth (lines, on their own
/// scale).
pub fn contact_robustness_svg(
    report: &crate::contact::robustness::ContactRobustnessReport,
) -> String {
    let steps = report.steps.len().max(1);
    // Two title lines, the upper panel, its caption, the lower panel and its legend line.
    let (y0, ph) = (PAD + 44.0, 150.0);
    let (y1, ph1) = (y0 + ph + 40.0, 170.0);
    let legend_y = y1 + ph1 + 16.0;
    let (w, h) = (PAD * 2.0 + (24.0 * steps as f64).max(400.0), legend_y + PAD);
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" font-family="sans-serif" font-size="11"><rect width="{}" height="{}" fill="white"/>"#,
        n(w),
        n(h),
        n(w),
        n(h),
        n(w),
        n(h)
    );
    let a = report.all_steps;
    // The title on two lines, so that it fits the narrowest figure (400 wide).
    let title = [
        format!(
            "contact robustness: {} samples, seed {}{}",
            report.samples,
            report.seed,
            if report.stopped { " (stopped)" } else { "" }
        ),
        format!(
            "every step in contact {:.1}% [{:.1}, {:.1}]",
            100.0 * a.probability,
            100.0 * a.wilson95[0],
            100.0 * a.wilson95[1],
        ),
    ];
    for (i, line) in title.iter().enumerate() {
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="13">{}</text>"#,
            n(PAD),
            n(PAD + 12.0 + 17.0 * i as f64),
            escape(line)
        );
    }
    let (x0, pw) = (PAD, w - 2.0 * PAD);
    let col = pw / steps as f64;
    // Upper panel: probability of keeping contact per step.
    let _ = write!(
        s,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#999"/>"##,
        n(x0),
        n(y0),
        n(pw),
        n(ph)
    );
    for (k, st) in report.steps.iter().enumerate() {
        let p = st.in_contact.probability;
        let _ = write!(
            s,
            r##"<rect class="step-success" x="{}" y="{}" width="{}" height="{}" fill="#4a7fc1"/>"##,
            n(x0 + col * k as f64 + 0.1 * col),
            n(y0 + ph * (1.0 - p)),
            n(0.8 * col),
            n(ph * p)
        );
    }
    // Lower panel: gap and penetration quantiles per step.
    let top = report
        .steps
        .iter()
        .map(|st| st.gap.p95.max(st.penetration.p95))
        .fold(f64::MIN_POSITIVE, f64::max);
    let _ = write!(
        s,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#999"/>"##,
        n(x0),
        n(y1),
        n(pw),
        n(ph1)
    );
    let series: [Series; 3] = [
        ("gap median", "#3b5b8c", |st| st.gap.median),
        ("gap 95%", "#7fb77e", |st| st.gap.p95),
        ("penetration 95%", "#c0392b", |st| st.penetration.p95),
    ];
    for (i, (label, colour, value)) in series.iter().enumerate() {
        let mut d = String::new();
        for (k, st) in report.steps.iter().enumerate() {
            let x = x0 + col * (k as f64 + 0.5);
            let y = y1 + ph1 * (1.0 - value(st) / top);
            let _ = write!(d, "{}{} {}", if k == 0 { "M" } else { "L" }, n(x), n(y));
        }
        let _ = write!(
            s,
            r#"<path d="{d}" fill="none" stroke="{colour}" stroke-width="1.5"/><text x="{}" y="{}" fill="{colour}">{label}</text>"#,
            n(x0 + 130.0 * i as f64),
            n(legend_y)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" font-size="9">0 .. {:.3e} (file units); above: share of samples keeping contact per step</text>"#,
        n(x0),
        n(y1 - 6.0),
        top
    );
    s.push_str("</svg>");
    s
}
