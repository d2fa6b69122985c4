//! SplitMix64 (Steele, Lea and Flood 2014): a tiny, fast, well-mixed generator for the bake's
//! per-texel streams and the tests' inputs, so that neither needs a crate or depends on one's
//! version for its bytes.

pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Stream `stream` of `seed`: streams of one seed start far apart in the sequence.
    pub fn stream(seed: u64, stream: u64) -> SplitMix64 {
        let mut r = SplitMix64(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        r.next_u64();
        r
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 24 bits.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in 0..n (n > 0; the modulo bias is below 2⁻³² for the small n the tests use).
    pub fn below(&mut self, n: u32) -> u32 {
        (self.next_u64() % n as u64) as u32
    }

    pub fn byte(&mut self) -> u8 {
        self.next_u64() as u8
    }
}
