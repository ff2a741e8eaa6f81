// Shared by the binding files (python/*.cpp): numpy arrays in (checked, with errors naming the argument),
// numpy arrays out, enums as strings, and the dict/array formats of closures, textures and counts.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <limits>
#include <optional>
#include <sstream>

#include "../bsdf.h"
#include "../camera.h"
#include "../render_session.h"
#include "../render_settings.h"
#include "../scene.h"

namespace adrrs::python {

namespace nb = nanobind;

// ---- Array intake -----------------------------------------------------------------------------------

using AnyArray = nb::ndarray<nb::ro, nb::device::cpu>;

inline std::string dtype_name(nb::dlpack::dtype dt) {
    const char* kind = "unknown";
    switch (nb::dlpack::dtype_code(dt.code)) {
        case nb::dlpack::dtype_code::Int:
            kind = "int";
            break;
        case nb::dlpack::dtype_code::UInt:
            kind = "uint";
            break;
        case nb::dlpack::dtype_code::Float:
            kind = "float";
            break;
        case nb::dlpack::dtype_code::Bool:
            return "bool";
        case nb::dlpack::dtype_code::Complex:
            kind = "complex";
            break;
        default:
            break;
    }
    return kind + std::to_string(int(dt.bits));
}

inline std::string shape_text(const AnyArray& a) {
    std::ostringstream s;
    s << "(";
    for (size_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
    s << (a.ndim() == 1 ? ",)" : ")");
    return s.str();
}

inline AnyArray as_array(nb::handle h, const char* name) {
    AnyArray a;
    if (!nb::try_cast(h, a, false))
        throw nb::type_error(
            (std::string(name) + ": expected a numpy array, got " + nb::type_name(h.type()).c_str()).c_str());
    return a;
}

// Reads an array whose dtype is T and whose shape matches `pattern` (-1: any length), honouring strides.
// Returns the values in C order.
template <typename T>
std::vector<T> read_array(nb::handle h, const char* name, std::initializer_list<int64_t> pattern,
                          const char* expected) {
    const AnyArray a = as_array(h, name);
    bool shape_ok = a.ndim() == pattern.size();
    size_t k = 0;
    for (int64_t want : pattern) {
        if (shape_ok && want >= 0 && int64_t(a.shape(k)) != want) shape_ok = false;
        ++k;
    }
    const bool dtype_ok = a.dtype() == nb::dtype<T>();
    if (!shape_ok || !dtype_ok)
        throw nb::value_error((std::string(name) + ": expected " + expected + ", got " + dtype_name(a.dtype()) +
                               " array of shape " + shape_text(a))
                                  .c_str());
    std::vector<T> out(a.size());
    const auto* base = static_cast<const T*>(a.data_handle()) + a.byte_offset() / sizeof(T);
    bool c_order = true;  // the common case (numpy's default layout): one copy
    for (size_t d = a.ndim(), expect = 1; d-- > 0;) {
        if (a.shape(d) != 1 && a.stride(d) != int64_t(expect)) c_order = false;
        expect *= a.shape(d);
    }
    if (c_order) {
        std::copy(base, base + out.size(), out.begin());
        return out;
    }
    std::vector<size_t> idx(a.ndim(), 0);
    for (size_t i = 0; i < out.size(); ++i) {
        int64_t off = 0;
        for (size_t d = 0; d < a.ndim(); ++d) off += int64_t(idx[d]) * a.stride(d);
        out[i] = base[off];
        for (size_t d = a.ndim(); d-- > 0;) {
            if (++idx[d] < a.shape(d)) break;
            idx[d] = 0;
        }
    }
    return out;
}

inline void require_finite(const std::vector<float>& v, size_t per_row, const char* name) {
    for (size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i]))
            throw nb::value_error((std::string(name) + "[" + std::to_string(i / per_row) + "] is not finite (" +
                                   std::to_string(v[i]) + ")")
                                      .c_str());
}

inline std::vector<Vec3> to_vec3(const std::vector<float>& v) {
    std::vector<Vec3> out(v.size() / 3);
    for (size_t i = 0; i < out.size(); ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
    return out;
}

// 4x4 affine matrix, float32 or float64 (Blender matrices arrive as either).
inline Transform read_matrix(nb::handle h, const char* name) {
    const AnyArray a = as_array(h, name);
    std::vector<double> m;
    if (a.dtype() == nb::dtype<double>()) {
        m = read_array<double>(h, name, {4, 4}, "a float32 or float64 array of shape (4, 4)");
    } else {
        const auto f = read_array<float>(h, name, {4, 4}, "a float32 or float64 array of shape (4, 4)");
        m.assign(f.begin(), f.end());
    }
    Transform t;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            const double v = m[4 * r + c];
            if (!std::isfinite(v)) throw nb::value_error((std::string(name) + " is not finite").c_str());
            if (r < 3) t.m[r][c] = float(v);
        }
    if (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0)
        throw nb::value_error((std::string(name) + ": last row must be (0, 0, 0, 1) (affine transform)").c_str());
    return t;
}

