//! A TVS product with detections, for tests: none of the shared products
//! has one (both TVS products, KOKX 2011 and KBMX 2015, say `NO TVS/ETVS`),
//! so this helper writes one from a real product. Test code only: nothing
//! at run time builds products.
//!
//! How it is made, from the real KBMX 2015-01-02 02:05:28 TVS product
//! (`tests/fixtures/nexrad/KBMX_SDUS64_NTVBMX_201501020205`: WMO/AWIPS
//! header, message header, product description, graphic block at halfword
//! 60, tabular block at halfword 292, no symbology block), at the layout of
//! ICD 2620001 (RPG to Class 1 User):
//!
//! - a product symbology block is inserted after the product description
//!   (§3.3.3, the symbology block: divider −1, block id 1, block length
//!   in bytes with its header, number of layers 1; the layer: divider −1,
//!   layer length), its one layer holding, per detection, a point-symbol
//!   packet: code 12 "Tornado Vortex Signature" (26 "Elevated TVS"), length
//!   4, then the I and J position in 1/4 km east and north of the radar;
//! - the product description's halfwords 47 and 48 (product-dependent
//!   parameters 4 and 5 of product 61: the number of TVSs and of ETVSs)
//!   count them, and its halfword offsets of the three blocks (55–60) and
//!   the message header's length and number of blocks are fixed;
//! - the graphic block's page (five text packets, 80 characters each,
//!   `NO TVS/ETVS` in the real product) is written with the attribute
//!   table of the detections, its lengths unchanged;
//! - the tabular block gets a first page, the detection table (80-character
//!   lines, each its character count and its text, the page ended by −1),
//!   before the real adaptation page; its block length and the length in
//!   its repeated message header (the block length less 8 in the real
//!   product) are fixed.
//!
//! The text of the detection table and of the graphic attribute table is
//! laid out as in a real product with detections (radar id 312,
//! 2015-08-02 21:37:42, quoted in the source of the wX app, github
//! joshuatee/wX, `WXGLNexradLevel3TVS.kt`); the columns after AZ/RAN are
//! that product's TVS row `Y5` (AVGDV 46, LLDV 50, MXDV 79 kt at 5.6 kft,
//! depth >16.0 kft, base <2.5 kft, top 18.5 kft, shear 37 × 10⁻³/s). The
//! radar id (320) and date/time of the header line are the base product's.
//! `tests/fixtures/nexrad/built/` holds the product this writes for
//! [`b4`] (rewritten with `TG_WRITE_FIXTURES=1 cargo test --test
//! radar_tvs`) and MetPy 1.7.1's decode of it.
#![allow(dead_code)]

/// One TVS or ETVS to add: its storm cell and its position in the
/// product's 1/4 km units east (I) and north (J) of the radar.
#[derive(Debug, Clone, Copy)]
pub struct Detection<'a> {
    pub elevated: bool,
    pub storm_id: &'a str,
    pub i: i16,
    pub j: i16,
}

/// The TVS of the committed fixture: storm cell B4 of the KBMX storm
/// tracking product of the same scan (`B4  227/ 70  263/ 61`, at
/// (−96.0, −88.5) km), 1.80 km from the cell's position, at (−95.0,
/// −87.0) km: azimuth 227.52°, range 128.81 km (69.55 nm).
pub const B4: Detection<'static> = Detection {
    elevated: false,
    storm_id: "B4",
    i: -380,
    j: -348,
};

pub const BASE: &str = "KBMX_SDUS64_NTVBMX_201501020205";
pub const COMPANION: &str = "KBMX_SDUS34_NSTBMX_201501020205";
pub const BUILT: &str = "built/KBMX_NTVBMX_201501020205_TVS_B4";

pub fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!(
        "{}/tests/fixtures/nexrad/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// The committed fixture: the KBMX TVS product with [`B4`].
pub fn b4() -> Vec<u8> {
    with_detections(&fixture(BASE), &[B4])
}

fn be16(b: &[u8], at: usize) -> u16 {
    u16::from_be_bytes([b[at], b[at + 1]])
}

fn be32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn put16(b: &mut [u8], at: usize, v: u16) {
    b[at..at + 2].copy_from_slice(&v.to_be_bytes());
}

fn put32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_be_bytes());
}

