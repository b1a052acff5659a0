//! The per-rail track inputs (issue 24) keep `u`/`du` meaning the alignment:
//! every shipped model's matrices, input names and alignment response are
//! the same bits as before the inputs were extended. The hashes below were
//! computed on commit 1bc3733 (before the change) with this same code.

use rail_core::assemble::Assembler;
use rail_core::model::Model;
use rail_core::response::{self, Excitation, Formula, GridSpec, InputGeometry, Method, ModelSetup, Output};
use rail_core::track::TrackSpectrum;
use std::path::PathBuf;

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.word(x.to_bits());
    }
    fn text(&mut self, s: &str) {
        for b in s.bytes() {
            self.word(u64::from(b));
        }
    }
}

fn load(name: &str) -> (Assembler, Vec<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models").join(name);
    let model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).unwrap_or_else(|e| panic!("{e}"));
    let p = asm.parameters(&[]).unwrap_or_else(|e| panic!("{e}"));
    (asm, p)
}

fn matrices_hash(name: &str) -> u64 {
    let (asm, p) = load(name);
    let mats = asm.evaluate(&p, Some(25.0)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut h = Fnv::new();
    for m in [&mats.m, &mats.k_susp, &mats.c_susp, &mats.k_contact, &mats.c_contact, &mats.b, &mats.b_rate] {
        h.word(m.nrows() as u64);
        h.word(m.ncols() as u64);
        for x in m.iter() {
            h.f(*x);
        }
    }
    for i in &asm.model.inputs {
        h.text(&i.name);
    }
    h.0
}

/// The shipped models' matrices at 25 m/s and input names, bit for bit.
#[test]
fn shipped_models_are_unchanged_bit_for_bit() {
    let want: [(&str, u64); 10] = [
        ("bogie.toml", 0x0e37c350a852ec40),
        ("bogie_rigid.toml", 0x337c4366ce2ccf34),
        ("emu17.toml", 0x04a0e9301b0ef9c5),
        ("emu17_paper.toml", 0x72d11d049efe9c7a),
        ("emu17_x2.toml", 0xf935be345ccb9989),
        ("emu17_x8.toml", 0x83c2ec6da4a0c999),
        ("wagon2.toml", 0x5c0df3054f97ae0f),
        ("wheelset.toml", 0xa03a8bc8d5e4a5d1),
        ("wheelset_free.toml", 0x2398cdb9d198ac28),
        ("wheelset_restrained.toml", 0x593bd4a49804c99b),
    ];
    let mut got = Vec::new();
    for (name, _) in want {
        got.push((name, matrices_hash(name)));
    }
    for (name, g) in &got {
        println!("(\"{name}\", {g:#018x}),");
    }
    for ((name, w), (_, g)) in want.iter().zip(&got) {
        assert_eq!(*w, *g, "{name}: matrices or input names changed");
    }
}

/// The alignment response of emu17 at 30 km/h (fra5-alignment, the default
/// output, the default grid), bit for bit.
#[test]
fn alignment_response_is_unchanged_bit_for_bit() {
    let (asm, p) = load("emu17.toml");
    let geometry = InputGeometry::from_model(&asm.model, &p).expect("geometry");
    let output = Output::resolve(&asm.model, &p, None).expect("output");
    let spectrum = TrackSpectrum::by_name("fra5-alignment").expect("spectrum");
    let excitation = Excitation::alignment(spectrum);
    let setup = ModelSetup {
        asm: &asm,
        params: &p,
        geometry: &geometry,
        output: &output,
        excitation: &excitation,
        grid: GridSpec::default_analysis(),
        formula: Formula::Exact,
        method: Method::Modal,
    };
    let r = response::analyze_model(&setup, 30.0 / 3.6).expect("response");
    let mut h = Fnv::new();
    for (f, d) in r.psd.f_hz.iter().zip(&r.psd.displacement) {
        h.f(*f);
        h.f(*d);
    }
    h.f(r.rms.displacement);
    h.f(r.rms.acceleration);
    println!("{:#018x}", h.0);
    assert_eq!(h.0, 0xbd81d6e686e36f4d, "emu17 alignment response changed");
}