// Lamp colours may be negative: a light of negative strength subtracts light, as in Cycles.
inline Color read_signed_color(const std::tuple<float, float, float>& c, const char* name) {
    const Color col(std::get<0>(c), std::get<1>(c), std::get<2>(c));
    if (!col.is_finite()) throw nb::value_error((std::string(name) + " must be finite").c_str());
    return col;
}

inline Color read_color(const std::tuple<float, float, float>& c, const char* name, bool at_most_one) {
    const Color col(std::get<0>(c), std::get<1>(c), std::get<2>(c));
    if (!col.is_finite() || col.r < 0.f || col.g < 0.f || col.b < 0.f)
        throw nb::value_error((std::string(name) + " must be finite and non-negative").c_str());
    if (at_most_one && col.max_component() > 1.f)
        throw nb::value_error((std::string(name) + " must be at most 1 per channel (energy conservation)").c_str());
    return col;
}

template <typename T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T>&& v, std::initializer_list<size_t> shape) {
    auto* heap = new std::vector<T>(std::move(v));
    nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    return nb::ndarray<nb::numpy, T>(heap->data(), shape, owner);
}

// ---- Enum <-> string --------------------------------------------------------------------------------

template <typename E, size_t N>
E parse_enum(const std::string& s, const char* field, const std::pair<const char*, E> (&options)[N]) {
    std::string names;
    for (const auto& o : options) {
        if (s == o.first) return o.second;
        names += std::string(names.empty() ? "" : ", ") + "'" + o.first + "'";
    }
    throw nb::value_error((std::string(field) + ": unknown value '" + s + "' (choose from " + names + ")").c_str());
}
template <typename E, size_t N>
std::string enum_name(E e, const std::pair<const char*, E> (&options)[N]) {
    for (const auto& o : options)
        if (o.second == e) return o.first;
    return "?";
}

// Binds enum member `field` of C as a string property with the given name/value table.
template <typename C, typename E, size_t N>
void def_enum(nb::class_<C>& cls, const char* name, E C::*field, const std::pair<const char*, E> (&options)[N],
              const char* doc = "") {
    cls.def_prop_rw(
        name, [field, &options](const C& c) { return enum_name(c.*field, options); },
        [field, &options, name](C& c, const std::string& v) { c.*field = parse_enum(v, name, options); }, doc);
}

inline const std::pair<const char*, Projection> kProjections[] = {{"perspective", Projection::Perspective},
                                                                  {"orthographic", Projection::Orthographic},
                                                                  {"panoramic", Projection::Panoramic}};
inline const std::pair<const char*, PanoramaType> kPanoramaTypes[] = {
    {"equirectangular", PanoramaType::Equirectangular},
    {"fisheye_equidistant", PanoramaType::FisheyeEquidistant},
    {"fisheye_equisolid", PanoramaType::FisheyeEquisolid},
    {"fisheye_lens_polynomial", PanoramaType::FisheyeLensPolynomial},
    {"mirrorball", PanoramaType::MirrorBall},
    {"equiangular_cubemap_face", PanoramaType::EquiangularCubemapFace},
    {"central_cylindrical", PanoramaType::CentralCylindrical}};
inline const std::pair<const char*, SensorFit> kSensorFits[] = {
    {"auto", SensorFit::Auto}, {"horizontal", SensorFit::Horizontal}, {"vertical", SensorFit::Vertical}};
inline const std::pair<const char*, RouletteMode> kRoulette[] = {{"none", RouletteMode::None},
                                                                 {"classic", RouletteMode::Classic},
                                                                 {"adrrs", RouletteMode::Adrrs},
                                                                 {"ears", RouletteMode::Ears}};
inline const std::pair<const char*, CachePoison> kPoison[] = {{"none", CachePoison::None},
                                                              {"zero", CachePoison::Zero},
                                                              {"scale", CachePoison::Scale},
                                                              {"nan", CachePoison::NaN},
                                                              {"inf", CachePoison::Inf}};
inline const std::pair<const char*, PixelFilter> kFilters[] = {{"box", PixelFilter::Box},
                                                               {"blackman_harris", PixelFilter::BlackmanHarris}};
inline const std::pair<const char*, SamplePattern> kSamplePatterns[] = {{"independent", SamplePattern::Independent},
                                                                        {"sobol", SamplePattern::Sobol}};
inline const std::pair<const char*, MaterialKind> kMaterialKinds[] = {
    {"diffuse", MaterialKind::Surface}, {"surface", MaterialKind::Surface}, {"emission", MaterialKind::Emission}};
inline const std::pair<const char*, NormalMapSpace> kNormalMapSpaces[] = {
    {"tangent", NormalMapSpace::Tangent},
    {"object", NormalMapSpace::Object},
    {"world", NormalMapSpace::World},
    {"blender_object", NormalMapSpace::BlenderObject},
    {"blender_world", NormalMapSpace::BlenderWorld}};