fn line80(s: String) -> String {
    assert!(s.len() <= 80, "{s}");
    format!("{s:<80}")
}

/// Azimuth (whole degrees) and range (whole nautical miles) of a position,
/// as the table prints them.
fn azran(d: &Detection) -> (i64, i64) {
    let (x, y) = (f64::from(d.i) * 0.25, f64::from(d.j) * 0.25);
    let az = x.atan2(y).to_degrees().rem_euclid(360.0).round() as i64;
    let nm = (x.hypot(y) / 1.852).round() as i64;
    (if az == 0 { 360 } else { az }, nm)
}

fn kind(d: &Detection) -> &'static str {
    if d.elevated { "ETVS" } else { "TVS" }
}

/// The symbology block: one layer, one point-symbol packet per detection.
fn symbology(detections: &[Detection]) -> Vec<u8> {
    let mut packets = Vec::new();
    for d in detections {
        let code: u16 = if d.elevated { 26 } else { 12 };
        packets.extend_from_slice(&code.to_be_bytes());
        packets.extend_from_slice(&4u16.to_be_bytes());
        packets.extend_from_slice(&d.i.to_be_bytes());
        packets.extend_from_slice(&d.j.to_be_bytes());
    }
    let mut block = Vec::new();
    block.extend_from_slice(&(-1i16).to_be_bytes());
    block.extend_from_slice(&1i16.to_be_bytes());
    block.extend_from_slice(&(16 + packets.len() as u32).to_be_bytes());
    block.extend_from_slice(&1u16.to_be_bytes());
    block.extend_from_slice(&(-1i16).to_be_bytes());
    block.extend_from_slice(&(packets.len() as u32).to_be_bytes());
    block.extend_from_slice(&packets);
    block
}

/// The graphic attribute table, one column per detection.
fn graphic_lines(detections: &[Detection]) -> Vec<String> {
    let mut lines = [
        " TYPE STID".to_owned(),
        " AZ    RAN".to_owned(),
        " LLDV  MDV".to_owned(),
        " AVGDV    ".to_owned(),
        " BASE DPTH".to_owned(),
    ];
    for d in detections {
        let (az, nm) = azran(d);
        lines[0] += &format!("{:>5}{:>5}", kind(d), d.storm_id);
        lines[1] += &format!("{az:>5}{nm:>5}");
        lines[2] += &format!("{:>5}{:>5}", 50, 79);
        lines[3] += &format!("{:>10}", 46);
        lines[4] += &format!("{:>6}{:>4}", "< 2.5", ">16");
    }
    lines.into_iter().map(line80).collect()
}

/// The graphic block with its page's five texts replaced (same lengths).
fn graphic(block: &[u8], detections: &[Detection]) -> Vec<u8> {
    let mut out = block.to_vec();
    assert_eq!(be16(block, 2), 2, "graphic block id");
    assert_eq!(be16(block, 8), 1, "one page");
    let page_end = 14 + usize::from(be16(block, 12));
    let lines = graphic_lines(detections);
    let (mut at, mut k) = (14, 0);
    while at < page_end {
        let (code, len) = (be16(block, at), usize::from(be16(block, at + 2)));
        if code == 8 {
            assert_eq!(len, 86, "an 80-character text packet");
            out[at + 10..at + 90].copy_from_slice(lines[k].as_bytes());
            k += 1;
        }
        at += 4 + len;
    }
    assert_eq!(k, 5, "five text lines");
    out
}

/// The detection table page, as its character counts and texts, −1 last.
fn table_page(detections: &[Detection], radar_id: u16, when: &str) -> Vec<u8> {
    let tvs = detections.iter().filter(|d| !d.elevated).count();
    let etvs = detections.len() - tvs;
    let mut lines = vec![
        "                            Tornado Vortex Signature".to_owned(),
        format!(
            "      Radar Id {radar_id:>3}   Date/Time  {when}   Number of TVS/ETVS  {tvs:>3}/{etvs:>3}"
        ),
        String::new(),
        " Feat  Storm   AZ/RAN  AVGDV  LLDV  MXDV/Hgt   Depth    Base/Top   MXSHR/Hgt".to_owned(),
        " Type    ID   (deg,nm)  (kt)  (kt)  (kt,kft)   (kft)     (kft)     (E-3/s,kft)".to_owned(),
        String::new(),
    ];
    // The table lists TVSs before ETVSs (the real product's order).
    for d in detections
        .iter()
        .filter(|d| !d.elevated)
        .chain(detections.iter().filter(|d| d.elevated))
    {
        let (az, nm) = azran(d);
        lines.push(format!(
            "{:>5}    {:<2}   {az:>3}/{nm:>3}    46    50    79/ 5.6   >16.0  < 2.5/ 18.5    37/ 5.6",
            kind(d),
            d.storm_id
        ));
    }
    let mut page = Vec::new();
    for l in lines.into_iter().map(line80) {
        page.extend_from_slice(&80u16.to_be_bytes());
        page.extend_from_slice(l.as_bytes());
    }
    page.extend_from_slice(&(-1i16).to_be_bytes());
    page
}

