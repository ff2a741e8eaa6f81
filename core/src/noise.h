// Blender's Noise Texture: gradient (Perlin) noise in 1 to 4 dimensions on a Jenkins lookup3 hash of the
// lattice point, summed over octaves in Blender's five fractal modes, with its distortion and its colour
// output. The values must be Blender's, not merely noise-like: an artist's procedural material is tuned to
// exactly those patterns. Written from the definitions (Perlin's improved noise with Blender's gradient
// sets and range scales; Bob Jenkins' public-domain lookup3 hash); blender_tests/test_nodes_in_blender.py
// compares it with Blender's own evaluation of the node.
#pragma once

#include <cstdint>

#include "math.h"

namespace adrrs {

enum class NoiseType : uint8_t { FBM, Multifractal, RidgedMultifractal, HybridMultifractal, HeteroTerrain };

struct NoiseParams {
    int dimensions = 3;  // 1: w only, 2: x y, 3: x y z, 4: x y z w
    NoiseType type = NoiseType::FBM;
    bool normalize = true;  // fBM only: the sum mapped to [0, 1] (Blender 3.x always does)
    float detail = 2.f, roughness = 0.5f, lacunarity = 2.f, offset = 0.f, gain = 1.f, distortion = 0.f;
};

// Lookup3's final mix of 1 to 4 32-bit keys (Blender's hash_uint .. hash_uint4).
uint32_t lattice_hash(const uint32_t* keys, int n);

// Perlin noise scaled to about [-1, 1] at p (dims coordinates), Blender's snoise.
float signed_noise(const float* p, int dims);

// The texture at p = (x, y, z, w) already multiplied by the Scale input: the Fac output, and the Color
// output when color is not null.
float noise_texture(const float p[4], const NoiseParams& params, Color* color);

}  // namespace adrrs