inline const std::pair<const char*, TangentSource> kTangentSources[] = {{"radial_x", TangentSource::RadialX},
                                                                        {"radial_y", TangentSource::RadialY},
                                                                        {"radial_z", TangentSource::RadialZ},
                                                                        {"uv_map", TangentSource::UVMap}};
inline const std::pair<const char*, ClosureType> kClosureTypes[] = {{"diffuse", ClosureType::Diffuse},
                                                                    {"glossy", ClosureType::Glossy},
                                                                    {"glass", ClosureType::Glass},
                                                                    {"principled", ClosureType::Principled},
                                                                    {"principled_v1", ClosureType::PrincipledV1},
                                                                    {"transparent", ClosureType::Transparent},
                                                                    {"sheen", ClosureType::Sheen},
                                                                    {"velvet", ClosureType::Velvet},
                                                                    {"translucent", ClosureType::Translucent}};
inline const std::pair<const char*, Coverage> kCoverages[] = {
    {"none", Coverage::None}, {"alpha", Coverage::Alpha}, {"inverse_alpha", Coverage::InverseAlpha}};

inline const std::pair<const char*, GraphOp> kGraphOps[] = {{"constant", GraphOp::Constant},
                                                            {"coordinates", GraphOp::Coordinates},
                                                            {"image", GraphOp::Image},
                                                            {"mapping", GraphOp::Mapping},
                                                            {"mix", GraphOp::Mix},
                                                            {"math", GraphOp::Math},
                                                            {"invert", GraphOp::Invert},
                                                            {"gamma", GraphOp::Gamma},
                                                            {"bright_contrast", GraphOp::BrightContrast},
                                                            {"hue_saturation", GraphOp::HueSaturation},
                                                            {"map_range", GraphOp::MapRange},
                                                            {"separate", GraphOp::Separate},
                                                            {"combine", GraphOp::Combine},
                                                            {"luminance", GraphOp::Luminance},
                                                            {"average", GraphOp::Average},
                                                            {"ramp", GraphOp::Ramp},
                                                            {"checker", GraphOp::Checker},
                                                            {"noise", GraphOp::Noise},
                                                            {"vector_math", GraphOp::VectorMath},
                                                            {"curves", GraphOp::Curves},
                                                            {"voronoi", GraphOp::Voronoi},
                                                            {"white_noise", GraphOp::WhiteNoise},
                                                            {"brick", GraphOp::Brick},
                                                            {"magic", GraphOp::Magic},
                                                            {"object_info", GraphOp::ObjectInfo},
                                                            {"blackbody", GraphOp::Blackbody},
                                                            {"attribute", GraphOp::Attribute}};
inline const std::pair<const char*, uint8_t> kGraphCoordinates[] = {{"uv", uint8_t(GraphCoordinates::UV)},
                                                                    {"generated", uint8_t(GraphCoordinates::Generated)},
                                                                    {"object", uint8_t(GraphCoordinates::Object)}};
inline const std::pair<const char*, uint8_t> kImageProjections[] = {{"flat", uint8_t(ImageProjection::Flat)},
                                                                    {"box", uint8_t(ImageProjection::Box)},
                                                                    {"sphere", uint8_t(ImageProjection::Sphere)},
                                                                    {"tube", uint8_t(ImageProjection::Tube)}};
inline const std::pair<const char*, uint8_t> kGraphMappings[] = {{"point", uint8_t(GraphMapping::Point)},
                                                                 {"texture", uint8_t(GraphMapping::Texture)},
                                                                 {"vector", uint8_t(GraphMapping::Vector)},
                                                                 {"normal", uint8_t(GraphMapping::Normal)}};
inline const std::pair<const char*, uint8_t> kGraphBlends[] = {{"mix", uint8_t(GraphBlend::Mix)},
                                                               {"add", uint8_t(GraphBlend::Add)},
                                                               {"multiply", uint8_t(GraphBlend::Multiply)},
                                                               {"subtract", uint8_t(GraphBlend::Subtract)},
                                                               {"screen", uint8_t(GraphBlend::Screen)},
                                                               {"divide", uint8_t(GraphBlend::Divide)},
                                                               {"difference", uint8_t(GraphBlend::Difference)},
                                                               {"darken", uint8_t(GraphBlend::Darken)},
                                                               {"lighten", uint8_t(GraphBlend::Lighten)},
                                                               {"overlay", uint8_t(GraphBlend::Overlay)},
                                                               {"exclusion", uint8_t(GraphBlend::Exclusion)},
                                                               {"dodge", uint8_t(GraphBlend::Dodge)},
                                                               {"burn", uint8_t(GraphBlend::Burn)},
                                                               {"hue", uint8_t(GraphBlend::Hue)},
                                                               {"saturation", uint8_t(GraphBlend::Saturation)},
                                                               {"value", uint8_t(GraphBlend::Value)},
                                                               {"color", uint8_t(GraphBlend::Color)},
                                                               {"soft_light", uint8_t(GraphBlend::SoftLight)},
                                                               {"linear_light", uint8_t(GraphBlend::LinearLight)}};
