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

// Blender's hash_float_to_float .. hash_float4_to_float: lookup3 of 1 to 4 floats' bits, in [0, 1].
float hash_floats(const float* keys, int n);
// Blender's hash_float_to_float3 .. hash_float4_to_float3 of f's first `dims` floats: the hash of f, then
// of f with the seed 1 and 2 appended (1D to 3D) or, in 4D, of its lanes permuted (z x w y, w z y x).
Color hash_floats_to_colour(const float* f, int dims);

// A float as an int32 the way x86's conversion truncates it, out of range (and NaN) INT32_MIN, without
// C++'s undefined behaviour there (Blender's lattice cells and brick numbers convert so).
inline int32_t truncate_to_int(float f) { return f >= -2147483648.f && f < 2147483648.f ? int32_t(f) : INT32_MIN; }

// Blender's White Noise Texture: lookup3 of the bits of p's first `dims` coordinates (1: w alone; 4: x y z
// w), as a value in [0, 1] and, when colour is not null, three of them (the same hash seeded 1 and 2).
float white_noise(const float p[4], int dims, Color* colour);

// Blender's Brick Texture at p (already scaled): rows of bricks, each row's shifted and squashed by the
// node's Offset and Squash every n rows; tint: the brick's hashed shade (plus bias, in [0, 1]) blending
// its two colours, mortar: 1 in the mortar, 0 in the brick, smoothed over mortar_smooth.
struct BrickLayout {
    float mortar_size = 0.02f, mortar_smooth = 0.f, bias = 0.f, brick_width = 0.5f, row_height = 0.25f;
    float offset = 0.5f, squash = 1.f;
    int offset_frequency = 2, squash_frequency = 2;
    // Blender 4+ clamps the mortar's smoothstep to [0, 1]; Blender 3's Cycles does not, so a Mortar
    // Smooth below 1 makes the mortar's middle overshoot (to -12.5 at 0.4).
    bool clamp_smooth = true;
};
void brick_texture(Vec3 p, const BrickLayout& layout, float& tint, float& mortar);

// Blender's Magic Texture at p (unscaled): sines and cosines of the coordinates' sums, folded into each
// other `depth` times (0 to 10) and scaled by the distortion; the Fac output is the colour's average.
Color magic_texture(Vec3 p, float scale, int depth, float distortion);

}  // namespace adrrs
