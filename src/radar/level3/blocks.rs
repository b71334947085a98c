//! The product symbology, graphic alphanumeric and tabular alphanumeric
//! blocks (ICD 2620001 Figures 3-6, 3-7, 3-8). Each block states its own
//! length, header included; the decoder reads exactly that many bytes and
//! refuses a block whose contents end before or run past it.
use super::error::Block;
use super::header::{DESCRIPTION_BYTES, MESSAGE_HEADER_BYTES};
use super::packets::{Scale, packets};
use super::product::Packet;
use super::reader::{Reader, Result, text};

/// Symbology positions are in 1/4 km (ICD 2620001 §3.3.3).
const QUARTER_KM: Scale = Scale(0.25);
/// Graphic block positions are in pixels.
const PIXEL: Scale = Scale(1.0);

/// The block's header (divider, block id, length) and a reader over the
/// rest of its declared length.
fn block_body<'a>(r: &mut Reader<'a>, id: i16, header: usize) -> Result<Reader<'a>> {
    let start = r.offset();
    r.divider("block divider")?;
    let at = r.offset();
    let found = r.i16("block id")?;
    if found != id {
        return Err(r.error_at(at, format!("block id must be {id}, found {found}")));
    }
    let length = r.u32("block length")?;
    let length = usize::try_from(length).unwrap_or(usize::MAX);
    if length < header {
        return Err(r.error_at(
            start,
            format!("block length {length} is shorter than its {header}-byte header"),
        ));
    }
    r.sub(
        length - 8,
        &format!("the block of {length} bytes (header included)"),
    )
}

/// Layers of packets.
pub(super) fn symbology(r: &mut Reader) -> Result<Vec<Vec<Packet>>> {
    let mut body = block_body(r, 1, 10)?;
    let layers = body.u16("number of layers")?;
    let mut out = Vec::new();
    for _ in 0..layers {
        body.divider("layer divider")?;
        let length = body.u32("layer length")?;
        let length = usize::try_from(length).unwrap_or(usize::MAX);
        let mut layer = body.sub(length, "the layer")?;
        out.push(packets(&mut layer, QUARTER_KM, false)?);
    }
    body.finish("the symbology block")?;
    Ok(out)
}

/// Pages of packets, numbered 1, 2, ….
pub(super) fn graphic(r: &mut Reader) -> Result<Vec<Vec<Packet>>> {
    let mut body = block_body(r, 2, 10)?;
    let pages = body.u16("number of pages")?;
    let mut out = Vec::new();
    for page in 1..=pages {
        let at = body.offset();
        let number = body.u16("page number")?;
        if number != page {
            return Err(body.error_at(at, format!("page number must be {page}, found {number}")));
        }
        let length = usize::from(body.u16("page length")?);
        let mut packets_of_page = body.sub(length, &format!("page {page}"))?;
        out.push(packets(&mut packets_of_page, PIXEL, false)?);
    }
    body.finish("the graphic alphanumeric block")?;
    Ok(out)
}

/// Pages of text lines: each line a character count and the characters,
/// a page ended by the count -1. The block repeats the message header and
/// product description blocks before its pages; they are skipped.
pub(super) fn tabular(r: &mut Reader) -> Result<Vec<Vec<String>>> {
    let mut body = block_body(r, 3, 8)?;
    let mut repeated = body.sub_in(
        MESSAGE_HEADER_BYTES + DESCRIPTION_BYTES,
        "the repeated message header and product description",
        Block::Tabular,
    )?;
    repeated.bytes(MESSAGE_HEADER_BYTES, "message header")?;
    repeated.divider("repeated product description divider")?;
    body.divider("page block divider")?;
    let at = body.offset();
    let pages = body.i16("number of pages")?;
    let pages = u16::try_from(pages)
        .map_err(|_| body.error_at(at, format!("number of pages {pages} is negative")))?;
    let mut out = Vec::new();
    for _ in 0..pages {
        out.push(page(&mut body)?);
    }
    body.finish("the tabular alphanumeric block")?;
    Ok(out)
}

fn page(r: &mut Reader) -> Result<Vec<String>> {
    let mut lines = Vec::new();
    loop {
        let at = r.offset();
        let count = r.i16("line character count")?;
        if count == -1 {
            return Ok(lines);
        }
        let n = usize::try_from(count)
            .map_err(|_| r.error_at(at, format!("line character count {count} is negative")))?;
        lines.push(text(r.bytes(n, "line")?));
    }
}