inline const std::pair<const char*, uint8_t> kGraphMaths[] = {{"add", uint8_t(GraphMath::Add)},
                                                              {"subtract", uint8_t(GraphMath::Subtract)},
                                                              {"multiply", uint8_t(GraphMath::Multiply)},
                                                              {"divide", uint8_t(GraphMath::Divide)},
                                                              {"multiply_add", uint8_t(GraphMath::MultiplyAdd)},
                                                              {"power", uint8_t(GraphMath::Power)},
                                                              {"logarithm", uint8_t(GraphMath::Logarithm)},
                                                              {"sqrt", uint8_t(GraphMath::SquareRoot)},
                                                              {"absolute", uint8_t(GraphMath::Absolute)},
                                                              {"minimum", uint8_t(GraphMath::Minimum)},
                                                              {"maximum", uint8_t(GraphMath::Maximum)},
                                                              {"less_than", uint8_t(GraphMath::LessThan)},
                                                              {"greater_than", uint8_t(GraphMath::GreaterThan)},
                                                              {"sign", uint8_t(GraphMath::Sign)},
                                                              {"round", uint8_t(GraphMath::Round)},
                                                              {"floor", uint8_t(GraphMath::Floor)},
                                                              {"ceil", uint8_t(GraphMath::Ceil)},
                                                              {"fraction", uint8_t(GraphMath::Fraction)},
                                                              {"modulo", uint8_t(GraphMath::Modulo)},
                                                              {"sine", uint8_t(GraphMath::Sine)},
                                                              {"cosine", uint8_t(GraphMath::Cosine)},
                                                              {"snap", uint8_t(GraphMath::Snap)},
                                                              {"inverse_sqrt", uint8_t(GraphMath::InverseSqrt)},
                                                              {"radians", uint8_t(GraphMath::Radians)},
                                                              {"degrees", uint8_t(GraphMath::Degrees)},
                                                              {"floored_modulo", uint8_t(GraphMath::FlooredModulo)},
                                                              {"trunc", uint8_t(GraphMath::Trunc)},
                                                              {"wrap", uint8_t(GraphMath::Wrap)},
                                                              {"pingpong", uint8_t(GraphMath::PingPong)},
                                                              {"tangent", uint8_t(GraphMath::Tangent)},
                                                              {"sinh", uint8_t(GraphMath::Sinh)},
                                                              {"cosh", uint8_t(GraphMath::Cosh)},
                                                              {"tanh", uint8_t(GraphMath::Tanh)},
                                                              {"arcsine", uint8_t(GraphMath::Arcsine)},
                                                              {"arccosine", uint8_t(GraphMath::Arccosine)},
                                                              {"arctangent", uint8_t(GraphMath::Arctangent)},
                                                              {"arctan2", uint8_t(GraphMath::Arctan2)},
                                                              {"exponent", uint8_t(GraphMath::Exponent)},
                                                              {"compare", uint8_t(GraphMath::Compare)},
                                                              {"smooth_min", uint8_t(GraphMath::SmoothMin)},
                                                              {"smooth_max", uint8_t(GraphMath::SmoothMax)}};
inline const std::pair<const char*, uint8_t> kGraphRanges[] = {{"linear", uint8_t(GraphRange::Linear)},
                                                               {"stepped", uint8_t(GraphRange::Stepped)},
                                                               {"smoothstep", uint8_t(GraphRange::SmoothStep)},
                                                               {"smootherstep", uint8_t(GraphRange::SmootherStep)}};
inline const std::pair<const char*, uint8_t> kGraphChannels[] = {
    {"r", 0}, {"g", 1}, {"b", 2}, {"h", 3}, {"s", 4}, {"v", 5}, {"hsl_h", 6}, {"hsl_s", 7}, {"hsl_l", 8}};
inline const std::pair<const char*, uint8_t> kGraphCombines[] = {{"rgb", 0}, {"hsv", 1}, {"hsl", 2}};
inline const std::pair<const char*, uint8_t> kGraphRamps[] = {{"linear", 0}, {"constant", 1}};
inline const std::pair<const char*, uint8_t> kGraphCheckers[] = {{"color", 0}, {"fac", 1}};
inline const std::pair<const char*, uint8_t> kGraphNoises[] = {
    {"fbm", uint8_t(NoiseType::FBM)},
    {"multifractal", uint8_t(NoiseType::Multifractal)},
    {"ridged_multifractal", uint8_t(NoiseType::RidgedMultifractal)},
    {"hybrid_multifractal", uint8_t(NoiseType::HybridMultifractal)},
    {"hetero_terrain", uint8_t(NoiseType::HeteroTerrain)}};
