// Random numbers. Every camera sample owns a generator seeded from (render seed, pixel, sample index), so
// the image does not depend on which thread drew which pixel: this is what makes renders bit-identical
// for any thread count.
#pragma once

#include <cstdint>

namespace adrrs {

// SplitMix64 finaliser: a bijective 64-bit mix, used to turn structured keys into well-spread seeds.
inline uint64_t mix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// PCG32 (O'Neill 2014): 64-bit LCG state, 32-bit permuted output; the increment selects the stream.
class Rng {
public:
    Rng(uint64_t seed, uint64_t stream) {
        inc_ = (stream << 1u) | 1u;
        state_ = 0;
        next_u32();
        state_ += seed;
        next_u32();
    }

    static Rng for_sample(uint64_t render_seed, uint64_t pixel, uint64_t sample) {
        const uint64_t a = mix64(render_seed ^ mix64(pixel * 0x9e3779b97f4a7c15ull + sample));
        const uint64_t b = mix64(a + pixel);
        return Rng(a, b);
    }

    uint32_t next_u32() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        const uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }

    // Uniform in [0, 1): 24 random mantissa bits, so 1.0 is never returned.
    float uniform() { return float(next_u32() >> 8) * (1.f / 16777216.f); }

private:
    uint64_t state_ = 0, inc_ = 1;
};

}  // namespace adrrs
