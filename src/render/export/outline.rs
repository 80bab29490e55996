//! SVG outline for cutting: one `<path>` per region (outer boundary and holes, even-odd fill
//! rule), black hairline stroke, no fill. 1 unit = 1 mm: `width`/`height` are given in mm so that
//! cutters import it at scale; the y axis is flipped (SVG is y-down) so that the part is not
//! mirrored.

use std::fmt::Write as _;

use nalgebra::Point2;

use super::super::geom::bounds_of;
use super::super::profile::Profile;
use super::super::svg::{escape, loops_path, Num};

/// The profile as an SVG outline document titled `title`.
pub fn svg_outline(profile: &Profile, title: &str) -> String {
    let num = Num(6);
    let (lo, hi) =
        bounds_of(profile.loops().flatten()).unwrap_or((Point2::origin(), Point2::new(1.0, 1.0)));
    let margin = 0.05 * (hi - lo).norm().max(1e-9);
    let (x0, y0) = (lo.x - margin, -hi.y - margin);
    let (w, h) = (hi.x - lo.x + 2.0 * margin, hi.y - lo.y + 2.0 * margin);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}mm" height="{h}mm" viewBox="{} {} {w} {h}">"##,
        num.f(x0),
        num.f(y0),
        w = num.f(w),
        h = num.f(h)
    );
    let _ = writeln!(s, "<title>{}</title>", escape(title));
    let map = |p: &Point2<f64>| [p.x, -p.y];
    for region in &profile.regions {
        let _ = writeln!(
            s,
            r##"<path d="{}" fill="none" fill-rule="evenodd" stroke="#000000" stroke-width="{}"/>"##,
            loops_path(region.loops(), num, &map),
            num.f(0.002 * w.max(h))
        );
    }
    s.push_str("</svg>\n");
    s
}