inline const std::pair<const char*, uint8_t> kGraphVectorMaths[] = {
    {"add", uint8_t(GraphVectorMath::Add)},
    {"subtract", uint8_t(GraphVectorMath::Subtract)},
    {"multiply", uint8_t(GraphVectorMath::Multiply)},
    {"divide", uint8_t(GraphVectorMath::Divide)},
    {"multiply_add", uint8_t(GraphVectorMath::MultiplyAdd)},
    {"cross_product", uint8_t(GraphVectorMath::CrossProduct)},
    {"project", uint8_t(GraphVectorMath::Project)},
    {"reflect", uint8_t(GraphVectorMath::Reflect)},
    {"refract", uint8_t(GraphVectorMath::Refract)},
    {"faceforward", uint8_t(GraphVectorMath::Faceforward)},
    {"dot_product", uint8_t(GraphVectorMath::DotProduct)},
    {"distance", uint8_t(GraphVectorMath::Distance)},
    {"length", uint8_t(GraphVectorMath::Length)},
    {"scale", uint8_t(GraphVectorMath::Scale)},
    {"normalize", uint8_t(GraphVectorMath::Normalize)},
    {"absolute", uint8_t(GraphVectorMath::Absolute)},
    {"power", uint8_t(GraphVectorMath::Power)},
    {"sign", uint8_t(GraphVectorMath::Sign)},
    {"minimum", uint8_t(GraphVectorMath::Minimum)},
    {"maximum", uint8_t(GraphVectorMath::Maximum)},
    {"floor", uint8_t(GraphVectorMath::Floor)},
    {"ceil", uint8_t(GraphVectorMath::Ceil)},
    {"fraction", uint8_t(GraphVectorMath::Fraction)},
    {"modulo", uint8_t(GraphVectorMath::Modulo)},
    {"wrap", uint8_t(GraphVectorMath::Wrap)},
    {"snap", uint8_t(GraphVectorMath::Snap)},
    {"sine", uint8_t(GraphVectorMath::Sine)},
    {"cosine", uint8_t(GraphVectorMath::Cosine)},
    {"tangent", uint8_t(GraphVectorMath::Tangent)}};
inline const std::pair<const char*, uint8_t> kGraphCurves[] = {{"rgb", 0}, {"float", 1}};
inline const std::pair<const char*, uint8_t> kGraphVoronoiFeatures[] = {
    {"f1", uint8_t(VoronoiFeature::F1)},
    {"f2", uint8_t(VoronoiFeature::F2)},
    {"smooth_f1", uint8_t(VoronoiFeature::SmoothF1)},
    {"distance_to_edge", uint8_t(VoronoiFeature::DistanceToEdge)},
    {"n_sphere_radius", uint8_t(VoronoiFeature::NSphereRadius)}};
inline const std::pair<const char*, uint8_t> kGraphObjectInfos[] = {{"location", uint8_t(GraphObjectInfo::Location)},
                                                                    {"color", uint8_t(GraphObjectInfo::Color)},
                                                                    {"alpha", uint8_t(GraphObjectInfo::Alpha)},
                                                                    {"index", uint8_t(GraphObjectInfo::Index)},
                                                                    {"random", uint8_t(GraphObjectInfo::Random)}};
inline const std::pair<const char*, VoronoiMetric> kVoronoiMetrics[] = {{"euclidean", VoronoiMetric::Euclidean},
                                                                        {"manhattan", VoronoiMetric::Manhattan},
                                                                        {"chebychev", VoronoiMetric::Chebychev},
                                                                        {"minkowski", VoronoiMetric::Minkowski}};
inline const std::pair<const char*, VoronoiGeneration> kVoronoiGenerations[] = {
    {"blender3", VoronoiGeneration::Blender3},
    {"blender4", VoronoiGeneration::Blender4},
    {"blender5", VoronoiGeneration::Blender5}};
// Outputs by name, for the ops with more than one.
inline const std::pair<const char*, uint8_t> kGraphNoiseOutputs[] = {{"fac", 0}, {"color", 1}};
inline const std::pair<const char*, uint8_t> kGraphVectorMathOutputs[] = {{"vector", 0}, {"value", 1}};
inline const std::pair<const char*, uint8_t> kGraphWhiteNoiseOutputs[] = {{"value", 0}, {"color", 1}};
inline const std::pair<const char*, uint8_t> kGraphAttributeOutputs[] = {{"color", uint8_t(AttributeOutput::Color)},
                                                                         {"float", uint8_t(AttributeOutput::Float)},
                                                                         {"alpha", uint8_t(AttributeOutput::Alpha)}};