/// The tabular block with the detection page first.
fn tabular(block: &[u8], page: &[u8]) -> Vec<u8> {
    assert_eq!(be16(block, 2), 3, "tabular block id");
    assert_eq!(be32(block, 4) as usize, block.len(), "tabular block length");
    assert_eq!(be32(block, 8 + 8), be32(block, 4) - 8, "repeated length");
    let pages_at = 8 + 120 + 2;
    let mut out = block[..pages_at + 2].to_vec();
    out.extend_from_slice(page);
    out.extend_from_slice(&block[pages_at + 2..]);
    let pages = be16(block, pages_at) + 1;
    put16(&mut out, pages_at, pages);
    let length = out.len() as u32;
    put32(&mut out, 4, length);
    put32(&mut out, 8 + 8, length - 8);
    out
}

/// MM:DD:YY/HH:MM:SS of the volume scan (description halfwords 21–23:
/// days since 1969-12-31, seconds of the day).
fn volume_time(msg: &[u8]) -> String {
    let days = i64::from(be16(msg, 40));
    let s = u32::from(be16(msg, 42)) << 16 | u32::from(be16(msg, 44));
    let date = time::Date::from_calendar_date(1969, time::Month::December, 31).unwrap()
        + time::Duration::days(days);
    format!(
        "{:02}:{:02}:{:02}/{:02}:{:02}:{:02}",
        u8::from(date.month()),
        date.day(),
        date.year() % 100,
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// `base` (a TVS product without detections) with `detections` added.
pub fn with_detections(base: &[u8], detections: &[Detection]) -> Vec<u8> {
    let wmo = base
        .windows(3)
        .enumerate()
        .filter(|(_, w)| w == b"\r\r\n")
        .nth(1)
        .unwrap()
        .0
        + 3;
    let msg = &base[wmo..];
    let length = be32(msg, 8) as usize;
    let trailer = &msg[length..];
    let msg = &msg[..length];
    assert_eq!(be16(msg, 0), 61, "a TVS product");
    let (sym, gra, tab) = (
        be32(msg, 108),
        be32(msg, 112) as usize,
        be32(msg, 116) as usize,
    );
    assert_eq!(sym, 0, "a product without a symbology block");
    assert_eq!((be16(msg, 92), be16(msg, 94)), (0, 0), "no detection");
    let symbology = symbology(detections);
    let graphic = graphic(&msg[gra * 2..tab * 2], detections);
    let page = table_page(detections, be16(msg, 12), &volume_time(msg));
    let tabular = tabular(&msg[tab * 2..], &page);

    let mut out = msg[..120].to_vec();
    let tvs = detections.iter().filter(|d| !d.elevated).count() as u16;
    put16(&mut out, 92, tvs);
    put16(&mut out, 94, detections.len() as u16 - tvs);
    let graphic_hw = (120 + symbology.len()) / 2;
    let tabular_hw = graphic_hw + graphic.len() / 2;
    put32(&mut out, 108, 60);
    put32(&mut out, 112, graphic_hw as u32);
    put32(&mut out, 116, tabular_hw as u32);
    out.extend_from_slice(&symbology);
    out.extend_from_slice(&graphic);
    out.extend_from_slice(&tabular);
    let length = out.len() as u32;
    put32(&mut out, 8, length);
    put16(&mut out, 16, 5);
    let mut file = base[..wmo].to_vec();
    file.extend_from_slice(&out);
    file.extend_from_slice(trailer);
    file
}
