//! CPU time (not wall time) of the `benches/simulate.rs` job: FOH
//! discretization plus 100 s of stepping at 1 kHz of the 17-dof coach,
//! dynamic and generated fixed-size paths, best of 10 runs each. CPU time
//! of the process is what a shared, loaded machine does not inflate (wall
//! time there counts other sessions' work); `benches/simulate_peer.py`
//! reports scipy's the same way. Run:
//! `cargo run --release --example simulate_cpu_time`.

#[path = "../benches/common/simulate_case.rs"]
mod simulate_case;

#[path = "../benches/common/cpu_time.rs"]
mod cpu_time;
use cpu_time::best;
use rail_core::nalgebra::{Const, Dyn};
use rail_core::simulate::discretize::first_order_hold;
use rail_core::simulate::linear::{OutputMap, Stepper};
use rail_core::statespace::Plant;
use simulate_case::{case, H, STEPS};
use std::hint::black_box;

fn main() {
    let c = case();
    let (sys, fixed, inputs, outputs) = (c.sys, c.fixed, c.inputs, c.outputs);
    let ss = Plant::from_system(&sys).expect("state space");
    let ssf = Plant::from_system(&fixed).expect("state space");
    let map = OutputMap::new(&outputs, &ss).expect("outputs");
    let x0 = vec![0.0; 34];
    let mut out = vec![0.0; STEPS * 3];
    let d = best("total_dynamic (discretize + 100 s at 1 kHz)", &mut || {
        let disc = first_order_hold(black_box(&ss), H).expect("foh");
        let s = Stepper::new(&disc, &map, Dyn(34), Dyn(4)).expect("stepper");
        black_box(s.run(&x0, &inputs.u, &inputs.du, STEPS, Some(&mut out)).expect("run"));
    });
    let f = best("total_fixed   (discretize + 100 s at 1 kHz)", &mut || {
        let disc = first_order_hold(black_box(&ssf), H).expect("foh");
        let s = Stepper::new(&disc, &map, Const::<34>, Const::<4>).expect("stepper");
        black_box(s.run(&x0, &inputs.u, &inputs.du, STEPS, Some(&mut out)).expect("run"));
    });
    println!("dynamic / fixed: {:.2}x", d / f);
}
