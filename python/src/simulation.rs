//! `Model.simulate`'s contact options: the keyword arguments of the
//! nonlinear contact as `rail_core::jobs::simulate::Contact` (the job reads
//! and checks them as it reads `rail simulate --nonlinear`'s).

use crate::Spec;
use rail_core::jobs::simulate::{Contact, Value};

fn value(v: Spec) -> Value {
    match v {
        Spec::Si(x) => Value::Si(x),
        Spec::Text(s) => Value::Text(s),
    }
}

/// The contact request from `Model.simulate`'s keyword arguments
/// (None: the CLI's defaults, the parameters `l_0` and `N_w`).
pub(crate) fn contact(
    mu: Option<f64>,
    contact_half_distance: Option<Spec>,
    normal_load: Option<Spec>,
    flange_clearance: Option<Spec>,
    flange_stiffness: Option<Spec>,
    rtol: f64,
    atol: f64,
) -> Contact {
    let d = Contact::default();
    Contact {
        mu,
        contact_half_distance: contact_half_distance.map(value).unwrap_or(d.contact_half_distance),
        normal_load: normal_load.map(value).unwrap_or(d.normal_load),
        flange_clearance: flange_clearance.map(value),
        flange_stiffness: flange_stiffness.map(value),
        rtol,
        atol,
    }
}
