//! NumPy `.npy` (format version 1.0) and `.npz` writers.
//!
//! `.npy` (NEP 1, `numpy.lib.format`): the magic string `\x93NUMPY`, the
//! version bytes 1, 0, a little-endian u16 header length, then an ASCII
//! Python dict literal `{'descr': ..., 'fortran_order': False, 'shape': (..), }`
//! padded with spaces and ended by `\n` so that the data starts at a
//! multiple of 64 bytes, then the raw little-endian data in C order.
//! Data types: `<f8` (double), `<c16` (complex double: real then imaginary
//! part), `<Un` (UTF-32 strings of n characters, zero padded).
//!
//! `.npz`: a ZIP archive with one member `NAME.npy` per array, stored
//! without compression (method 0) like `numpy.savez`, with CRC-32 (the
//! IEEE 802.3 polynomial, reflected 0xEDB88320) and the fixed time stamp
//! 1980-01-01 00:00 so that equal arrays give equal files (PKWARE
//! APPNOTE.TXT 6.3: local file header 4.3.7, central directory 4.3.12,
//! end of central directory 4.3.16).

use super::{Array, Arrays, Data, ExportError};

/// The bytes of one `.npy` file holding `a`.
pub fn npy_bytes(a: &Array) -> Vec<u8> {
    let mut out = Vec::new();
    write_npy(a, &mut out);
    out
}

