//! The size limits of a measurement file ([`Limits`]) and a reader that enforces them
//! ([`LimitedReader`]).

use super::error::DataError;

/// Caps on a streamed input: a file without newlines (`/dev/zero`) or a huge file fails at once
/// with the cap in the error instead of filling the memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most bytes read in all. Default 1 GiB.
    pub max_bytes: u64,
    /// Most bytes of one line, its `\n` not counted. Default 64 KiB.
    pub max_line: usize,
}

impl Limits {
    /// No caps (for text that is already in memory).
    pub const NONE: Self = Self {
        max_bytes: u64::MAX,
        max_line: usize::MAX,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_bytes: 1 << 30,
            max_line: 1 << 16,
        }
    }
}

/// A reader that enforces [`Limits`] on the bytes it passes on: a read that would take the total
/// past `max_bytes`, or a line past `max_line`, fails with an [`std::io::Error`] of kind
/// `InvalidData` that wraps [`DataError::TooLarge`] or [`DataError::LineTooLong`] (recovered by
/// [`MeasurementReader`](super::MeasurementReader); its `Display` is the same one line).
#[derive(Debug)]
pub struct LimitedReader<R> {
    inner: R,
    limits: Limits,
    /// Bytes passed on so far.
    total: u64,
    /// 1-based number of the current line.
    line: u64,
    /// Bytes of the current line so far.
    line_len: usize,
}

impl<R> LimitedReader<R> {
    /// Wraps `inner`.
    pub fn new(inner: R, limits: Limits) -> Self {
        Self {
            inner,
            limits,
            total: 0,
            line: 1,
            line_len: 0,
        }
    }

    fn exceeded(e: DataError) -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::InvalidData, e)
    }

    /// Adds `n` bytes to the total: `Ok(n)`, or the byte cap's error.
    fn count(&mut self, n: usize) -> std::io::Result<usize> {
        self.total = self.total.saturating_add(n as u64);
        if self.total > self.limits.max_bytes {
            return Err(Self::exceeded(DataError::TooLarge {
                max_bytes: self.limits.max_bytes,
            }));
        }
        Ok(n)
    }
}

impl<R: std::io::Read> std::io::Read for LimitedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let chunk = &buf[..n];
        if self.line_len.saturating_add(n) <= self.limits.max_line {
            // No line can pass the cap within this chunk: count the lines and keep the last.
            match chunk.iter().rposition(|&b| b == b'\n') {
                Some(last) => {
                    self.line += chunk.iter().filter(|&&b| b == b'\n').count() as u64;
                    self.line_len = n - last - 1;
                }
                None => self.line_len += n,
            }
            return self.count(n);
        }
        let mut lines = chunk.split(|&b| b == b'\n');
        // The first piece continues the current line; each later one starts a new line.
        let mut piece = lines.next().unwrap_or_default();
        loop {
            self.line_len = self.line_len.saturating_add(piece.len());
            if self.line_len > self.limits.max_line {
                return Err(Self::exceeded(DataError::LineTooLong {
                    line: self.line,
                    max_line: self.limits.max_line,
                }));
            }
            let Some(next) = lines.next() else { break };
            self.line += 1;
            self.line_len = 0;
            piece = next;
        }
        self.count(n)
    }
}
