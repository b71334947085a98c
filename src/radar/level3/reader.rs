//! A bounds-checked big-endian cursor: every read says what it reads, and
//! a read past the end is a [`DecodeError`] naming the block and the byte,
//! never a panic. Lengths read from the product become sub-readers only
//! after they are checked against what remains, so nothing is allocated
//! for bytes the product does not have.
use super::error::{Block, DecodeError};

#[derive(Debug, Clone)]
pub(super) struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Offset of `data[0]` in the file (or the decompressed message).
    origin: usize,
    block: Block,
    decompressed: bool,
}

pub(super) type Result<T> = std::result::Result<T, DecodeError>;

impl<'a> Reader<'a> {
    pub(super) fn new(data: &'a [u8], origin: usize, block: Block, decompressed: bool) -> Self {
        Reader {
            data,
            pos: 0,
            origin,
            block,
            decompressed,
        }
    }

    /// The offset of the next byte in the file.
    pub(super) fn offset(&self) -> usize {
        self.origin + self.pos
    }

    pub(super) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    pub(super) fn is_empty(&self) -> bool {
        self.remaining() == 0
    }

    /// An error at the current byte.
    pub(super) fn error(&self, reason: impl Into<String>) -> DecodeError {
        self.error_at(self.offset(), reason)
    }

    /// An error at the file offset `offset`.
    pub(super) fn error_at(&self, offset: usize, reason: impl Into<String>) -> DecodeError {
        DecodeError {
            block: self.block,
            offset,
            decompressed: self.decompressed,
            reason: reason.into(),
        }
    }

    /// The next `n` bytes.
    pub(super) fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.error(format!(
                "truncated: {what} needs {n} bytes, {} remain",
                self.remaining()
            )));
        }
        let out = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    /// A reader over the next `n` bytes, in the same block.
    pub(super) fn sub(&mut self, n: usize, what: &str) -> Result<Reader<'a>> {
        self.sub_in(n, what, self.block)
    }

    /// A reader over the next `n` bytes, attributed to `block`.
    pub(super) fn sub_in(&mut self, n: usize, what: &str, block: Block) -> Result<Reader<'a>> {
        let origin = self.offset();
        let data = self.bytes(n, what)?;
        Ok(Reader::new(data, origin, block, self.decompressed))
    }

    pub(super) fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.bytes(1, what)?[0])
    }

    pub(super) fn u16(&mut self, what: &str) -> Result<u16> {
        let b = self.bytes(2, what)?;
        Ok(u16::from_be_bytes([b[0], b[1]]))
    }

    pub(super) fn i16(&mut self, what: &str) -> Result<i16> {
        let b = self.bytes(2, what)?;
        Ok(i16::from_be_bytes([b[0], b[1]]))
    }

    pub(super) fn u32(&mut self, what: &str) -> Result<u32> {
        let b = self.bytes(4, what)?;
        Ok(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    pub(super) fn i32(&mut self, what: &str) -> Result<i32> {
        let b = self.bytes(4, what)?;
        Ok(i32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A block divider: the halfword -1 (ICD 2620001, every block starts
    /// with one).
    pub(super) fn divider(&mut self, what: &str) -> Result<()> {
        let at = self.offset();
        let v = self.i16(what)?;
        if v != -1 {
            return Err(self.error_at(at, format!("{what} must be the divider -1, found {v}")));
        }
        Ok(())
    }

    /// The rest must have been read.
    pub(super) fn finish(&self, what: &str) -> Result<()> {
        if self.is_empty() {
            Ok(())
        } else {
            Err(self.error(format!(
                "{what} leaves {} bytes unread within its declared length",
                self.remaining()
            )))
        }
    }
}

/// Product text as characters: each byte is one character (ISO 8859-1, of
/// which the products' ASCII is a part), so no byte is refused or lost.
pub(super) fn text(bytes: &[u8]) -> String {
    bytes.iter().map(|&b| char::from(b)).collect()
}