/// Appends the `.npy` file of `a` to `out`.
fn write_npy(a: &Array, out: &mut Vec<u8>) {
    let shape = match a.shape.len() {
        0 => "()".to_string(),
        1 => format!("({},)", a.shape[0]),
        _ => format!("({})", a.shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let width = match &a.data {
        Data::Text(s) => s.iter().map(|x| x.chars().count()).max().unwrap_or(0).max(1),
        _ => 0,
    };
    let descr = match &a.data {
        Data::Real(_) => "<f8".to_string(),
        Data::Complex(_) => "<c16".to_string(),
        Data::Text(_) => format!("<U{width}"),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // 6 magic + 2 version + 2 length bytes, header, '\n': a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    out.reserve(10 + header.len() + a.data.len() * 16);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    // The header of a 1.0 file is < 64 KiB: the shape of a few integers.
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    match &a.data {
        Data::Real(v) => {
            // One pass of 8-byte stores into reserved space (the per-value
            // `extend_from_slice` did not vectorize).
            let start = out.len();
            out.resize(start + 8 * v.len(), 0);
            for (dst, x) in out[start..].chunks_exact_mut(8).zip(v) {
                dst.copy_from_slice(&x.to_le_bytes());
            }
        }
        Data::Complex(v) => v.iter().for_each(|z| {
            out.extend_from_slice(&z.re.to_le_bytes());
            out.extend_from_slice(&z.im.to_le_bytes());
        }),
        Data::Text(v) => {
            for s in v {
                let n = s.chars().count();
                s.chars().for_each(|c| out.extend_from_slice(&(c as u32).to_le_bytes()));
                (n..width).for_each(|_| out.extend_from_slice(&[0; 4]));
            }
        }
    }
}

/// CRC-32 (ZIP, PNG, IEEE 802.3: the reflected polynomial 0xEDB88320) of
/// `data`; `crc32(b"123456789") == 0xCBF43926`. `crc32fast` (already in
/// the tree through resvg's PNG encoder) folds 64 bytes per step with
/// carry-less multiplication where the CPU has it: the slicing-by-8 table
/// loop it replaced was 12M of the 289M instructions of a 45,000-sample
/// `rail simulate --npz`.
pub fn crc32(data: &[u8]) -> u32 {
    crc32fast::hash(data)
}

/// MS-DOS date of 1980-01-01 (year 0 = 1980, month 1, day 1), time 00:00.
const DOS_DATE: u16 = (1 << 5) | 1;

/// The bytes of an `.npz` archive of every array of `set`.
pub fn npz_bytes(set: &Arrays) -> Result<Vec<u8>, ExportError> {
    let mut out = Vec::new();
    write_npz(set, &mut out, &|e| ExportError::Value(e.to_string()))?;
    Ok(out)
}

/// Writes the `.npz` archive of `set` to `w`, one member at a time (only
/// the largest `.npy` is held in memory, not the archive: a many-megabyte
/// buffer cost more in page faults than the CRC); `io` maps a write error.
pub fn write_npz(
    set: &Arrays,
    w: &mut dyn std::io::Write,
    io: &dyn Fn(std::io::Error) -> ExportError,
) -> Result<(), ExportError> {
    set.validate()?;
    let too_large = || ExportError::TooLarge("the .npz archive would exceed 4 GiB (ZIP64 is not written)".into());
    let u32_of = |x: usize| u32::try_from(x).map_err(|_| too_large());
    let put = |w: &mut dyn std::io::Write, bytes: &[u8]| w.write_all(bytes).map_err(io);
    let mut central = Vec::new();
    let mut data = Vec::new();
    let mut offset = 0usize;
    for a in &set.arrays {
        let name = format!("{}.npy", a.name);
        data.clear();
        write_npy(a, &mut data);
        let (crc, size, at) = (crc32(&data), u32_of(data.len())?, u32_of(offset)?);
        // Fields shared by the local header (from "version needed") and the
        // central directory entry (from its "version needed").
        let mut common = Vec::with_capacity(26);
        for x in [20u16, 0, 0, 0, DOS_DATE] {
            common.extend_from_slice(&x.to_le_bytes());
        }
        for x in [crc, size, size] {
            common.extend_from_slice(&x.to_le_bytes());
        }
        common.extend_from_slice(&(name.len() as u16).to_le_bytes());
        common.extend_from_slice(&0u16.to_le_bytes()); // extra field length
        let mut header = Vec::with_capacity(4 + common.len() + name.len());
        header.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        header.extend_from_slice(&common);
        header.extend_from_slice(name.as_bytes());
        put(w, &header)?;
        put(w, &data)?;
        offset += header.len() + data.len();
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes()); // version made by: 2.0, MS-DOS
        central.extend_from_slice(&common);
        for x in [0u16, 0, 0] {
            central.extend_from_slice(&x.to_le_bytes()); // comment length, disk, internal attributes
        }
        central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        central.extend_from_slice(&at.to_le_bytes());
        central.extend_from_slice(name.as_bytes());
    }
    let entries = u16::try_from(set.arrays.len())
        .map_err(|_| ExportError::TooLarge("more than 65535 arrays in one .npz".into()))?;
    let (cd_size, cd_offset) = (u32_of(central.len())?, u32_of(offset)?);
    let mut end = central;
    end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    for x in [0u16, 0, entries, entries] {
        end.extend_from_slice(&x.to_le_bytes());
    }
    end.extend_from_slice(&cd_size.to_le_bytes());
    end.extend_from_slice(&cd_offset.to_le_bytes());
    end.extend_from_slice(&0u16.to_le_bytes()); // comment length
    put(w, &end)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The check value of the CRC-32 catalogue (Williams, "A painless guide
    /// to CRC error detection algorithms", 1993: CRC-32 of "123456789").
    #[test]
    fn crc32_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    /// The byte-wise definition (one shift-and-xor per bit) at every length
    /// and alignment: the folded loop and its 0-63 byte tail.
    #[test]
    fn crc32_equals_the_bytewise_definition() {
        let bytewise = |d: &[u8]| {
            let mut c = !0u32;
            for &b in d {
                c ^= b as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                }
            }
            !c
        };
        let data: Vec<u8> = (0u32..1000).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        for start in 0..9 {
            for len in [0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 100, 991 - start] {
                let d = &data[start..start + len];
                assert_eq!(crc32(d), bytewise(d), "start {start} len {len}");
            }
        }
    }

    /// The header of `numpy.save(f, numpy.zeros((2, 3)))` (numpy 1.26/2.x):
    /// 118 header bytes, data at offset 128.
    #[test]
    fn header_matches_numpy() {
        let a = Array { name: "z".into(), shape: vec![2, 3], data: Data::Real(vec![0.0; 6]) };
        let b = npy_bytes(&a);
        assert_eq!(&b[..10], b"\x93NUMPY\x01\x00\x76\x00");
        let h = std::str::from_utf8(&b[10..128]).expect("ascii");
        assert!(h.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(h.ends_with(" \n"));
        assert_eq!(b.len(), 128 + 48);
    }

    #[test]
    fn strings_are_utf32_padded() {
        let a = Array { name: "s".into(), shape: vec![2], data: Data::Text(vec!["ab".into(), "c".into()]) };
        let b = npy_bytes(&a);
        let start = 10 + u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!(start % 64, 0);
        let h = std::str::from_utf8(&b[10..start]).expect("ascii");
        assert!(h.contains("'descr': '<U2'") && h.contains("'shape': (2,)"), "{h}");
        assert_eq!(&b[start..], &[97, 0, 0, 0, 98, 0, 0, 0, 99, 0, 0, 0, 0, 0, 0, 0]);
    }
}
