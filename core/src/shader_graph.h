// Texture and colour nodes between images and a BSDF input (Blender's Mix, Math, Color Ramp, Hue/Saturation,
// Checker, Mapping, ...), as one small program per input: nodes in evaluation order, each writing one
// value that later nodes read by index. Values are RGB triples; a float is kept in all three channels
// and a vector in x, y, z, so the add-on turns Blender's implicit socket conversions into explicit
// nodes (Luminance for colour -> float, Average for vector -> float) and every node reads what it expects.
// The formulas are Blender's (Cycles' SVM nodes), written from their definitions; the add-on bakes a
// Color Ramp into a 256-entry table with Blender's own evaluator, as Cycles does.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "math.h"
#include "mesh_attribute.h"
#include "noise.h"
#include "voronoi.h"

namespace adrrs {

class Texture;

// What Blender's Object Info node reads of the object a point is on (per instance).
struct ObjectInfo {
    float random = 0.f;  // Cycles' random number: the instance's random id / 2^32, in [0, 1]
    Color color{1.f};  // the object's Color property
    float alpha = 1.f;  // its alpha
    float pass_index = 0.f;  // its Pass Index
    Vec3 location;  // its origin in world space
};

// Where a graph is evaluated: the texture coordinates and the point in object space and in the
// mesh's texture space (Blender's Generated: its bounding box mapped to [0, 1]^3), and its object's info.
struct ShadingPoint {
    float u = 0.f, v = 0.f;
    Vec3 object, generated;
    // The shading normal in object space, on the side the ray came from (Cycles' N there): what Box
    // projection weighs its three images by. Only where a graph reads positions.
    Vec3 object_normal;
    const ObjectInfo* object_info = nullptr;  // null: a neutral object (random 0, white, index 0, at the origin)
    SurfaceAttributes attributes;  // the mesh's named attributes there (none: they read as missing)
};

enum class GraphOp : uint8_t {
    Constant,  // value
    Coordinates,  // mode: GraphCoordinates
    Image,  // texture at in[0]'s (x, y) (a texture-coordinate node's output); mode: ImageProjection
    Mapping,  // in[0] vector; in[1] location, in[2] rotation (XYZ Euler, radians), in[3] scale; mode: GraphMapping
    Mix,  // in[0] factor, in[1] A, in[2] B; mode: GraphBlend; clamp_factor, clamp (result to [0, 1])
    Math,  // in[0..2]; mode: GraphMath; clamp
    Invert,  // in[0] factor, in[1] colour
    Gamma,  // in[0] colour, in[1] gamma
    BrightContrast,  // in[0] colour, in[1] bright, in[2] contrast
    HueSaturation,  // in[0] hue, in[1] saturation, in[2] value, in[3] factor, in[4] colour
    MapRange,  // in[0] value, in[1] from min, in[2] from max, in[3] to min, in[4] to max, in[5] steps; mode: GraphRange
    Separate,  // in[0] colour; mode: channel 0..2 of RGB, 3..5 of HSV
    Combine,  // in[0..2]: the channels; mode: 0 RGB, 1 HSV
    Luminance,  // in[0] colour -> float (Rec. 709 weights, Blender's implicit conversion and RGB to BW)
    Average,  // in[0] vector -> float (x + y + z) / 3 (Blender's implicit vector -> float conversion)
    Ramp,  // in[0] factor -> table (256 RGB entries over [0, 1]); mode 1: constant steps, 0: linear
    Checker,  // in[0] vector, in[1] colour 1, in[2] colour 2, in[3] scale; mode 0: the colour, 1: the factor
    // in[0] vector, in[1] w, in[2] scale, in[3] detail, in[4] roughness, in[5] lacunarity, in[6] offset,
    // in[7] gain, in[8] distortion; mode: NoiseType; dimensions, normalize; output 0: the factor, 1: the colour
    Noise,
    VectorMath,  // in[0..2] vectors A, B, C, in[3] scale; mode: GraphVectorMath; output 0: the vector, 1: the value
    // in[0] factor, in[1] colour (mode 0: RGB Curves, a table per channel) or value (mode 1: Float Curve,
    // the red column); the table spans [domain[0], domain[1]], extrapolated linearly beyond it if
    // `extrapolate`; the result mixed with the input by the factor
    Curves,
    // in[0] vector, in[1] w, in[2] scale, in[3] detail, in[4] roughness, in[5] lacunarity, in[6] smoothness,
    // in[7] exponent, in[8] randomness; mode: VoronoiFeature; metric, generation, dimensions, normalize;
    // output: GraphVoronoiOutput
    Voronoi,
    WhiteNoise,  // in[0] vector, in[1] w; dimensions; output 0: the value, 1: the colour
    // in[0] vector, in[1] colour 1, in[2] colour 2, in[3] mortar colour, in[4] scale, in[5] mortar size,
    // in[6] mortar smooth, in[7] bias, in[8] brick width, in[9] row height; brick: the rows' offset and
    // squash; output 0: the colour, 1: the factor (the mortar)
    Brick,
    Magic,  // in[0] vector, in[1] scale, in[2] distortion; mode: the depth (0 to 10); output 0: colour, 1: factor
    ObjectInfo,  // mode: GraphObjectInfo (the hit object's location, colour, alpha, pass index or random)
    Blackbody,  // in[0] temperature (kelvin) -> colour (blackbody.h, negative channels clamped to 0)
    Attribute,  // the mesh's attribute `name` (mesh_attribute.h); output: AttributeOutput
};

enum class GraphObjectInfo : uint8_t { Location, Color, Alpha, Index, Random };
enum class GraphVoronoiOutput : uint8_t { Distance, Color, Position, W, Radius };
enum class GraphCoordinates : uint8_t { UV, Generated, Object };
// How an Image Texture node maps its vector to the image (Blender's Projection): Flat reads (x, y); Box
// blends three flat images across the object-space normal, `blend` wide; Sphere and Tube wrap the vector,
// taken over [0, 1]^3 about its centre, around the origin.
enum class ImageProjection : uint8_t { Flat, Box, Sphere, Tube };
enum class GraphMapping : uint8_t { Point, Texture, Vector, Normal };
enum class GraphBlend : uint8_t {
    Mix,
    Add,
    Multiply,
    Subtract,
    Screen,
    Divide,
    Difference,
    Darken,
    Lighten,
    Overlay,
    Exclusion,
    Dodge,
    Burn,
    Hue,
    Saturation,
    Value,
    Color,
    SoftLight,
    LinearLight,
};
enum class GraphMath : uint8_t {
    Add,
    Subtract,
    Multiply,
    Divide,
    MultiplyAdd,
    Power,
    Logarithm,
    SquareRoot,
    Absolute,
    Minimum,
    Maximum,
    LessThan,
    GreaterThan,
    Sign,
    Round,
    Floor,
    Ceil,
    Fraction,
    Modulo,
    Sine,
    Cosine,
    Snap,
    InverseSqrt,
    Radians,
    Degrees,
    FlooredModulo,
    Trunc,
    Wrap,
    PingPong,
    Tangent,
    Sinh,
    Cosh,
    Tanh,
    Arcsine,
    Arccosine,
    Arctangent,
    Arctan2,
    Exponent,
    Compare,
    SmoothMin,
    SmoothMax,
};
enum class GraphRange : uint8_t { Linear, Stepped, SmoothStep, SmootherStep };
enum class GraphVectorMath : uint8_t {
    Add,
    Subtract,
    Multiply,
    Divide,
    MultiplyAdd,
    CrossProduct,
    Project,
    Reflect,
    Refract,
    Faceforward,
    DotProduct,
    Distance,
    Length,
    Scale,
    Normalize,
    Absolute,
    Power,
    Sign,
    Minimum,
    Maximum,
    Floor,
    Ceil,
    Fraction,
    Modulo,
    Wrap,
    Snap,
    Sine,
    Cosine,
    Tangent,
};

struct GraphNode {
    GraphOp op = GraphOp::Constant;
    uint8_t mode = 0;
    bool clamp = false, clamp_factor = false;
    std::array<int32_t, 10> in{-1, -1, -1, -1, -1, -1, -1, -1, -1, -1};  // earlier nodes' indices; -1: unused
    uint8_t output = 0;  // which of the node's outputs (Noise, VectorMath, Voronoi)
    uint8_t dimensions = 3;  // Noise, Voronoi: 1 to 4
    bool normalize = true;  // Noise (fBM), Voronoi
    VoronoiMetric metric = VoronoiMetric::Euclidean;  // Voronoi
    VoronoiGeneration generation = VoronoiGeneration::Blender5;  // Voronoi, Brick (whose Blender's rules)
    BrickLayout brick;  // Brick: offset, squash and their frequencies (its other fields come from in[])
    int32_t texture = -1;  // Image
    float blend = 0.f;  // Image with Box projection: Blender's Blend, in [0, 1]
    Color value{0.f};  // Constant
    std::vector<float> table;  // Ramp: 256 x RGB over [0, 1]; Curves: 256 x RGB over the domain
    std::array<float, 2> domain{0.f, 1.f};  // Curves
    bool extrapolate = false;  // Curves
    std::string name;  // Attribute
};

class ShaderGraph {
public:
    static constexpr size_t kMaxNodes = 128;
    static constexpr int kTableSize = 256;
    // Throws std::invalid_argument naming the node and the problem (inputs after the node, a texture the
    // scene does not have, a table of the wrong size, more than kMaxNodes nodes).
    explicit ShaderGraph(std::vector<GraphNode> nodes, size_t num_textures);

    // The last node's value at p.
    Color eval(const ShadingPoint& p, const std::vector<Texture>& textures) const;
    // Coordinates other than UV are read: the tracer computes the object-space point for these only.
    bool needs_positions() const { return needs_positions_; }
    // A Box-projected image weighs its images by the object-space normal: computed for these only.
    bool needs_object_normal() const { return needs_object_normal_; }
    // Reads no coordinates, image or object: the same value everywhere (what a lamp's nodes may be).
    bool constant() const { return constant_; }
    size_t size() const { return nodes_.size(); }

private:
    std::vector<GraphNode> nodes_;
    bool needs_positions_ = false;
    bool needs_object_normal_ = false;
    bool constant_ = true;
};

// Single-node formulas, exposed for the tests (each as Blender defines it).
Color rgb_to_hsv(Color rgb);
Color hsv_to_rgb(Color hsv);
float graph_math(GraphMath op, float a, float b, float c);
Color graph_blend(GraphBlend blend, float t, Color a, Color b);
// Blender's Vector Math: the vector result, and the float one for Dot Product, Distance and Length.
Vec3 graph_vector_math(GraphVectorMath op, Vec3 a, Vec3 b, Vec3 c, float scale, float* value);

}  // namespace adrrs
