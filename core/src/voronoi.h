// Blender's Voronoi Texture: one jittered point per unit cell of a 1D to 4D lattice, and per shading point
// the distance to the nearest (F1), second nearest (F2) or a smooth blend of the nearest points (Smooth F1),
// the distance to the nearest cell edge, or half the distance between the nearest point and its nearest
// neighbour (N-Sphere Radius); with Blender 4's fractal octaves. As with the Noise Texture, the pattern
// must be Blender's own: the cells' jitter and colours come from Blender's hashes, which changed in 5.0
// (docs/DESIGN.md, "Shader graphs"). Written from the definitions; blender_tests/test_nodes_in_blender.py
// compares it with Blender's evaluation of the node.
#pragma once

#include <cstdint>

#include "math.h"

namespace adrrs {

enum class VoronoiFeature : uint8_t { F1, F2, SmoothF1, DistanceToEdge, NSphereRadius };
enum class VoronoiMetric : uint8_t { Euclidean, Manhattan, Chebychev, Minkowski };
// Whose Voronoi to draw. Blender 3: one octave; the searches start from a distance of 8, so that no
// point farther than that is ever nearest. Blender 4 adds the fractal octaves (Detail, Roughness,
// Lacunarity, Normalize). Both hash a cell's float coordinates with lookup3; Blender 5 hashes its integer
// coordinates with PCG instead (2D to 4D; 1D kept lookup3): a different pattern.
enum class VoronoiGeneration : uint8_t { Blender3, Blender4, Blender5 };

struct VoronoiParams {
    int dimensions = 3;  // 1: w only, 2: x y, 3: x y z, 4: x y z w
    VoronoiFeature feature = VoronoiFeature::F1;
    VoronoiMetric metric = VoronoiMetric::Euclidean;
    VoronoiGeneration generation = VoronoiGeneration::Blender5;
    bool normalize = false;  // the fractal sum divided by its largest possible value (Blender 4+)
    float scale = 5.f;
    float detail = 0.f, roughness = 0.5f, lacunarity = 2.f;  // the octaves (Blender 4+)
    float smoothness = 1.f, exponent = 0.5f, randomness = 1.f;
};

struct VoronoiResult {
    float distance = 0.f;  // F1, F2, Smooth F1 and Distance to Edge
    float radius = 0.f;  // N-Sphere Radius
    Color color{0.f};
    float position[4] = {0.f, 0.f, 0.f, 0.f};  // the point's x y z w in the input's units (before Scale)
};

// The texture at p = (x, y, z, w), the node's Vector and W inputs (Scale is applied here: the Position
// output is divided by it again).
VoronoiResult voronoi_texture(const float p[4], const VoronoiParams& params);

}  // namespace adrrs
