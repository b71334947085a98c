//! What a Level-III product decodes to, field for field as the product
//! carries it (units of the product; SI conversion is the mapping's job).
use serde::Serialize;
use time::OffsetDateTime;

/// A decoded Level-III product.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Product {
    /// The WMO/AWIPS communications header, when the file has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wmo: Option<WmoHeader>,
    pub message: MessageHeader,
    pub description: ProductDescription,
    pub compression: Compression,
    /// Product symbology block: layers of packets, positions in km east
    /// and north of the radar.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub symbology: Option<Vec<Vec<Packet>>>,
    /// Graphic alphanumeric block: pages of packets, positions in screen
    /// pixels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub graphic: Option<Vec<Vec<Packet>>>,
    /// Tabular alphanumeric block: pages of text lines.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tabular: Option<Vec<Vec<String>>>,
}

/// `SDUS32 KJAX 111935` / `NSTJAX`: WMO abbreviated heading and AWIPS id.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct WmoHeader {
    /// T1T2A1A2ii, e.g. `SDUS32`.
    pub data_type: String,
    /// CCCC, the issuing office, e.g. `KJAX`.
    pub office: String,
    /// YYGGgg: day of month, hour, minute (UTC).
    pub issued: String,
    /// NNNxxx: product category and radar, e.g. `NSTJAX`.
    pub awips_id: String,
}

/// The message header block (ICD 2620001 Figure 3-3, halfwords 1–9).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MessageHeader {
    /// Message code (the product code for products).
    pub code: u16,
    #[serde(with = "time::serde::rfc3339")]
    pub time: OffsetDateTime,
    /// Length of the message in bytes, this header included.
    pub length_bytes: u32,
    pub source_id: i16,
    pub destination_id: i16,
    pub blocks: u16,
}

/// The product description block (ICD 2620001 Figure 3-6, halfwords
/// 10–60).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProductDescription {
    /// Radar latitude, product value × 0.001.
    pub radar_lat_deg: f64,
    /// Radar longitude, product value × 0.001.
    pub radar_lon_deg: f64,
    /// Radar height above mean sea level, feet.
    pub radar_height_ft: i16,
    pub product_code: i16,
    pub operational_mode: i16,
    pub vcp: i16,
    pub sequence_number: i16,
    pub volume_scan_number: i16,
    /// Volume scan start time.
    #[serde(with = "time::serde::rfc3339")]
    pub volume_scan_time: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    pub generation_time: OffsetDateTime,
    pub elevation_number: i16,
    /// Product-dependent parameters 1–10 (halfwords 27, 28, 30, 47–53).
    pub dependent: [i16; 10],
    /// Data level thresholds (halfwords 31–46).
    pub thresholds: [i16; 16],
    pub version: u8,
    pub spot_blank: u8,
    /// Offsets of the three blocks from the message start, in halfwords
    /// (0: block absent).
    pub symbology_offset_hw: u32,
    pub graphic_offset_hw: u32,
    pub tabular_offset_hw: u32,
}

/// How the data after the product description block is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Compression {
    None,
    Bzip2 {
        compressed_bytes: usize,
        uncompressed_bytes: usize,
    },
}

/// A position: km east/north of the radar in the symbology block (the
/// product's 1/4 km units × 0.25), pixels in the graphic block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

/// A display packet (ICD 2620001 §3.3.3 and the packet figures of its
/// appendix), the ones products 141, 61 and 58 use.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "packet", rename_all = "snake_case")]
pub enum Packet {
    /// Packets 1 (write text, no value) and 8 (write text with a colour
    /// value).
    Text {
        code: u16,
        #[serde(skip_serializing_if = "Option::is_none")]
        color: Option<u16>,
        at: Point,
        text: String,
    },
    /// Packet 2, special symbols: each character a symbol (`!` past storm
    /// position, `"` current, `#` forecast, `$` past MDA position, `%`
    /// forecast MDA position).
    SpecialSymbol { at: Point, symbols: String },
    /// Packets 3, 11–15, 19, 20, 25, 26: one or more point symbols.
    Symbols { code: u16, symbols: Vec<Symbol> },
    /// Packets 6 (no value) and 9 (with colour value): a polyline.
    LinkedVector {
        code: u16,
        #[serde(skip_serializing_if = "Option::is_none")]
        color: Option<u16>,
        points: Vec<Point>,
    },
    /// Packets 7 (no value) and 10 (with colour value): line segments.
    Vectors {
        code: u16,
        #[serde(skip_serializing_if = "Option::is_none")]
        color: Option<u16>,
        segments: Vec<[Point; 2]>,
    },
    /// Packets 23 (SCIT past data) and 24 (SCIT forecast data): packets 2,
    /// 6 and 25 of one storm's or circulation's track.
    Scit { code: u16, packets: Vec<Packet> },
}

/// One point symbol and what its packet says of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Symbol {
    pub at: Point,
    #[serde(flatten)]
    pub detail: SymbolDetail,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum SymbolDetail {
    /// Packets 12 (TVS), 26 (ETVS), 13, 14 (hail): the position alone.
    Position {},
    /// Packets 3 (mesocyclone), 11 (3D correlated shear), 25 (STI circle).
    Radius { radius: f64 },
    /// Packet 15: the two-character storm id.
    StormId { storm_id: String },
    /// Packet 19 (HDA): probability of hail and severe hail (%), maximum
    /// hail size (inches).
    Hail { poh: i16, posh: i16, max_size: u16 },
    /// Packet 20, point feature: its type (1 mesocyclone extrapolated, 3
    /// mesocyclone, 5 TVS extrapolated, 6 ETVS extrapolated, 7 TVS, 8 ETVS,
    /// 9 MDA, 10 MDA elevated, 11 MDA weak) and attribute, which for types
    /// other than 5–8 is the feature's radius (`radius`).
    PointFeature {
        feature_type: u16,
        attribute: u16,
        #[serde(skip_serializing_if = "Option::is_none")]
        radius: Option<f64>,
    },
}
