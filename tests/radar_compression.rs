//! bzip2-compressed product bodies (ICD 2620001: halfword 51 = 1 means the
//! data after the product description block is bzip2-compressed, halfwords
//! 52–53 its uncompressed size). None of the shared products is
//! compressed (products 141, 61, 58 never are), so the test builds one: the
//! real LOT MDA product with its body compressed by the `bzip2` crate and
//! its header saying so under a product code that carries compression
//! (134, high-resolution VIL). The decoder must read the same blocks from
//! it as from the plain product, and refuse a wrong size or broken data
//! with an error in the compressed data.
use std::io::Write;
use tornado_guard::radar::level3::decode;
use tornado_guard::radar::level3::error::Block;
use tornado_guard::radar::level3::product::Compression;

const WMO: usize = 30;
const FIXED: usize = 120;

fn lot() -> Vec<u8> {
    let path = format!(
        "{}/tests/fixtures/nexrad/LOT_NMD_2021_06_21_04_22_17",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read(path).unwrap()
}

/// The LOT product, body compressed, declared uncompressed size `declared`.
fn compressed(declared: Option<u32>, damage: bool) -> (Vec<u8>, usize) {
    let plain = lot();
    let (head, body) = plain.split_at(WMO + FIXED);
    let mut enc = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
    enc.write_all(body).unwrap();
    let mut data = enc.finish().unwrap();
    if damage {
        let mid = data.len() / 2;
        data[mid] ^= 0x55;
    }
    let mut out = head.to_vec();
    out.extend_from_slice(&data);
    let msg = WMO;
    let set16 =
        |out: &mut Vec<u8>, at: usize, v: u16| out[at..at + 2].copy_from_slice(&v.to_be_bytes());
    set16(&mut out, msg, 134); // message code
    set16(&mut out, msg + 18 + 12, 134); // product code (PDB halfword 16)
    let size = declared.unwrap_or(body.len() as u32);
    let dep = msg + 18 + 82; // halfword 51: dependent parameter 8
    set16(&mut out, dep, 1);
    set16(&mut out, dep + 2, (size >> 16) as u16);
    set16(&mut out, dep + 4, size as u16);
    let length = (out.len() - msg) as u32;
    out[msg + 8..msg + 12].copy_from_slice(&length.to_be_bytes());
    (out, body.len())
}

#[test]
fn a_compressed_body_decodes_to_the_same_blocks() {
    let plain = decode(&lot()).unwrap();
    let (bytes, size) = compressed(None, false);
    let p = decode(&bytes).unwrap();
    assert_eq!(p.description.product_code, 134);
    assert_eq!(
        p.compression,
        Compression::Bzip2 {
            compressed_bytes: bytes.len() - WMO - FIXED,
            uncompressed_bytes: size
        }
    );
    assert_eq!(p.symbology, plain.symbology);
    assert_eq!(p.graphic, plain.graphic);
    assert_eq!(p.tabular, plain.tabular);
}

#[test]
fn a_wrong_size_or_broken_data_is_an_error_in_the_compressed_data() {
    let (_, size) = compressed(None, false);
    for (declared, damage) in [
        (Some(size as u32 - 1), false),
        (Some(size as u32 + 1), false),
        (None, true),
        (Some(u32::MAX), false),
    ] {
        let (bytes, _) = compressed(declared, damage);
        let e = decode(&bytes).unwrap_err();
        assert_eq!(e.block, Block::Compression, "{e}");
        assert_eq!(e.offset, WMO + FIXED, "{e}");
    }
}