inline const std::pair<const char*, uint8_t> kGraphBrickOutputs[] = {{"color", 0}, {"fac", 1}};
inline const std::pair<const char*, uint8_t> kGraphVoronoiOutputs[] = {
    {"distance", uint8_t(GraphVoronoiOutput::Distance)},
    {"color", uint8_t(GraphVoronoiOutput::Color)},
    {"position", uint8_t(GraphVoronoiOutput::Position)},
    {"w", uint8_t(GraphVoronoiOutput::W)},
    {"radius", uint8_t(GraphVoronoiOutput::Radius)}};

// A node's mode by name, for the ops that have one (the others take none).
inline uint8_t read_graph_mode(GraphOp op, const std::string& mode, const std::string& field) {
    const char* f = field.c_str();
    switch (op) {
        case GraphOp::Coordinates:
            return parse_enum(mode, f, kGraphCoordinates);
        case GraphOp::Image:
            return parse_enum(mode, f, kImageProjections);
        case GraphOp::Mapping:
            return parse_enum(mode, f, kGraphMappings);
        case GraphOp::Mix:
            return parse_enum(mode, f, kGraphBlends);
        case GraphOp::Math:
            return parse_enum(mode, f, kGraphMaths);
        case GraphOp::MapRange:
            return parse_enum(mode, f, kGraphRanges);
        case GraphOp::Separate:
            return parse_enum(mode, f, kGraphChannels);
        case GraphOp::Combine:
            return parse_enum(mode, f, kGraphCombines);
        case GraphOp::Ramp:
            return parse_enum(mode, f, kGraphRamps);
        case GraphOp::Checker:
            return parse_enum(mode, f, kGraphCheckers);
        case GraphOp::Noise:
            return parse_enum(mode, f, kGraphNoises);
        case GraphOp::VectorMath:
            return parse_enum(mode, f, kGraphVectorMaths);
        case GraphOp::Curves:
            return parse_enum(mode, f, kGraphCurves);
        case GraphOp::Voronoi:
            return parse_enum(mode, f, kGraphVoronoiFeatures);
        case GraphOp::ObjectInfo:
            return parse_enum(mode, f, kGraphObjectInfos);
        default:
            throw nb::value_error((field + ": this op takes no mode").c_str());
    }
}

