use rail_derive::RailModel;

#[derive(RailModel)]
#[rail(model = "tests/ui/models/maxwell_damper.toml")]
pub struct Refused;

fn main() {}
