//! Jaw-jaw interpenetration keep-outs (thesis Sec. 3.5.3), an option of the NLP.
//!
//! Each contact is assumed to carry jaw material inside a trapezoid behind it (in its own jaw
//! frame `E_j'`): the front edge through the contact, `2 w_f` tall, the back edge at depth `d`
//! behind it (against the closing direction), `2 w_b` tall. At the grasp of object `k` the two
//! jaw frames differ by a translation of `gamma[k]` along x (a point `q` of `E_1` is
//! `q + gamma[k] e_x` in `E_0`), so the trapezoid maps into the opposing jaw's frame `E_j` by
//! `+s_j gamma[k] e_x`; during closing it approaches from `+s_j x`, so it is swept along
//! `s_j e_x` by the sweep length (a hexagon). These keep-outs, for every contact of the other
//! jaw and every grasp `k`, join jaw `j`'s composite, and jaw `j`'s contact points must clear
//! them as they clear the swept objects.
//!
//! Every vertex of a keep-out is the source contact point plus a constant (the trapezoid is
//! fixed in the jaw frame, axis-aligned): the member is a fixed hexagon posed by a pure
//! translation `p_i'^{E_j'}[m] + s_j gamma[k] e_x`, so the distance's derivative is that of the
//! member's translation, chained through the contact point's derivatives and `gamma[k]`.
//!
//! The keep-outs bound the jaw material near contacts (the thesis's Fig. 3-23 feature); they
//! only keep *contact points* out of the other jaw's material, as in the thesis (not trapezoid
//! against trapezoid).

use nalgebra::Point2;

use crate::geometry::Polygon;

/// Sizes of the keep-out trapezoids, in units of the largest object diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeepoutSettings {
    /// Depth `d` of jaw material behind a contact. Default `0.1`.
    pub depth: f64,
    /// Half height `w_f` of the front edge through the contact. Default `0.02`.
    pub front_half_width: f64,
    /// Half height `w_b` of the back edge. Default `0.08`.
    pub back_half_width: f64,
}

impl Default for KeepoutSettings {
    fn default() -> Self {
        Self {
            depth: 0.1,
            front_half_width: 0.02,
            back_half_width: 0.08,
        }
    }
}

/// The swept keep-out hexagon, relative to its source contact, in the frame of destination
/// jaw `j` (closing sign `sign` = `s_j`), for objects of diameter `scale` and sweep `length`.
pub fn keepout_polygon(settings: &KeepoutSettings, sign: f64, scale: f64, length: f64) -> Polygon {
    let d = settings.depth * scale;
    let wf = settings.front_half_width * scale;
    let wb = settings.back_half_width * scale;
    // Source jaw j' = 1 - j has s_j' = -s_j: its material lies at +s_j x behind the contact.
    let v = [
        (0.0, -wf),
        (d, -wb),
        (d + length, -wb),
        (d + length, wb),
        (d, wb),
        (0.0, wf),
    ]
    .iter()
    .map(|&(x, y)| Point2::new(sign * x, y))
    .collect();
    Polygon::new(v).expect("a keep-out hexagon with positive sizes is simple")
}
