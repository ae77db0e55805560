//! Error messages without allocation: a fixed buffer filled through `core::fmt`, kept per
//! handle and per thread, and copied into the caller's buffer by `meniscus_last_error`.

use core::cell::Cell;
use core::fmt;

/// Longest kept message in bytes (longer messages are cut at a character boundary).
pub(crate) const MESSAGE_CAPACITY: usize = 256;

/// A message in a fixed buffer.
#[derive(Clone, Copy)]
pub(crate) struct Message {
    len: usize,
    bytes: [u8; MESSAGE_CAPACITY],
}

impl fmt::Debug for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Message {
    /// No message.
    pub(crate) const EMPTY: Message = Message {
        len: 0,
        bytes: [0; MESSAGE_CAPACITY],
    };

    /// Formats `args`, cutting what does not fit.
    pub fn format(args: fmt::Arguments<'_>) -> Self {
        let mut m = Message::EMPTY;
        // Writing into a Message never fails: it truncates instead.
        let _ = fmt::write(&mut m, args);
        m
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        // Only whole characters are ever written.
        core::str::from_utf8(&self.bytes[..self.len]).unwrap_or("")
    }

    /// Copies the text and a NUL into `out` (cut if it does not fit). Returns whether the
    /// whole text fitted.
    pub fn copy_to(&self, out: &mut [u8]) -> bool {
        let Some(room) = out.len().checked_sub(1) else {
            return self.len == 0;
        };
        let mut n = self.len.min(room);
        while !self.as_str().is_char_boundary(n) {
            n -= 1;
        }
        out[..n].copy_from_slice(&self.bytes[..n]);
        out[n] = 0;
        n == self.len
    }

    /// The length of the text in bytes (without a NUL).
    pub fn len(&self) -> usize {
        self.len
    }
}

impl fmt::Write for Message {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = MESSAGE_CAPACITY - self.len;
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

std::thread_local! {
    /// The last failure on this thread (of any call, with or without a handle).
    static THREAD_LAST: Cell<Message> = const { Cell::new(Message::EMPTY) };
}

/// Records `m` as this thread's last failure.
pub(crate) fn set_thread_last(m: Message) {
    THREAD_LAST.with(|c| c.set(m));
}

/// This thread's last failure.
pub(crate) fn thread_last() -> Message {
    THREAD_LAST.with(|c| c.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncates_at_char_boundaries_and_terminates() {
        let long = "é".repeat(200);
        let m = Message::format(format_args!("{long}"));
        assert_eq!(m.len(), 256);
        let mut out = [0xffu8; 6];
        assert!(!m.copy_to(&mut out));
        assert_eq!(&out, b"\xc3\xa9\xc3\xa9\0\xff");
        let short = Message::format(format_args!("ab{}", 1));
        let mut out = [0u8; 4];
        assert!(short.copy_to(&mut out));
        assert_eq!(&out, b"ab1\0");
        assert!(!short.copy_to(&mut []));
        assert!(Message::EMPTY.copy_to(&mut []));
    }
}
