//! The protobuf wire format, only as much as FRI needs, without allocating: a reader that checks
//! structure as a conforming proto2 parser does (the differential test against prost in
//! `tests/main.rs` holds it to that), and a writer into a caller's fixed buffer.
//!
//! Wire rules used (protobuf encoding guide): a key is the varint `field << 3 | wire type`; wire
//! types 0 varint, 1 fixed 64-bit, 2 length-delimited, 3/4 group start/end (deprecated, skipped),
//! 5 fixed 32-bit; field 0 and wire types 6–7 are invalid; a varint has at most 10 bytes.

/// Nesting deeper than this (messages and groups) is refused, as prost does.
const MAX_DEPTH: u32 = 100;

/// A wire type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Wire {
    Varint,
    Fixed64,
    Len,
    StartGroup,
    EndGroup,
    Fixed32,
}

/// A structural error (the message is not valid protobuf).
pub(crate) type WireError = &'static str;

/// Reads fields from a byte slice.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reader<'a> {
    buf: &'a [u8],
    depth: u32,
}

impl<'a> Reader<'a> {
    /// A reader over a whole message.
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self { buf, depth: 0 }
    }

    /// Whether every byte has been consumed.
    pub(crate) fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], WireError> {
        if n > self.buf.len() {
            return Err("truncated field");
        }
        let (head, rest) = self.buf.split_at(n);
        self.buf = rest;
        Ok(head)
    }

    /// One varint.
    pub(crate) fn varint(&mut self) -> Result<u64, WireError> {
        let mut v = 0u64;
        for i in 0..10 {
            let Some((&b, rest)) = self.buf.split_first() else {
                return Err("truncated varint");
            };
            self.buf = rest;
            if i == 9 && b > 1 {
                return Err("varint longer than 64 bits");
            }
            v |= u64::from(b & 0x7f) << (7 * i);
            if b < 0x80 {
                return Ok(v);
            }
        }
        unreachable!("the tenth byte is at most 1, so the loop returns")
    }

    /// The next key: field number and wire type.
    pub(crate) fn key(&mut self) -> Result<(u32, Wire), WireError> {
        let k = self.varint()?;
        if k > u64::from(u32::MAX) {
            return Err("key out of range");
        }
        let wire = match k & 7 {
            0 => Wire::Varint,
            1 => Wire::Fixed64,
            2 => Wire::Len,
            3 => Wire::StartGroup,
            4 => Wire::EndGroup,
            5 => Wire::Fixed32,
            _ => return Err("invalid wire type"),
        };
        let field = (k >> 3) as u32;
        if field == 0 {
            return Err("field number 0");
        }
        Ok((field, wire))
    }

    /// A fixed 64-bit double.
    pub(crate) fn double(&mut self) -> Result<f64, WireError> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    /// A length-delimited field's body, as a reader one level deeper.
    pub(crate) fn nested(&mut self) -> Result<Reader<'a>, WireError> {
        let len = self.varint()?;
        let len = usize::try_from(len).map_err(|_| "length out of range")?;
        let buf = self.take(len)?;
        if self.depth + 1 >= MAX_DEPTH {
            return Err("nested too deeply");
        }
        Ok(Reader {
            buf,
            depth: self.depth + 1,
        })
    }

    /// Skip a field this schema does not know.
    pub(crate) fn skip(&mut self, field: u32, wire: Wire) -> Result<(), WireError> {
        match wire {
            Wire::Varint => self.varint().map(drop),
            Wire::Fixed64 => self.take(8).map(drop),
            Wire::Fixed32 => self.take(4).map(drop),
            Wire::Len => self.nested().map(drop),
            Wire::EndGroup => Err("unexpected end of group"),
            Wire::StartGroup => {
                if self.depth + 1 >= MAX_DEPTH {
                    return Err("nested too deeply");
                }
                self.depth += 1;
                loop {
                    let (f, w) = self.key()?;
                    if w == Wire::EndGroup {
                        if f != field {
                            return Err("mismatched end of group");
                        }
                        break;
                    }
                    self.skip(f, w)?;
                }
                self.depth -= 1;
                Ok(())
            }
        }
    }

    /// A scalar varint field (int32, uint32, enum), checking its wire type.
    pub(crate) fn scalar(&mut self, wire: Wire) -> Result<u64, WireError> {
        if wire != Wire::Varint {
            return Err("wrong wire type for a varint field");
        }
        self.varint()
    }

    /// A length-delimited (message) field, checking its wire type.
    pub(crate) fn message(&mut self, wire: Wire) -> Result<Reader<'a>, WireError> {
        if wire != Wire::Len {
            return Err("wrong wire type for a message field");
        }
        self.nested()
    }

    /// A repeated double, packed or not (a proto2 parser accepts both); calls `push` per value.
    pub(crate) fn repeated_double(
        &mut self,
        wire: Wire,
        mut push: impl FnMut(f64),
    ) -> Result<(), WireError> {
        match wire {
            Wire::Fixed64 => push(self.double()?),
            Wire::Len => {
                let mut r = self.nested()?;
                if r.buf.len() % 8 != 0 {
                    return Err("packed doubles not a multiple of 8 bytes");
                }
                while !r.is_empty() {
                    push(r.double()?);
                }
            }
            _ => return Err("wrong wire type for a repeated double"),
        }
        Ok(())
    }

    /// A repeated varint, packed or not; the values are checked and dropped.
    pub(crate) fn repeated_varint(&mut self, wire: Wire) -> Result<(), WireError> {
        match wire {
            Wire::Varint => self.varint().map(drop),
            Wire::Len => {
                let mut r = self.nested()?;
                while !r.is_empty() {
                    r.varint()?;
                }
                Ok(())
            }
            _ => Err("wrong wire type for a repeated varint"),
        }
    }
}

