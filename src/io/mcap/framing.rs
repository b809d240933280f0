//! MCAP's records as the session reader walks them: the opcodes it uses,
//! a decompressed chunk's records, each body checked to fit before it is
//! handed out, and reads that never allocate past what the input holds.

use std::io::Read;

use super::error::SessionProblem;

/// The opcode of an MCAP message record.
pub(super) const MESSAGE_OPCODE: u8 = 0x05;
/// The other records a session reader uses (MCAP spec opcodes); every
/// other record is skipped unparsed.
pub(super) const FOOTER_OPCODE: u8 = 0x02;
pub(super) const SCHEMA_OPCODE: u8 = 0x03;
pub(super) const CHANNEL_OPCODE: u8 = 0x04;
pub(super) const CHUNK_OPCODE: u8 = 0x06;
pub(super) const METADATA_OPCODE: u8 = 0x0C;

/// The records of a decompressed chunk, framed as MCAP frames them (an
/// opcode, a `u64` length, the body), each body checked to fit before it
/// is handed out. (The file's own records are walked by
/// `read_session_from`, from the reader.)
pub(super) struct Records<'a> {
    rest: &'a [u8],
    failed: bool,
}

impl<'a> Records<'a> {
    pub(super) fn new(bytes: &'a [u8]) -> Self {
        Self {
            rest: bytes,
            failed: false,
        }
    }
}

impl<'a> Iterator for Records<'a> {
    type Item = Result<(u8, &'a [u8]), SessionProblem>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() || self.failed {
            return None;
        }
        let truncated = || SessionProblem::Corrupt("truncated record inside a chunk".to_owned());
        let framed = (|| {
            let (&op, tail) = self.rest.split_first()?;
            let len = u64::from_le_bytes(tail.get(..8)?.try_into().ok()?);
            let len = usize::try_from(len).ok()?;
            let body = tail.get(8..8usize.checked_add(len)?)?;
            Some((op, body, &tail[8 + len..]))
        })();
        match framed {
            Some((op, body, rest)) => {
                self.rest = rest;
                Some(Ok((op, body)))
            }
            None => {
                self.failed = true;
                Some(Err(truncated()))
            }
        }
    }
}

/// Whether the length-prefixed fields of record `op` fit in its `body`:
/// the mcap crate allocates a field's claimed length before it checks it
/// (found by the fuzz tests: 1.2 GB for a 0.7 MB file), so the reader
/// checks first.
pub(super) fn fields_fit(op: u8, body: &[u8]) -> bool {
    let mut at = 0usize;
    let fixed = |n: usize, at: &mut usize| -> bool {
        *at = at.saturating_add(n);
        *at <= body.len()
    };
    let prefixed = |width: usize, at: &mut usize| -> Option<usize> {
        let bytes = body.get(*at..at.checked_add(width)?)?;
        let mut word = [0u8; 8];
        word[..width].copy_from_slice(bytes);
        let len = usize::try_from(u64::from_le_bytes(word)).ok()?;
        let end = at.checked_add(width)?.checked_add(len)?;
        (end <= body.len()).then(|| {
            let start = *at + width;
            *at = end;
            start
        })
    };
    // A map<string, string>: a u32 byte length, then key and value strings.
    let map = |at: &mut usize| -> bool {
        let Some(start) = prefixed(4, at) else {
            return false;
        };
        let end = *at;
        let mut inner = start;
        while inner < end {
            for _ in 0..2 {
                match prefixed(4, &mut inner) {
                    Some(_) if inner <= end => {}
                    _ => return false,
                }
            }
        }
        true
    };
    match op {
        SCHEMA_OPCODE => {
            fixed(2, &mut at)
                && prefixed(4, &mut at).is_some()
                && prefixed(4, &mut at).is_some()
                && prefixed(4, &mut at).is_some()
        }
        CHANNEL_OPCODE => {
            fixed(4, &mut at)
                && prefixed(4, &mut at).is_some()
                && prefixed(4, &mut at).is_some()
                && map(&mut at)
        }
        METADATA_OPCODE => prefixed(4, &mut at).is_some() && map(&mut at),
        CHUNK_OPCODE => {
            fixed(28, &mut at) && prefixed(4, &mut at).is_some() && prefixed(8, &mut at).is_some()
        }
        _ => true,
    }
}

/// What `decoder` gives, up to one byte past `size` (so a chunk that says
/// less than it holds is caught), growing from `reserve` bytes as it comes.
pub(super) fn read_capped(
    decoder: impl Read,
    size: usize,
    reserve: usize,
) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(reserve);
    decoder.take(size as u64 + 1).read_to_end(&mut out)?;
    Ok(out)
}

/// Reads the next `len` bytes into `body` (its capacity is kept for the
/// next record); `len` is known to fit in what is left of the input.
pub(super) fn read_into(
    reader: &mut impl Read,
    body: &mut Vec<u8>,
    len: u64,
) -> std::io::Result<()> {
    body.clear();
    // Exact: a doubled capacity would hold up to twice the largest record.
    body.reserve_exact(len as usize);
    body.resize(len as usize, 0);
    reader.read_exact(body)
}
