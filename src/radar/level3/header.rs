//! The WMO/AWIPS header, the message header block and the product
//! description block (ICD 2620001 Figures 3-3 and 3-6).
use super::product::{MessageHeader, ProductDescription, WmoHeader};
use super::reader::{Reader, Result, text};
use time::OffsetDateTime;

/// Bytes of the message header block.
pub(super) const MESSAGE_HEADER_BYTES: usize = 18;
/// Bytes of the product description block.
pub(super) const DESCRIPTION_BYTES: usize = 102;
/// Longest line of the WMO/AWIPS header accepted.
const WMO_LINE_MAX: usize = 64;

/// The WMO abbreviated heading line and the AWIPS id line, each ended by
/// `\r\r\n`, when the product starts with a letter (a Level-III message
/// starts with its product code, whose first byte is 0 for codes < 256).
pub(super) fn wmo_header(r: &mut Reader) -> Result<Option<WmoHeader>> {
    let first = r.clone().u8("first byte")?;
    if !first.is_ascii_uppercase() {
        return Ok(None);
    }
    let heading = wmo_line(r, "WMO heading")?;
    let mut fields = heading.split_ascii_whitespace();
    let (Some(data_type), Some(office), Some(issued)) =
        (fields.next(), fields.next(), fields.next())
    else {
        return Err(r.error_at(
            0,
            format!("WMO heading `{heading}` is not `TTAAii CCCC YYGGgg`"),
        ));
    };
    let header = WmoHeader {
        data_type: data_type.to_owned(),
        office: office.to_owned(),
        issued: issued.to_owned(),
        awips_id: String::new(),
    };
    let awips_at = r.offset();
    let awips = wmo_line(r, "AWIPS id")?;
    if awips.trim().is_empty() {
        return Err(r.error_at(awips_at, "empty AWIPS id line"));
    }
    Ok(Some(WmoHeader {
        awips_id: awips.trim().to_owned(),
        ..header
    }))
}

fn wmo_line(r: &mut Reader, what: &str) -> Result<String> {
    let start = r.offset();
    let mut line = Vec::new();
    loop {
        if line.len() > WMO_LINE_MAX {
            return Err(r.error_at(
                start,
                format!("{what} line longer than {WMO_LINE_MAX} bytes"),
            ));
        }
        let b = r.u8(what)?;
        if b == b'\r' {
            break;
        }
        if !(b.is_ascii_graphic() || b == b' ') {
            return Err(r.error_at(r.offset() - 1, format!("byte {b:#04x} in the {what} line")));
        }
        line.push(b);
    }
    let at = r.offset();
    if r.bytes(2, what)? != b"\r\n" {
        return Err(r.error_at(at, format!("{what} line must end with CR CR LF")));
    }
    Ok(text(&line))
}

/// Days since 1969-12-31 (day 1 = 1970-01-01) and seconds after midnight,
/// as the ICD gives every date and time.
fn nexrad_time(
    r: &Reader,
    at: usize,
    days: i64,
    seconds: i64,
    what: &str,
) -> Result<OffsetDateTime> {
    if days < 1 || !(0..86_400).contains(&seconds) {
        return Err(r.error_at(
            at,
            format!(
                "{what}: day {days}, second {seconds} is not a date (day ≥ 1, 0 ≤ second < 86400)"
            ),
        ));
    }
    OffsetDateTime::from_unix_timestamp((days - 1) * 86_400 + seconds)
        .map_err(|e| r.error_at(at, format!("{what}: {e}")))
}

pub(super) fn message_header(r: &mut Reader) -> Result<MessageHeader> {
    let code = r.u16("message code")?;
    let at = r.offset();
    let date = r.u16("message date")?;
    let seconds = r.i32("message time")?;
    let time = nexrad_time(r, at, date.into(), seconds.into(), "message date/time")?;
    Ok(MessageHeader {
        code,
        time,
        length_bytes: r.u32("message length")?,
        source_id: r.i16("source id")?,
        destination_id: r.i16("destination id")?,
        blocks: r.u16("number of blocks")?,
    })
}

pub(super) fn description(r: &mut Reader) -> Result<ProductDescription> {
    r.divider("product description divider")?;
    let radar_lat_deg = f64::from(r.i32("radar latitude")?) * 0.001;
    let radar_lon_deg = f64::from(r.i32("radar longitude")?) * 0.001;
    let radar_height_ft = r.i16("radar height")?;
    let product_code = r.i16("product code")?;
    let operational_mode = r.i16("operational mode")?;
    let vcp = r.i16("volume coverage pattern")?;
    let sequence_number = r.i16("sequence number")?;
    let volume_scan_number = r.i16("volume scan number")?;
    let at = r.offset();
    let (d, s) = (r.i16("volume scan date")?, r.i32("volume scan time")?);
    let volume_scan_time = nexrad_time(r, at, d.into(), s.into(), "volume scan date/time")?;
    let at = r.offset();
    let (d, s) = (r.i16("generation date")?, r.i32("generation time")?);
    let generation_time = nexrad_time(r, at, d.into(), s.into(), "product generation date/time")?;
    let mut dependent = [0i16; 10];
    dependent[0] = r.i16("dependent parameter 1")?;
    dependent[1] = r.i16("dependent parameter 2")?;
    let elevation_number = r.i16("elevation number")?;
    dependent[2] = r.i16("dependent parameter 3")?;
    let mut thresholds = [0i16; 16];
    for t in &mut thresholds {
        *t = r.i16("data level threshold")?;
    }
    for d in &mut dependent[3..] {
        *d = r.i16("dependent parameter")?;
    }
    Ok(ProductDescription {
        radar_lat_deg,
        radar_lon_deg,
        radar_height_ft,
        product_code,
        operational_mode,
        vcp,
        sequence_number,
        volume_scan_number,
        volume_scan_time,
        generation_time,
        elevation_number,
        dependent,
        thresholds,
        version: r.u8("version")?,
        spot_blank: r.u8("spot blank")?,
        symbology_offset_hw: r.u32("offset to symbology")?,
        graphic_offset_hw: r.u32("offset to graphic")?,
        tabular_offset_hw: r.u32("offset to tabular")?,
    })
}