/// Bytes a varint takes.
pub(crate) fn varint_len(v: u64) -> usize {
    (64 - (v | 1).leading_zeros() as usize).div_ceil(7)
}

/// Writes into a fixed buffer; running out of room is an error, never a reallocation.
#[derive(Debug)]
pub(crate) struct Writer<'a> {
    buf: &'a mut [u8],
    len: usize,
}

/// The buffer is too small.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Full;

impl<'a> Writer<'a> {
    pub(crate) fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, len: 0 }
    }

    /// Bytes written.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    fn bytes(&mut self, b: &[u8]) -> Result<(), Full> {
        let end = self.len + b.len();
        self.buf
            .get_mut(self.len..end)
            .ok_or(Full)?
            .copy_from_slice(b);
        self.len = end;
        Ok(())
    }

    pub(crate) fn varint(&mut self, mut v: u64) -> Result<(), Full> {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                return self.bytes(&[b]);
            }
            self.bytes(&[b | 0x80])?;
        }
    }

    pub(crate) fn key(&mut self, field: u32, wire: Wire) -> Result<(), Full> {
        let w = match wire {
            Wire::Varint => 0,
            Wire::Fixed64 => 1,
            Wire::Len => 2,
            Wire::StartGroup => 3,
            Wire::EndGroup => 4,
            Wire::Fixed32 => 5,
        };
        self.varint(u64::from(field) << 3 | w)
    }

    /// A varint field.
    pub(crate) fn uint(&mut self, field: u32, v: u64) -> Result<(), Full> {
        self.key(field, Wire::Varint)?;
        self.varint(v)
    }

    /// The key and length of a length-delimited field whose body follows.
    pub(crate) fn begin(&mut self, field: u32, body_len: usize) -> Result<(), Full> {
        self.key(field, Wire::Len)?;
        self.varint(body_len as u64)
    }

    /// A bare little-endian double (inside a packed field or after a fixed-64 key).
    pub(crate) fn raw_double(&mut self, v: f64) -> Result<(), Full> {
        self.bytes(&v.to_le_bytes())
    }

    /// A fixed-64 double field.
    pub(crate) fn double(&mut self, field: u32, v: f64) -> Result<(), Full> {
        self.key(field, Wire::Fixed64)?;
        self.raw_double(v)
    }
}
