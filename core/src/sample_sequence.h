// The numbers one camera sample draws: independent (PCG32) or from a scrambled Sobol sequence.
//
// The Sobol pattern gives every pixel its own randomisation of one sequence, so a pixel's first 2^m
// samples cover each 2-D pair of dimensions evenly (a (0, m, 2)-net) while staying uniform one by one:
// the estimator keeps its expected value, and smooth parts of the integrand (the first bounce's light
// and direction) converge faster than 1/N in variance. Construction after Burley 2020 ("Practical
// hash-based Owen scrambling", JCGT 9(4)): every pair of dimensions takes the first two Sobol
// dimensions at a shuffled sample index, and both coordinates get a hash-based nested uniform (Owen)
// scramble; pairs are decorrelated by their own shuffle, so there is no limit on the dimension count.
// Details and measurements: docs/DESIGN.md, "Sample patterns".
#pragma once

#include <algorithm>
#include <cstdint>

#include "rng.h"

namespace adrrs {

enum class SamplePattern : uint8_t {
    Independent,  // every number from the sample's PCG32 stream
    Sobol,  // Owen-scrambled Sobol pairs (above); copies beyond a split's first stay independent
};

namespace sobol {

inline uint32_t reverse_bits(uint32_t x) {
    x = __builtin_bswap32(x);
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    return ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
}

// A random permutation of 32-bit words in which the image of a word's low k bits depends only on
// those bits (Laine and Karras 2011; the multipliers are Burley's). Applied between two bit reversals
// it scrambles each binary digit depending only on the digits above it: a nested uniform scramble.
inline uint32_t laine_karras(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

inline uint32_t owen_scramble(uint32_t x, uint32_t seed) { return reverse_bits(laine_karras(reverse_bits(x), seed)); }

// 32-bit integer hash with full avalanche (Wellons' "lowbias32" constants).
inline uint32_t hash32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

// Sobol's second dimension (primitive polynomial x + 1, all initial direction numbers 1: its generator
// matrix is Pascal's triangle mod 2), bit-reversed (what the Owen scramble starts with; reversal is linear
// over xor, so the tables hold reversed columns), one table per byte of the index.
struct SecondDimensionReversed {
    uint32_t byte_columns[4][256];
    SecondDimensionReversed() {
        uint32_t direction[32];
        uint32_t m = 1;  // m_k = 2 m_{k-1} xor m_{k-1}: 1, 3, 5, 15, 17, 51, ...
        for (int k = 0; k < 32; ++k) {
            direction[k] = m << (31 - k);
            m = (m << 1) ^ m;
        }
        for (int b = 0; b < 4; ++b)
            for (uint32_t x = 0; x < 256; ++x) {
                uint32_t r = 0;
                for (int j = 0; j < 8; ++j)
                    if ((x >> j) & 1u) r ^= direction[8 * b + j];
                byte_columns[b][x] = reverse_bits(r);
            }
    }
    uint32_t operator()(uint32_t i) const {
        return byte_columns[0][i & 255u] ^ byte_columns[1][(i >> 8) & 255u] ^ byte_columns[2][(i >> 16) & 255u] ^
               byte_columns[3][i >> 24];
    }
};

inline uint32_t second_dimension_reversed(uint32_t i) {
    static const SecondDimensionReversed table;
    return table(i);
}

inline float to_unit(uint32_t x) { return float(x >> 8) * (1.f / 16777216.f); }

// Pair `pair` of sample `index` in the sequence randomised by `seed` (one seed per pixel). The index is
// given bit-reversed, as the shuffle wants it.
inline void pair_point(uint32_t reversed_index, uint32_t seed, uint32_t pair, float& a, float& b) {
    const uint32_t pair_seed = hash32(seed + pair * 0x9e3779b9u);
    const uint32_t shuffled = reverse_bits(laine_karras(reversed_index, pair_seed));
    // The first dimension is the bit-reversed index, so its scramble needs no reversal of its own.
    a = to_unit(reverse_bits(laine_karras(shuffled, pair_seed * 0x2c1b3c6du + 1u)));
    // The Owen scramble of the second dimension, which the reversed table lets start without a reversal.
    b = to_unit(reverse_bits(laine_karras(second_dimension_reversed(shuffled), pair_seed * 0x297a2d39u + 0x68e31da4u)));
}

}  // namespace sobol

// The 2-D decisions a camera sample draws from the sequence: the camera's, then those of the first
// kSequenceVertices surfaces along the path. Every surface takes a block of its own (its depth's, or
// the next unused one after a transparent pass at the same depth), so the same decision at the same
// depth reads the same dimensions in every sample and no dimension is read twice along a path.
// One-dimensional choices (which light, which lobe, roulette, transparency) and deeper vertices draw
// independent numbers: a pair costs about three independent pairs, and measured (docs/DESIGN.md,
// "Sample patterns") the rest bought ~7% less error for 13-15% more time on the Cornell box.
enum class CameraPair : uint32_t { Pixel = 0, Lens = 1 };
enum class VertexPair : uint32_t { LightPoint = 0, BsdfDirection = 1 };
constexpr uint32_t kCameraPairs = 2, kVertexPairs = 2, kSequenceVertices = 2;

class Sampler {
public:
    Sampler(SamplePattern pattern, uint64_t render_seed, uint64_t pixel, uint64_t sample)
        : rng_(Rng::for_sample(render_seed, pixel, sample)), sequence_(pattern == SamplePattern::Sobol) {
        if (!sequence_) return;
        reversed_index_ = sobol::reverse_bits(uint32_t(sample));
        // Indices past 2^32 (huge sample offsets) get a sequence of their own rather than repeating.
        seed_ = uint32_t(mix64(render_seed ^ mix64(pixel + 0x632be59bd9b4e019ull) ^ mix64(sample >> 32)));
    }

    // An independent number, whatever the pattern.
    float uniform() { return rng_.uniform(); }
    Rng& rng() { return rng_; }

    void camera(CameraPair p, float& a, float& b) { pair(uint32_t(p), a, b); }

    // The surface a path of `depth` scatterings just reached starts a block.
    void begin_vertex(uint32_t depth) {
        block_ = std::max(next_block_, kCameraPairs + depth * kVertexPairs);
        next_block_ = block_ + kVertexPairs;
    }
    void vertex(VertexPair p, float& a, float& b) { pair(block_ + uint32_t(p), a, b); }

    // Split copies: every copy after a vertex's first draws independent numbers from a stream of its own,
    // keyed by one number the vertex draws (split_key) and the copy's index, so its numbers do not depend
    // on the order the copies are traced in (depth first, or side by side in PathTracer::trace_batch).
    // The first copy goes on with this sampler and the sequence.
    uint64_t split_key() { return (uint64_t(rng_.next_u32()) << 32) | rng_.next_u32(); }
    Sampler later_copy(uint64_t key, uint32_t copy) const {
        Sampler s = *this;
        s.sequence_ = false;
        const uint64_t k = mix64(key + copy);
        s.rng_ = Rng(k, mix64(k));
        return s;
    }

private:
    static constexpr uint32_t kSequencePairs = kCameraPairs + kSequenceVertices * kVertexPairs;
    void pair(uint32_t index, float& a, float& b) {
        if (sequence_ && index < kSequencePairs) return sobol::pair_point(reversed_index_, seed_, index, a, b);
        a = rng_.uniform();
        b = rng_.uniform();
    }

    Rng rng_;
    bool sequence_;
    uint32_t reversed_index_ = 0, seed_ = 0;
    uint32_t block_ = kCameraPairs, next_block_ = kCameraPairs;
};

}  // namespace adrrs
