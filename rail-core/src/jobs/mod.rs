//! One library function per command, each returning one result type that
//! every view renders: the CLI's text and `--json`, the `--npz`/`--mat`
//! arrays, the plots and the Python dicts.
//!
//! Layers point one way: model -> assembly -> analysis -> jobs ->
//! report/export -> CLI and Python. A result type derives
//! `serde::Serialize`, names its fields in SI units with the unit in the
//! name (`speed_m_s`, `frequency_hz`, `force_n`), carries what a view needs
//! (model name, provenance, notes, warnings) and checks that its numbers
//! are finite when it is built, so no view can write a NaN it did not
//! mean.

pub mod curving;
