//! Structured values drawn from the fuzzer's bytes. Exhausted input reads as zeros,
//! so every byte string decodes to some value and short inputs stay meaningful.

/// A cursor over fuzzer bytes.
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Reads from `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    /// Next byte (0 when exhausted).
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// Next little-endian u32.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// A coin flip.
    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }

    /// A value in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u32) -> u32 {
        self.u32() % n.max(1)
    }

    /// A float spread evenly over `[lo, hi]`.
    pub fn in_range(&mut self, lo: f32, hi: f32) -> f32 {
        let t = self.u32() as f64 / u32::MAX as f64;
        (lo as f64 + t * (hi as f64 - lo as f64)) as f32
    }

    /// Any finite f32, weighted towards the awkward ones: zero, signed zeros,
    /// subnormals, the extremes, and raw bit patterns.
    pub fn finite_f32(&mut self) -> f32 {
        let v = match self.u8() % 8 {
            0 => 0.0,
            1 => -0.0,
            2 => f32::MIN_POSITIVE * self.in_range(-1.0, 1.0),
            3 => f32::MAX * self.in_range(-1.0, 1.0),
            4 => self.in_range(-1.0, 1.0),
            5 => self.in_range(-1e6, 1e6),
            _ => f32::from_bits(self.u32()),
        };
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }

    /// Any f32 at all, NaN and infinities included.
    pub fn any_f32(&mut self) -> f32 {
        match self.u8() % 4 {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            _ => self.finite_f32(),
        }
    }
}
