//! What the fuzz targets share: the memory bound every target runs under and a reader of
//! typed values from the fuzzer's bytes.

/// The bound (bytes) `meniscus::memory` holds every size read from the input to: a target
/// that allocates past it (beyond libFuzzer's `-malloc_limit_mb`) is a finding.
pub const MEMORY_LIMIT: u64 = 256 << 20;

/// Sets [`MEMORY_LIMIT`] for the library's memory checks (once per process).
pub fn bound_memory() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // SAFETY: called once, before any thread of the target reads the environment.
        unsafe { std::env::set_var(meniscus::memory::LIMIT_VAR, MEMORY_LIMIT.to_string()) };
    });
}

/// Typed values from the fuzzer's bytes (zeros once they run out).
pub struct Bytes<'a>(pub &'a [u8]);

impl Bytes<'_> {
    /// The next byte.
    pub fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    /// The next eight bytes as an `f64` (any bit pattern: NaN, infinities, subnormals).
    pub fn f64(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        f64::from_le_bytes(b)
    }

    /// A "nice" number half the time (small multiples of 1/16), raw bits otherwise, so
    /// that valid settings are reached as well as hostile ones.
    pub fn num(&mut self) -> f64 {
        let k = self.u8();
        if k & 1 == 0 {
            f64::from(self.u8() as i8) / 16.0
        } else {
            self.f64()
        }
    }

    /// Whether any bytes are left.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}
