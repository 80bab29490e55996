//! Rasterizing figures with resvg and reading pixel colours at mapped points.

use effopt::render::Figure;
use nalgebra::Point2;
use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg;

/// A parsed and rasterized figure.
pub struct Raster {
    pub pixmap: Pixmap,
    pub view_box: [f64; 4],
}

pub fn rasterize_at(fig: &Figure, dir: &std::path::Path, name: &str, width: u32) -> Raster {
    // The SVG parses, and its viewBox is the one the figure reports.
    let doc = roxmltree::Document::parse(&fig.svg).expect("well-formed XML");
    let vb: Vec<f64> = doc
        .root_element()
        .attribute("viewBox")
        .expect("viewBox")
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(vb.len(), 4);
    for (a, b) in vb.iter().zip(fig.view_box) {
        assert!(
            (a - b).abs() < 1e-3 * vb[2].max(vb[3]),
            "{vb:?} vs {:?}",
            fig.view_box
        );
    }
    assert!(
        doc.root_element().attribute("width").is_none(),
        "no fixed pixel size"
    );
    // Fonts, where the machine has them, when the images are kept (EFFOPT_RENDER_OUT).
    static FONTS: std::sync::OnceLock<std::sync::Arc<usvg::fontdb::Database>> =
        std::sync::OnceLock::new();
    let mut options = usvg::Options {
        fontdb: FONTS
            .get_or_init(|| {
                let mut db = usvg::fontdb::Database::new();
                // Text shaping is slow in debug builds; only images kept for people need it.
                if std::env::var_os("EFFOPT_RENDER_OUT").is_some() {
                    db.load_system_fonts();
                    db.set_sans_serif_family("DejaVu Sans");
                }
                std::sync::Arc::new(db)
            })
            .clone(),
        ..usvg::Options::default()
    };
    options.dpi = 96.0;
    let tree = usvg::Tree::from_str(&fig.svg, &options).expect("usvg parses the figure");
    let scale = width as f32 / vb[2] as f32;
    let height = (vb[3] as f32 * scale).ceil() as u32;
    let mut pixmap = Pixmap::new(width, height).unwrap();
    resvg::render(
        &tree,
        Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    // EFFOPT_RENDER_OUT=DIR keeps the images for a person to look at.
    let keep = std::env::var_os("EFFOPT_RENDER_OUT").map(std::path::PathBuf::from);
    for d in std::iter::once(dir.to_path_buf()).chain(keep) {
        pixmap.save_png(d.join(format!("{name}.png"))).unwrap();
        std::fs::write(d.join(format!("{name}.svg")), &fig.svg).unwrap();
    }
    let r = Raster {
        pixmap,
        view_box: [vb[0], vb[1], vb[2], vb[3]],
    };
    assert_not_blank(&r, name);
    r
}

pub fn assert_not_blank(r: &Raster, name: &str) {
    let px = r.pixmap.pixels();
    let inked = px
        .iter()
        .filter(|p| p.red() < 240 || p.green() < 240 || p.blue() < 240)
        .count();
    assert!(
        inked * 50 > px.len(),
        "{name}: only {inked} of {} pixels are drawn",
        px.len()
    );
}

/// The colour of the pixel at SVG user-space point `s`.
pub fn rgb_at(r: &Raster, s: [f64; 2]) -> [u8; 3] {
    let [vx, vy, vw, vh] = r.view_box;
    let x = ((s[0] - vx) / vw * r.pixmap.width() as f64) as u32;
    let y = ((s[1] - vy) / vh * r.pixmap.height() as f64) as u32;
    let p = r.pixmap.pixel(x, y).expect("point inside the image");
    [p.red(), p.green(), p.blue()]
}

pub fn at(r: &Raster, fig: &Figure, panel: usize, p: Point2<f64>) -> [u8; 3] {
    rgb_at(r, fig.svg_point(panel, &p))
}

pub fn is_bluish(c: [u8; 3]) -> bool {
    c[2] as i32 > c[0] as i32 + 40 && c[2] > 120
}
pub fn is_grey(c: [u8; 3]) -> bool {
    let (r, g, b) = (c[0] as i32, c[1] as i32, c[2] as i32);
    (r - g).abs() < 12 && (g - b).abs() < 12 && r < 235
}
pub fn is_orange(c: [u8; 3]) -> bool {
    c[0] > 200 && c[1] > 90 && c[1] < 190 && c[2] < 90
}
pub fn is_red(c: [u8; 3]) -> bool {
    c[0] > 170 && c[1] < 90 && c[2] < 90
}
