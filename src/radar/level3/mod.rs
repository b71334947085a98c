//! NEXRAD Level-III product decoder: the bytes of a product as the US
//! National Weather Service distributes it, in; its header, product
//! description, symbology, graphic and tabular blocks, out.
//!
//! Written by hand: no Rust crate decodes Level-III products. Sources: the
//! Interface Control Document for the RPG to Class 1 User (ICD 2620001,
//! the block and packet figures cited at each item), MetPy 1.7.1's
//! `metpy.io.Level3File` (BSD-3-Clause; read for facts, e.g. which products
//! use halfwords 51–53 for compression), and the bytes of the twelve real
//! products in `tests/fixtures/nexrad/`.
//!
//! Pure: no I/O, no `unsafe`, no panic on any input (`tests/radar_fuzz.rs`
//! mutates and truncates real products to hold it to that). Every length
//! read from the product is checked against the bytes that remain before
//! anything is allocated for it; a malformed or truncated product is a
//! [`DecodeError`] naming the block and the byte offset.
//!
//! Layout (ICD 2620001 §3.3): an optional WMO/AWIPS header (two text lines
//! ended by CR CR LF); the 18-byte message header block; the 102-byte
//! product description block; then, at the halfword offsets it gives from
//! the message start, the symbology, graphic alphanumeric and tabular
//! alphanumeric blocks, each as long as its header says. When the product
//! says its body is bzip2-compressed, the offsets refer to the message
//! with its body decompressed.
mod blocks;
mod compression;
pub mod error;
mod header;
mod packets;
pub mod product;
mod reader;

use error::{Block, DecodeError};
use product::{Compression, Product, ProductDescription};
use reader::{Reader, Result};
use std::borrow::Cow;

pub use compression::MAX_UNCOMPRESSED_BYTES;

/// Message header and product description: the fixed start of a message.
const FIXED_BYTES: usize = header::MESSAGE_HEADER_BYTES + header::DESCRIPTION_BYTES;

/// Decode one Level-III product.
pub fn decode(bytes: &[u8]) -> std::result::Result<Product, DecodeError> {
    let mut r = Reader::new(bytes, 0, Block::WmoHeader, false);
    let wmo = header::wmo_header(&mut r)?;
    let start = r.offset();
    let message_bytes = framed_message(&bytes[start..], start)?;
    let mut m = Reader::new(message_bytes, start, Block::MessageHeader, false);
    let message = header::message_header(&mut m)?;
    let mut d = m.sub_in(
        header::DESCRIPTION_BYTES,
        "product description",
        Block::ProductDescription,
    )?;
    let description = header::description(&mut d)?;
    if i32::from(message.code) != i32::from(description.product_code) {
        return Err(d.error_at(
            start + header::MESSAGE_HEADER_BYTES + 12,
            format!(
                "product code {} differs from the message code {}",
                description.product_code, message.code
            ),
        ));
    }
    let (compression, full) = body(message_bytes, &mut m, &description)?;
    let decompressed = compression != Compression::None;
    let origin = if decompressed { 0 } else { start };
    let at = |block| BlockAt {
        message: &full,
        origin,
        decompressed,
        block,
    };
    Ok(Product {
        wmo,
        message,
        compression,
        symbology: at(Block::Symbology).read(description.symbology_offset_hw, blocks::symbology)?,
        graphic: at(Block::Graphic).read(description.graphic_offset_hw, blocks::graphic)?,
        tabular: at(Block::Tabular).read(description.tabular_offset_hw, blocks::tabular)?,
        description,
    })
}

/// The message, as long as its header says: not longer than the file, and
/// followed by nothing but a 4-byte end marker (`CR CR LF` or `FF FF LF`
/// and one byte, as MetPy's `_process_end_bytes` accepts).
fn framed_message(rest: &[u8], start: usize) -> Result<&[u8]> {
    let mut r = Reader::new(rest, start, Block::MessageHeader, false);
    r.bytes(8, "message code, date and time")?;
    let length = r.u32("message length")?;
    let length = usize::try_from(length).unwrap_or(usize::MAX);
    if length < FIXED_BYTES {
        return Err(r.error_at(
            start + 8,
            format!("message length {length} is shorter than the {FIXED_BYTES} bytes of its header and product description"),
        ));
    }
    if length > rest.len() {
        return Err(r.error_at(
            start + 8,
            format!(
                "truncated: the message length is {length} bytes, the file has {} after the header",
                rest.len()
            ),
        ));
    }
    let trailer = &rest[length..];
    let known =
        trailer.len() == 4 && (trailer[..3] == *b"\r\r\n" || trailer[..3] == *b"\xff\xff\n");
    if !trailer.is_empty() && !known {
        return Err(DecodeError {
            block: Block::Trailer,
            offset: start + length,
            decompressed: false,
            reason: format!("{} bytes after the end of the message", trailer.len()),
        });
    }
    Ok(&rest[..length])
}

/// The message with its body decompressed when the product says so.
fn body<'a>(
    message: &'a [u8],
    after_description: &mut Reader<'a>,
    d: &ProductDescription,
) -> Result<(Compression, Cow<'a, [u8]>)> {
    let Some(size) = compression::declared(d.product_code, &d.dependent) else {
        return Ok((Compression::None, Cow::Borrowed(message)));
    };
    let compressed_bytes = after_description.remaining();
    let mut r =
        after_description.sub_in(compressed_bytes, "compressed data", Block::Compression)?;
    let data = compression::decompress(&mut r, size)?;
    let mut full = Vec::with_capacity(FIXED_BYTES + data.len());
    full.extend_from_slice(&message[..FIXED_BYTES]);
    full.extend_from_slice(&data);
    let compression = Compression::Bzip2 {
        compressed_bytes,
        uncompressed_bytes: size,
    };
    Ok((compression, Cow::Owned(full)))
}

/// Where a block is read from.
struct BlockAt<'a> {
    message: &'a [u8],
    origin: usize,
    decompressed: bool,
    block: Block,
}

impl BlockAt<'_> {
    /// The block at `offset_hw` halfwords from the message start, read by
    /// `parse`; None for offset 0 (no such block).
    fn read<T>(&self, offset_hw: u32, parse: fn(&mut Reader) -> Result<T>) -> Result<Option<T>> {
        if offset_hw == 0 {
            return Ok(None);
        }
        let byte = usize::try_from(offset_hw)
            .unwrap_or(usize::MAX)
            .saturating_mul(2);
        if byte < FIXED_BYTES || byte >= self.message.len() {
            return Err(DecodeError {
                block: self.block,
                offset: self.origin + byte.min(self.message.len()),
                decompressed: self.decompressed,
                reason: format!(
                    "offset {offset_hw} halfwords (byte {byte}) is outside the message's blocks (bytes {FIXED_BYTES}..{})",
                    self.message.len()
                ),
            });
        }
        let mut r = Reader::new(
            &self.message[byte..],
            self.origin + byte,
            self.block,
            self.decompressed,
        );
        parse(&mut r).map(Some)
    }
}