// A shader graph from a list of dicts {"op": ..., "mode": ..., "inputs": [earlier node indices], "value":
// (r, g, b) or a number, "texture": id, "blend": box projection's, "table": 768 numbers, "clamp": bool,
// "clamp_factor": bool}.
inline std::vector<GraphNode> read_graph(nb::handle nodes) {
    if (!nb::isinstance<nb::sequence>(nodes) || nb::isinstance<nb::str>(nodes))
        throw nb::type_error("nodes must be a list of dicts");
    std::vector<GraphNode> out;
    size_t index = 0;
    for (nb::handle item : nodes) {
        const std::string where = "nodes[" + std::to_string(index++) + "]";
        if (!nb::isinstance<nb::dict>(item)) throw nb::type_error((where + ": must be a dict").c_str());
        nb::dict d = nb::borrow<nb::dict>(item);
        if (!d.contains("op")) throw nb::value_error((where + ": needs an 'op'").c_str());
        GraphNode n;
        n.op = parse_enum(nb::cast<std::string>(d["op"]), (where + ".op").c_str(), kGraphOps);
        n.normalize = n.op != GraphOp::Voronoi;  // Blender's defaults: Noise normalised, Voronoi not
        for (auto [key_obj, value] : d) {
            const std::string key = nb::cast<std::string>(key_obj), field = where + "." + key;
            try {
                if (key == "op") {
                } else if (key == "mode" && n.op == GraphOp::Magic) {
                    n.mode = uint8_t(std::clamp(nb::cast<int>(value), 0, 10));  // the depth
                } else if (key == "mode") {
                    n.mode = read_graph_mode(n.op, nb::cast<std::string>(value), field);
                } else if (key == "inputs") {
                    const auto ids = nb::cast<std::vector<int32_t>>(value);
                    if (ids.size() > n.in.size())
                        throw nb::value_error((field + ": at most " + std::to_string(n.in.size()) + " inputs").c_str());
                    std::copy(ids.begin(), ids.end(), n.in.begin());
                } else if (key == "value") {
                    if (nb::isinstance<nb::float_>(value) || nb::isinstance<nb::int_>(value))
                        n.value = Color(nb::cast<float>(value));
                    else {
                        const auto t = nb::cast<std::tuple<float, float, float>>(value);
                        n.value = Color(std::get<0>(t), std::get<1>(t), std::get<2>(t));
                    }
                    if (!std::isfinite(n.value.r) || !std::isfinite(n.value.g) || !std::isfinite(n.value.b))
                        throw nb::value_error((field + ": must be finite").c_str());
                } else if (key == "texture") {
                    n.texture = nb::cast<int32_t>(value);
                } else if (key == "blend") {
                    n.blend = nb::cast<float>(value);
                } else if (key == "table") {
                    n.table = nb::cast<std::vector<float>>(value);
                } else if (key == "clamp") {
                    n.clamp = nb::cast<bool>(value);
                } else if (key == "clamp_factor") {
                    n.clamp_factor = nb::cast<bool>(value);
                } else if (key == "output") {
                    const std::string name = nb::cast<std::string>(value);
                    if (n.op == GraphOp::Noise)
                        n.output = parse_enum(name, field.c_str(), kGraphNoiseOutputs);
                    else if (n.op == GraphOp::VectorMath)
                        n.output = parse_enum(name, field.c_str(), kGraphVectorMathOutputs);
                    else if (n.op == GraphOp::Voronoi)
                        n.output = parse_enum(name, field.c_str(), kGraphVoronoiOutputs);
                    else if (n.op == GraphOp::WhiteNoise)
                        n.output = parse_enum(name, field.c_str(), kGraphWhiteNoiseOutputs);
                    else if (n.op == GraphOp::Brick || n.op == GraphOp::Magic)
                        n.output = parse_enum(name, field.c_str(), kGraphBrickOutputs);
                    else if (n.op == GraphOp::Attribute)
                        n.output = parse_enum(name, field.c_str(), kGraphAttributeOutputs);
                    else
                        throw nb::value_error((field + ": this op has one output").c_str());
                } else if (key == "dimensions") {
                    n.dimensions = uint8_t(std::clamp(nb::cast<int>(value), 0, 255));
                } else if (key == "normalize") {
                    n.normalize = nb::cast<bool>(value);
                } else if (key == "domain") {
                    const auto d = nb::cast<std::tuple<float, float>>(value);
                    n.domain = {std::get<0>(d), std::get<1>(d)};
                } else if (key == "extrapolate") {
                    n.extrapolate = nb::cast<bool>(value);
                } else if (key == "metric") {
                    n.metric = parse_enum(nb::cast<std::string>(value), field.c_str(), kVoronoiMetrics);
                } else if (key == "offset" || key == "squash") {
                    const float x = nb::cast<float>(value);
                    if (!std::isfinite(x)) throw nb::value_error((field + ": must be finite").c_str());
                    (key == "offset" ? n.brick.offset : n.brick.squash) = x;
                } else if (key == "offset_frequency" || key == "squash_frequency") {
                    (key == "offset_frequency" ? n.brick.offset_frequency : n.brick.squash_frequency) =
                        nb::cast<int>(value);
                } else if (key == "name") {
                    n.name = nb::cast<std::string>(value);
                } else if (key == "generation") {
                    n.generation = parse_enum(nb::cast<std::string>(value), field.c_str(), kVoronoiGenerations);
                } else {
                    throw nb::value_error((field + ": unknown node parameter").c_str());
                }
            } catch (const nb::cast_error&) {
                throw nb::type_error((field + ": has the wrong type").c_str());
            }
        }
        out.push_back(std::move(n));
    }
    return out;
}

