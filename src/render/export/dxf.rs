//! DXF R12 (AC1009) ASCII writer: one closed `POLYLINE` per boundary loop (outer boundaries on
//! layer `OUTLINE`, holes on layer `HOLES`), z = 0.
//!
//! R12 `POLYLINE`/`VERTEX`/`SEQEND` entities (not R14's `LWPOLYLINE`) are used because every
//! CAM and CAD reader accepts them. Coordinates are written with 9 decimals.

use std::fmt::Write as _;

use super::super::profile::Profile;
use super::super::svg::Num;

/// The profile as a DXF R12 ASCII document.
pub fn dxf(profile: &Profile) -> String {
    let num = Num(9);
    let mut s = String::new();
    let mut pair = |code: i32, value: &str| {
        let _ = write!(s, "{code:>3}\n{value}\n");
    };
    pair(0, "SECTION");
    pair(2, "HEADER");
    pair(9, "$ACADVER");
    pair(1, "AC1009");
    pair(0, "ENDSEC");
    pair(0, "SECTION");
    pair(2, "ENTITIES");
    for region in &profile.regions {
        for (j, l) in region.loops().enumerate() {
            let layer = if j == 0 { "OUTLINE" } else { "HOLES" };
            pair(0, "POLYLINE");
            pair(8, layer);
            pair(66, "1");
            pair(10, "0.0");
            pair(20, "0.0");
            pair(30, "0.0");
            pair(70, "1");
            for p in l {
                pair(0, "VERTEX");
                pair(8, layer);
                pair(10, &num.f(p.x));
                pair(20, &num.f(p.y));
                pair(30, "0.0");
            }
            pair(0, "SEQEND");
            pair(8, layer);
        }
    }
    pair(0, "ENDSEC");
    pair(0, "EOF");
    s
}
