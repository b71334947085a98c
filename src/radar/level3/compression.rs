//! bzip2 compression of the data after the product description block
//! (ICD 2620001: halfword 51, dependent parameter 8, is the compression
//! method, 1 = bzip2; halfwords 52–53, parameters 9–10, the uncompressed
//! size in bytes). Which products carry these fields is the ICD's table of
//! product-dependent parameters; the list below is the one MetPy 1.7.1
//! (`metpy.io.Level3File.prod_spec_map`) reads them for. Decompressed with
//! the `bzip2` crate (its pure-Rust `libbz2-rs-sys` backend), never beyond
//! the size the product declares nor beyond [`MAX_UNCOMPRESSED_BYTES`].
use super::reader::{Reader, Result};
use std::io::Read;

/// Products whose halfwords 51–53 state a compression (MetPy's list).
const COMPRESSIBLE: [i16; 27] = [
    32, 94, 99, 113, 134, 135, 138, 152, 153, 154, 155, 159, 161, 163, 165, 167, 168, 170, 172,
    173, 174, 175, 176, 177, 180, 182, 186,
];

/// The largest decompressed body accepted: 16 MiB, about ten times the
/// largest Level-III product (a super-resolution radial product).
pub const MAX_UNCOMPRESSED_BYTES: usize = 16 << 20;

/// The declared uncompressed size when `product_code` says its body is
/// bzip2-compressed, None otherwise.
pub(super) fn declared(product_code: i16, dependent: &[i16; 10]) -> Option<usize> {
    if !COMPRESSIBLE.contains(&product_code) || dependent[7] != 1 {
        return None;
    }
    let hi = usize::from(dependent[8] as u16);
    let lo = usize::from(dependent[9] as u16);
    Some(hi << 16 | lo)
}

/// The decompressed bytes of all of `r`, which must be exactly `size`
/// bytes long.
pub(super) fn decompress(r: &mut Reader, size: usize) -> Result<Vec<u8>> {
    let start = r.offset();
    let compressed = r.bytes(r.remaining(), "compressed data")?;
    let err = |reason: String| r.error_at(start, reason);
    if size > MAX_UNCOMPRESSED_BYTES {
        return Err(err(format!(
            "declared uncompressed size {size} exceeds {MAX_UNCOMPRESSED_BYTES} bytes"
        )));
    }
    let mut out = Vec::new();
    let limit = u64::try_from(size).unwrap_or(u64::MAX).saturating_add(1);
    bzip2::read::MultiBzDecoder::new(compressed)
        .take(limit)
        .read_to_end(&mut out)
        .map_err(|e| err(format!("bzip2: {e}")))?;
    if out.len() != size {
        return Err(err(format!(
            "decompressed {} bytes{}, the product declares {size}",
            out.len(),
            if out.len() > size { " or more" } else { "" }
        )));
    }
    Ok(out)
}
