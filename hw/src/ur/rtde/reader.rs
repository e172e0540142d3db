//! The cursor every RTDE decoder reads a payload with: fields taken in order, each named in
//! the error when the payload is short or has bytes left over.

use super::error::{RtdeError, RtdeResult};

/// Reads fields off a payload, naming each one in its error.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    pub(crate) fn take(&mut self, n: usize, field: &'static str) -> RtdeResult<&'a [u8]> {
        let left = self.bytes.len() - self.at;
        if left < n {
            return Err(RtdeError::Truncated {
                field,
                needed: n,
                available: left,
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    pub(crate) fn u8(&mut self, field: &'static str) -> RtdeResult<u8> {
        Ok(self.take(1, field)?[0])
    }

    pub(crate) fn array<const N: usize>(&mut self, field: &'static str) -> RtdeResult<[u8; N]> {
        let s = self.take(N, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub(crate) fn rest(&mut self) -> &'a [u8] {
        let s = &self.bytes[self.at..];
        self.at = self.bytes.len();
        s
    }

    pub(crate) fn finish(&self, field: &'static str) -> RtdeResult<()> {
        let left = self.bytes.len() - self.at;
        if left == 0 {
            Ok(())
        } else {
            Err(RtdeError::Malformed {
                field,
                reason: format!("{left} unexpected trailing byte(s)"),
            })
        }
    }
}
