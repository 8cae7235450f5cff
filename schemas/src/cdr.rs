//! A small hand-written ROS 2 CDR (XCDR1, little-endian) codec.
//!
//! Layout rules implemented here (OMG CDR as used by ROS 2 `rmw`):
//! - a 4-byte encapsulation header `00 01 00 00` (`CDR_LE`, options 0) starts every payload;
//! - every primitive of size `n` (1, 2, 4 or 8 bytes) is aligned to a multiple of `n`, counted
//!   from the first byte *after* the encapsulation header; padding bytes are zero;
//! - `bool` is one byte (0 or 1);
//! - `string` is a `u32` length that counts the terminating NUL, the UTF-8 bytes, then the NUL;
//! - an unbounded sequence `T[]` is a `u32` element count followed by the elements;
//! - a fixed array `T[N]` is just the `N` elements.
//!
//! The reader borrows from the input: strings come back as `&str` slices of the payload, so the
//! IMU hot path decodes without touching the heap.

use crate::error::{Error, Result};

/// The encapsulation header written before every payload: CDR, little-endian, no options.
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Bytes of the encapsulation header.
const HEADER_LEN: usize = 4;

/// Serialises one message into a reusable buffer.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// A writer whose buffer already holds the encapsulation header.
    pub fn new() -> Self {
        let mut buf = Vec::with_capacity(256);
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        Self { buf }
    }

    /// Empties the buffer (keeping its capacity) and writes the encapsulation header again.
    pub fn reset(&mut self) {
        self.buf.clear();
        self.buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
    }

    /// The serialised bytes so far, header included.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Takes the serialised bytes, header included.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - HEADER_LEN;
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// Writes a `bool` as one byte.
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// Writes a `uint8`/`byte`/`char`.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// Writes an `int8`.
    pub fn i8(&mut self, v: i8) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `uint16`, aligned to 2.
    pub fn u16(&mut self, v: u16) {
        self.align(2);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `uint32`, aligned to 4.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes an `int32`, aligned to 4.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `float64`, aligned to 8.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a sequence length (`u32`). Lengths above `u32::MAX` cannot be encoded; callers
    /// hold in-memory messages far below that, so the length saturates instead of panicking.
    pub fn seq_len(&mut self, len: usize) {
        self.u32(u32::try_from(len).unwrap_or(u32::MAX));
    }

    /// Writes a `string`: length including the NUL, bytes, NUL.
    pub fn string(&mut self, s: &str) {
        self.seq_len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// Writes a `float64[]` sequence.
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.seq_len(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    /// Writes a `float64[N]` fixed array (no length prefix).
    pub fn f64_array(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }

    /// Writes a `string[]` sequence.
    pub fn string_seq<S: AsRef<str>>(&mut self, v: &[S]) {
        self.seq_len(v.len());
        for s in v {
            self.string(s.as_ref());
        }
    }

    /// Writes a `uint8[]` sequence.
    pub fn u8_seq(&mut self, v: &[u8]) {
        self.seq_len(v.len());
        self.buf.extend_from_slice(v);
    }
}

/// Reads one message from a borrowed payload.
///
/// Errors name the byte offset (counted from the start of the payload, header included) and
/// what was expected there.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
    type_name: &'static str,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header and positions the reader after it. `type_name` is used
    /// in error messages only.
    pub fn new(buf: &'a [u8], type_name: &'static str) -> Result<Self> {
        let Some(header) = buf.get(..HEADER_LEN) else {
            return Err(Error::Cdr {
                type_name,
                offset: 0,
                message: format!(
                    "expected a 4-byte encapsulation header, got {} bytes",
                    buf.len()
                ),
            });
        };
        if header[..2] != ENCAPSULATION_CDR_LE[..2] {
            return Err(Error::Cdr {
                type_name,
                offset: 0,
                message: format!(
                    "expected encapsulation 00 01 (CDR little-endian), got {:02x} {:02x}",
                    header[0], header[1]
                ),
            });
        }
        Ok(Self {
            buf,
            pos: HEADER_LEN,
            type_name,
        })
    }

    /// Current offset from the start of the payload (header included).
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn err(&self, message: String) -> Error {
        Error::Cdr {
            type_name: self.type_name,
            offset: self.pos,
            message,
        }
    }

    fn align(&mut self, n: usize) -> Result<()> {
        let rel = self.pos - HEADER_LEN;
        let pad = (n - rel % n) % n;
        if pad > self.remaining() {
            return Err(self.err(format!(
                "expected {pad} padding bytes, got {} bytes before the end",
                self.remaining()
            )));
        }
        self.pos += pad;
        Ok(())
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.err(format!(
                "expected {n} bytes for {what}, got {} bytes before the end",
                self.remaining()
            )));
        }
        let out = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        self.align(N)?;
        let bytes = self.take(N, what)?;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        Ok(out)
    }

    /// Reads a `bool`; bytes other than 0 and 1 are an error.
    pub fn bool(&mut self) -> Result<bool> {
        match self.take(1, "bool")?[0] {
            0 => Ok(false),
            1 => Ok(true),
            other => {
                self.pos -= 1;
                Err(self.err(format!("expected bool 0 or 1, got {other}")))
            }
        }
    }

    /// Reads a `uint8`.
    pub fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1, "uint8")?[0])
    }

    /// Reads an `int8`.
    pub fn i8(&mut self) -> Result<i8> {
        Ok(i8::from_le_bytes(self.array::<1>("int8")?))
    }

    /// Reads a `uint16`.
    pub fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.array("uint16")?))
    }

    /// Reads a `uint32`.
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array("uint32")?))
    }

    /// Reads an `int32`.
    pub fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.array("int32")?))
    }

    /// Reads a `float64`.
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array("float64")?))
    }

    /// Reads a sequence length and checks that at least `len * min_elem_size` bytes remain, so a
    /// corrupt length cannot make the caller reserve a huge buffer.
    pub fn seq_len(&mut self, min_elem_size: usize) -> Result<usize> {
        let at = self.pos;
        let len = self.u32()? as usize;
        if len.saturating_mul(min_elem_size) > self.remaining() {
            self.pos = at;
            return Err(self.err(format!(
                "sequence of {len} elements does not fit in the {} bytes left",
                self.remaining().saturating_sub(4)
            )));
        }
        Ok(len)
    }

    /// Reads a `string` as a borrowed `&str`.
    pub fn string(&mut self) -> Result<&'a str> {
        let at = self.pos;
        let len = self.u32()? as usize;
        if len == 0 {
            // Not what ROS 2 writes (it counts the NUL), but unambiguous: the empty string.
            return Ok("");
        }
        let bytes = self.take(len, "string")?;
        let (&last, body) = bytes
            .split_last()
            .ok_or_else(|| self.err("string of length 0".to_owned()))?;
        if last != 0 {
            self.pos = at;
            return Err(self.err(format!(
                "expected string of {len} bytes ending in NUL, got {last:#04x}"
            )));
        }
        std::str::from_utf8(body).map_err(|e| Error::Cdr {
            type_name: self.type_name,
            offset: at + 4,
            message: format!("string is not UTF-8: {e}"),
        })
    }

    /// Reads a `float64[N]` fixed array.
    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N]> {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = self.f64()?;
        }
        Ok(out)
    }

    /// Skips `n` `float64` values (aligned).
    pub fn skip_f64(&mut self, n: usize) -> Result<()> {
        self.align(8)?;
        self.take(n * 8, "float64 array")?;
        Ok(())
    }

    /// Reads a `float64[]` sequence.
    pub fn f64_seq(&mut self) -> Result<Vec<f64>> {
        let len = self.seq_len(8)?;
        (0..len).map(|_| self.f64()).collect()
    }

    /// Reads a `string[]` sequence into owned strings.
    pub fn string_seq(&mut self) -> Result<Vec<String>> {
        let len = self.seq_len(5)?;
        (0..len).map(|_| self.string().map(str::to_owned)).collect()
    }

    /// Reads a `uint8[]` sequence as a borrowed slice.
    pub fn u8_seq(&mut self) -> Result<&'a [u8]> {
        let len = self.seq_len(1)?;
        self.take(len, "uint8[]")
    }

    /// Checks that the whole payload was used. Up to 3 trailing bytes are accepted: some
    /// writers pad the payload to a multiple of 4.
    pub fn finish(&self) -> Result<()> {
        if self.remaining() > 3 {
            return Err(self.err(format!(
                "expected the end of the message, got {} more bytes",
                self.remaining()
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_is_relative_to_the_payload_start() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.0);
        // header (4) + u8 (1) + 7 padding + 8
        assert_eq!(w.as_bytes().len(), 4 + 1 + 7 + 8);
        assert_eq!(&w.as_bytes()[5..12], &[0; 7]);
        let mut r = CdrReader::new(w.as_bytes(), "test").unwrap();
        assert_eq!(r.u8().unwrap(), 7);
        assert_eq!(r.f64().unwrap().to_bits(), 1.0f64.to_bits());
        r.finish().unwrap();
    }

    #[test]
    fn strings_count_the_nul() {
        let mut w = CdrWriter::new();
        w.string("ab");
        w.string("");
        assert_eq!(
            &w.as_bytes()[4..],
            &[3, 0, 0, 0, b'a', b'b', 0, 0, 1, 0, 0, 0, 0]
        );
        let mut r = CdrReader::new(w.as_bytes(), "test").unwrap();
        assert_eq!(r.string().unwrap(), "ab");
        assert_eq!(r.string().unwrap(), "");
    }

    #[test]
    fn bad_inputs_are_errors_with_offsets() {
        assert!(CdrReader::new(&[0, 1], "t").is_err());
        assert!(CdrReader::new(&[0, 0, 0, 0], "t").is_err()); // big-endian
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2], "t").unwrap();
        assert!(r.bool().is_err());
        let mut r = CdrReader::new(&[0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff], "t").unwrap();
        let err = r.f64_seq().unwrap_err().to_string();
        assert!(err.contains("offset 4"), "{err}");
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2, 0, 0, 0, b'a', b'b'], "t").unwrap();
        assert!(r.string().is_err());
    }
}
