//! The US tornado record of the NOAA Storm Prediction Center (SPC), 1950–2018,
//! as shipped in `tests/fixtures/spc/1950-2018-torn-aspath.zip` (a shapefile;
//! public domain). Only the dBase attribute table (`.dbf`) is read: every
//! field the risk model needs is an attribute (start and end points, F/EF
//! magnitude, length in miles, width in yards, year, month, state).
//!
//! Pure: the caller reads the file; this module parses its bytes with the
//! `zip` and `dbase` crates.

use dbase::FieldValue;
use std::io::{Cursor, Read};

/// One tornado of the record (one row of the attribute table).
#[derive(Debug, Clone, PartialEq)]
pub struct TornadoRecord {
    /// SPC tornado number within its year (`om`).
    pub om: i64,
    pub year: i32,
    pub month: u32,
    /// Two-letter state abbreviation (`st`).
    pub state: String,
    /// F (before February 2007) or EF magnitude 0–5; −9 when unknown (`mag`).
    pub mag: i32,
    /// Start point (`slat`, `slon`), degrees.
    pub start_lat: f64,
    pub start_lon: f64,
    /// End point (`elat`, `elon`), degrees; 0.0 when the record has none.
    pub end_lat: f64,
    pub end_lon: f64,
    /// Path length (`len`), statute miles.
    pub length_mi: f64,
    /// Path width (`wid`), yards.
    pub width_yd: f64,
}

/// Why the record could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("not a readable zip archive: {0}")]
    Zip(#[from] zip::result::ZipError),
    #[error("the archive holds no .dbf attribute table")]
    NoTable,
    #[error("reading the attribute table: {0}")]
    Io(#[from] std::io::Error),
    #[error("the attribute table: {0}")]
    Dbase(#[from] dbase::Error),
    #[error("row {row}: field `{field}` is missing or not of its type")]
    Field { row: usize, field: &'static str },
}

/// Every row of the first `.dbf` table in the zip archive `bytes`.
pub fn read_zip(bytes: &[u8]) -> Result<Vec<TornadoRecord>, RecordError> {
    let mut archive = zip::ZipArchive::new(Cursor::new(bytes))?;
    for i in 0..archive.len() {
        let mut file = archive.by_index(i)?;
        if file.name()?.to_ascii_lowercase().ends_with(".dbf") {
            let mut table = Vec::new();
            file.read_to_end(&mut table)?;
            return read_dbf(&table);
        }
    }
    Err(RecordError::NoTable)
}

/// Every row of a dBase attribute table of the SPC layout.
pub fn read_dbf(table: &[u8]) -> Result<Vec<TornadoRecord>, RecordError> {
    let mut reader = dbase::Reader::new(Cursor::new(table))?;
    let mut out = Vec::new();
    for (row, record) in reader.iter_records().enumerate() {
        let record = record?;
        let num = |field: &'static str| match record.get(field) {
            Some(FieldValue::Numeric(Some(v))) => Ok(*v),
            _ => Err(RecordError::Field { row, field }),
        };
        let state = match record.get("st") {
            Some(FieldValue::Character(Some(s))) => s.trim().to_owned(),
            _ => return Err(RecordError::Field { row, field: "st" }),
        };
        out.push(TornadoRecord {
            om: num("om")? as i64,
            year: num("yr")? as i32,
            month: num("mo")? as u32,
            state,
            mag: num("mag")? as i32,
            start_lat: num("slat")?,
            start_lon: num("slon")?,
            end_lat: num("elat")?,
            end_lon: num("elon")?,
            length_mi: num("len")?,
            width_yd: num("wid")?,
        });
    }
    Ok(out)
}