// One closure from a dict {"type": ..., "weight": (r, g, b), "color": ..., "roughness": ..., ...}; unknown
// keys are an error (a typo would otherwise silently render the default).
inline ClosureSpec read_closure(nb::handle item, size_t index) {
    const std::string where = "closures[" + std::to_string(index) + "]";
    if (!nb::isinstance<nb::dict>(item)) throw nb::type_error((where + ": must be a dict").c_str());
    nb::dict d = nb::borrow<nb::dict>(item);
    ClosureSpec c;
    bool has_type = false;
    for (auto [key_obj, value] : d) {
        const std::string key = nb::cast<std::string>(key_obj);
        const std::string field = where + "." + key;
        auto number = [&]() {
            try {
                return nb::cast<float>(value);
            } catch (const nb::cast_error&) {
                throw nb::type_error((field + ": must be a number").c_str());
            }
        };
        auto color = [&]() {
            std::tuple<float, float, float> t;
            try {
                t = nb::cast<std::tuple<float, float, float>>(value);
            } catch (const nb::cast_error&) {
                throw nb::type_error((field + ": must be 3 numbers (r, g, b)").c_str());
            }
            return read_color(t, field.c_str(), false);
        };
        auto index_of = [&]() {
            try {
                return nb::cast<int32_t>(value);
            } catch (const nb::cast_error&) {
                throw nb::type_error((field + ": must be an index (int) or -1").c_str());
            }
        };
        if (key == "type") {
            c.type = parse_enum(nb::cast<std::string>(value), field.c_str(), kClosureTypes);
            has_type = true;
        } else if (key == "weight")
            c.weight = color();
        else if (key == "color")
            c.color = color();
        else if (key == "specular_tint")
            c.specular_tint = color();
        else if (key == "diffuse_roughness")
            c.diffuse_roughness = number();
        else if (key == "oren_nayar_multiscatter")
            c.oren_nayar_multiscatter = nb::cast<bool>(value);
        else if (key == "coat_tint")
            c.coat_tint = color();
        else if (key == "coat")
            c.coat = number();
        else if (key == "coat_roughness")
            c.coat_roughness = number();
        else if (key == "coat_ior")
            c.coat_ior = number();
        else if (key == "sheen")
            c.sheen = number();
        else if (key == "sheen_tint")
            c.sheen_tint = number();
        else if (key == "sheen_roughness")
            c.sheen_roughness = number();
        else if (key == "sheen_color")
            c.sheen_color = color();
        else if (key == "anisotropy_ratio")
            c.anisotropy_ratio = number();
        else if (key == "anisotropic_rotation")
            c.anisotropic_rotation = number();
        else if (key == "roughness")
            c.roughness = number();
        else if (key == "ior")
            c.ior = number();
        else if (key == "metallic")
            c.metallic = number();
        else if (key == "specular_level")
            c.specular_level = number();
        else if (key == "transmission")
            c.transmission = number();
        else if (key == "color_texture")
            c.color_texture = index_of();
        else if (key == "roughness_texture")
            c.roughness_texture = index_of();
        else if (key == "color_graph")
            c.color_graph = index_of();
        else if (key == "roughness_graph")
            c.roughness_graph = index_of();
        else if (key == "energy_compensation")
            c.energy_compensation = nb::cast<bool>(value);
        else if (key == "separable_shadowing")
            c.separable_shadowing = nb::cast<bool>(value);
        else if (key == "beckmann")
            c.beckmann = nb::cast<bool>(value);
        else if (key == "coverage")
            c.coverage = parse_enum(nb::cast<std::string>(value), field.c_str(), kCoverages);
        else
            throw nb::value_error((field + ": unknown closure parameter").c_str());
    }
    if (!has_type) throw nb::value_error((where + ": needs a 'type'").c_str());
    try {
        validate_closure(c, std::numeric_limits<size_t>::max(), std::numeric_limits<size_t>::max());
    } catch (const std::invalid_argument& e) {
        throw nb::value_error((where + ": " + e.what()).c_str());
    }
    return c;
}

inline nb::dict counts_dict(const SceneCounts& c) {
    nb::dict d;
    d["meshes"] = c.meshes;
    d["instances"] = c.instances;
    d["triangles"] = c.triangles;
    d["instanced_triangles"] = c.instanced_triangles;
    d["degenerate_triangles"] = c.degenerate_triangles;
    d["emitters"] = c.emitters;
    d["zero_area_emitters"] = c.zero_area_emitters;
    d["lamps"] = c.lamps;
    d["dark_lamps"] = c.dark_lamps;
    d["baked_instances"] = c.baked_instances;
    d["shared_meshes"] = c.shared_meshes;
    return d;
}

// Blender's Image Texture extension modes (Equirect is the environment's own).
inline const std::pair<const char*, TextureWrap> kTextureWraps[] = {{"repeat", TextureWrap::Repeat},
                                                                    {"extend", TextureWrap::Extend},
                                                                    {"clip", TextureWrap::Clip},
                                                                    {"mirror", TextureWrap::Mirror}};

// An (H, W, 3) uint8 or float32 image as a Texture (rows bottom to top, Blender's order).
inline Texture read_texture(nb::handle pixels, bool srgb, TextureWrap wrap, const std::string& filter) {
    static const std::pair<const char*, TextureFilter> filters[] = {
        {"linear", TextureFilter::Linear}, {"closest", TextureFilter::Closest}, {"cubic", TextureFilter::Cubic}};
    const TextureFilter f = parse_enum(filter, "filter", filters);
    const AnyArray a = as_array(pixels, "pixels");
    if (a.ndim() != 3 || (a.shape(2) != 3 && a.shape(2) != 1) || a.shape(0) == 0 || a.shape(1) == 0)
        throw nb::value_error(
            ("pixels: expected an (H, W, 3) or (H, W, 1) uint8 or float32 array, got shape " + shape_text(a)).c_str());
    const uint32_t h = uint32_t(a.shape(0)), w = uint32_t(a.shape(1)), channels = uint32_t(a.shape(2));
    const char* expected = "a uint8 or float32 array of shape (H, W, 3) or (H, W, 1), rows bottom to top";
    if (a.dtype() == nb::dtype<uint8_t>())
        return Texture::from_bytes(w, h, read_array<uint8_t>(pixels, "pixels", {-1, -1, int64_t(channels)}, expected),
                                   srgb, wrap, f, channels);
    return Texture::from_floats(w, h, read_array<float>(pixels, "pixels", {-1, -1, int64_t(channels)}, expected), wrap,
                                f, channels);
}

// The binding files, one concept each; bindings.cpp wires them into the module.
void bind_scene(nb::module_& m);
void bind_camera_and_settings(nb::module_& m);
void bind_session(nb::module_& m);
void bind_testing(nb::module_& m);

}  // namespace adrrs::python
