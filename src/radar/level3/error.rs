//! The decoder's one error: which block, which byte, what was wrong.
use serde::Serialize;
use std::fmt;

/// The part of a Level-III product a byte belongs to (ICD 2620001 §3.3:
/// message header block, product description block, product symbology,
/// graphic alphanumeric and tabular alphanumeric blocks; the WMO/AWIPS
/// communications header before them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Block {
    WmoHeader,
    MessageHeader,
    ProductDescription,
    Compression,
    Symbology,
    Graphic,
    Tabular,
    Trailer,
}

impl fmt::Display for Block {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Block::WmoHeader => "WMO/AWIPS header",
            Block::MessageHeader => "message header block",
            Block::ProductDescription => "product description block",
            Block::Compression => "compressed data",
            Block::Symbology => "product symbology block",
            Block::Graphic => "graphic alphanumeric block",
            Block::Tabular => "tabular alphanumeric block",
            Block::Trailer => "end of the product",
        })
    }
}

/// A malformed or truncated product. `offset` is the byte offset in the
/// file; in a bzip2-compressed product, past the product description block
/// it is the offset in the decompressed message (`decompressed` is true).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, thiserror::Error)]
pub struct DecodeError {
    pub block: Block,
    pub offset: usize,
    pub decompressed: bool,
    pub reason: String,
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let place = if self.decompressed {
            "byte of the decompressed message"
        } else {
            "byte"
        };
        write!(
            f,
            "{}, {place} {}: {}",
            self.block, self.offset, self.reason
        )
    }
}
