//! CPU time (not wall time) of the contact-geometry jobs of issues 12, 21
//! and 22 on the shipped S1002/UIC60 pair (Manchester benchmark track:
//! 1435 mm at 14 mm, 1:40, flange backs 1360 mm), best of 10 runs each:
//!
//! * `sweep_2000`: `ContactGeometry::sweep` over 2,000 shifts in -12..12 mm
//!   with the jumps located (what `rail contact` computes; target < 50 ms);
//! * `report_2000`: the whole `contact_report` of `rail contact s1002 uic60
//!   --points 2000` (profiles read, sweep, conicity at 1-6 mm, parameters;
//!   no files written).
//!
//! CPU time of the process is what a shared, loaded machine does not
//! inflate. Run: `cargo run --release --example contact_cpu_time`.

#[path = "../benches/common/cpu_time.rs"]
mod cpu_time;
use cpu_time::best;
use rail_core::inputs::profile::report::{contact_report, ContactRequest};
use rail_core::inputs::profile::{builtin, ContactGeometry, ProfileOptions, TrackGeometry, WheelsetGeometry};
use std::hint::black_box;

fn main() {
    let o = ProfileOptions::default();
    let w = builtin("s1002", &o).expect("built-in s1002").expect("s1002 reads");
    let r = builtin("uic60", &o).expect("built-in uic60").expect("uic60 reads");
    let g =
        ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &WheelsetGeometry::default()).expect("placement");
    let ys: Vec<f64> = (0..2000).map(|i| -12.0 + 24.0 * i as f64 / 1999.0).collect();
    best("sweep_2000", &mut || {
        black_box(g.sweep(black_box(&ys)).expect("sweep"));
    });
    let req = ContactRequest { points: 2000, ..ContactRequest::default() };
    best("report_2000", &mut || {
        black_box(contact_report(black_box(&req)).expect("report"));
    });
}
