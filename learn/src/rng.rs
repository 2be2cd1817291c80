//! Seeded random generation: one generator type for everything, so a seed fixes a run bit for bit.

/// The generator used throughout (PCG-64: small serialisable state, fast, statistically sound).
pub type SeededRng = rand_pcg::Pcg64;

/// A generator fixed by `seed`, split from the seed by SplitMix so nearby seeds give unrelated streams.
pub fn seeded(seed: u64) -> SeededRng {
    use rand::SeedableRng;
    SeededRng::seed_from_u64(seed)
}

/// An independent stream for the sub-component `stream` of a run seeded with `seed`
/// (for example the evaluation environment or the exploration noise).
pub fn substream(seed: u64, stream: u64) -> SeededRng {
    seeded(seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17))
}
