//! The display packets of products 141, 61 and 58 (ICD 2620001 §3.3.3,
//! packet figures): each is a code, a byte count and that many bytes. A
//! count beyond what remains, or one the packet's records do not divide,
//! is an error at the packet; an unknown code is an error too (the decoder
//! never guesses at bytes it cannot read).
use super::product::{Packet, Point, Symbol, SymbolDetail};
use super::reader::{Reader, Result, text};

/// Position units: 1/4 km in the symbology block, pixels in the graphic
/// block.
#[derive(Debug, Clone, Copy)]
pub(super) struct Scale(pub f64);

/// All packets until `r` is empty.
pub(super) fn packets(r: &mut Reader, scale: Scale, in_scit: bool) -> Result<Vec<Packet>> {
    let mut out = Vec::new();
    while !r.is_empty() {
        out.push(packet(r, scale, in_scit)?);
    }
    Ok(out)
}

fn packet(r: &mut Reader, scale: Scale, in_scit: bool) -> Result<Packet> {
    let start = r.offset();
    let code = r.u16("packet code")?;
    let length = usize::from(r.u16("packet length")?);
    let mut body = r.sub(length, &format!("packet {code}"))?;
    let packet = match code {
        1 | 8 => text_packet(&mut body, code, scale)?,
        2 => Packet::SpecialSymbol {
            at: point(&mut body, scale)?,
            symbols: text(body.bytes(body.remaining(), "symbols")?),
        },
        3 | 11..=15 | 19 | 20 | 25 | 26 => symbols(&mut body, code, scale)?,
        6 | 9 => linked_vector(&mut body, code, scale)?,
        7 | 10 => vectors(&mut body, code, scale)?,
        23 | 24 if in_scit => {
            return Err(r.error_at(start, format!("packet {code} nested in a SCIT packet")));
        }
        23 | 24 => Packet::Scit {
            code,
            packets: packets(&mut body, scale, true)?,
        },
        _ => return Err(r.error_at(start, format!("unsupported packet code {code}"))),
    };
    body.finish(&format!("packet {code}"))?;
    Ok(packet)
}

fn point(r: &mut Reader, scale: Scale) -> Result<Point> {
    let i = r.i16("I position")?;
    let j = r.i16("J position")?;
    Ok(Point {
        x: f64::from(i) * scale.0,
        y: f64::from(j) * scale.0,
    })
}

fn color(r: &mut Reader, code: u16, with_value: bool) -> Result<Option<u16>> {
    if with_value {
        Ok(Some(r.u16(&format!("packet {code}'s colour value"))?))
    } else {
        Ok(None)
    }
}

fn text_packet(r: &mut Reader, code: u16, scale: Scale) -> Result<Packet> {
    let color = color(r, code, code == 8)?;
    let at = point(r, scale)?;
    Ok(Packet::Text {
        code,
        color,
        at,
        text: text(r.bytes(r.remaining(), "text")?),
    })
}

/// The records of `r` (each `size` bytes), checked to divide its length.
fn records(r: &Reader, code: u16, size: usize) -> Result<usize> {
    if !r.remaining().is_multiple_of(size) {
        return Err(r.error(format!(
            "packet {code}: {} bytes are not a whole number of {size}-byte records",
            r.remaining()
        )));
    }
    Ok(r.remaining() / size)
}

fn symbols(r: &mut Reader, code: u16, scale: Scale) -> Result<Packet> {
    let size = match code {
        3 | 11 | 15 | 25 => 6,
        19 => 10,
        20 => 8,
        _ => 4,
    };
    let n = records(r, code, size)?;
    let mut symbols = Vec::with_capacity(n);
    for _ in 0..n {
        let at = point(r, scale)?;
        symbols.push(Symbol {
            at,
            detail: symbol_detail(r, code, scale)?,
        });
    }
    Ok(Packet::Symbols { code, symbols })
}

fn symbol_detail(r: &mut Reader, code: u16, scale: Scale) -> Result<SymbolDetail> {
    Ok(match code {
        3 | 11 | 25 => SymbolDetail::Radius {
            radius: f64::from(r.i16("radius")?) * scale.0,
        },
        15 => SymbolDetail::StormId {
            storm_id: text(r.bytes(2, "storm id")?),
        },
        19 => SymbolDetail::Hail {
            poh: r.i16("probability of hail")?,
            posh: r.i16("probability of severe hail")?,
            max_size: r.u16("maximum hail size")?,
        },
        20 => {
            let feature_type = r.u16("point feature type")?;
            let attribute = r.u16("point feature attribute")?;
            let radius = (!(5..=8).contains(&feature_type)).then(|| f64::from(attribute) * scale.0);
            SymbolDetail::PointFeature {
                feature_type,
                attribute,
                radius,
            }
        }
        _ => SymbolDetail::Position {},
    })
}

fn linked_vector(r: &mut Reader, code: u16, scale: Scale) -> Result<Packet> {
    let color = color(r, code, code == 9)?;
    let n = records(r, code, 4)?;
    let mut points = Vec::with_capacity(n);
    for _ in 0..n {
        points.push(point(r, scale)?);
    }
    Ok(Packet::LinkedVector {
        code,
        color,
        points,
    })
}

fn vectors(r: &mut Reader, code: u16, scale: Scale) -> Result<Packet> {
    let color = color(r, code, code == 10)?;
    let n = records(r, code, 8)?;
    let mut segments = Vec::with_capacity(n);
    for _ in 0..n {
        segments.push([point(r, scale)?, point(r, scale)?]);
    }
    Ok(Packet::Vectors {
        code,
        color,
        segments,
    })
}
