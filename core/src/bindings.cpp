// Python boundary (nanobind). Arrays come in as numpy arrays and are checked here, with errors that name
// the argument and the problem; C++ exceptions become Python exceptions (invalid_argument -> ValueError,
// runtime_error -> RuntimeError), never a crash. Long calls release the GIL.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <limits>
#include <optional>
#include <sstream>

#include "embree_adapter.h"
#include "ray_benchmark.h"
#include "render_session.h"
#include "scene.h"
#include "weight_window.h"

namespace nb = nanobind;
using namespace adrrs;

namespace {

// ---- Array intake -----------------------------------------------------------------------------------

using AnyArray = nb::ndarray<nb::ro, nb::device::cpu>;

std::string dtype_name(nb::dlpack::dtype dt) {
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

std::string shape_text(const AnyArray& a) {
    std::ostringstream s;
    s << "(";
    for (size_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
    s << (a.ndim() == 1 ? ",)" : ")");
    return s.str();
}

AnyArray as_array(nb::handle h, const char* name) {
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

void require_finite(const std::vector<float>& v, size_t per_row, const char* name) {
    for (size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i]))
            throw nb::value_error((std::string(name) + "[" + std::to_string(i / per_row) + "] is not finite (" +
                                   std::to_string(v[i]) + ")")
                                      .c_str());
}

std::vector<Vec3> to_vec3(const std::vector<float>& v) {
    std::vector<Vec3> out(v.size() / 3);
    for (size_t i = 0; i < out.size(); ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
    return out;
}

// 4x4 affine matrix, float32 or float64 (Blender matrices arrive as either).
Transform read_matrix(nb::handle h, const char* name) {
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

Color read_color(const std::tuple<float, float, float>& c, const char* name, bool at_most_one) {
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

const std::pair<const char*, Projection> kProjections[] = {{"perspective", Projection::Perspective},
                                                           {"orthographic", Projection::Orthographic}};
const std::pair<const char*, SensorFit> kSensorFits[] = {
    {"auto", SensorFit::Auto}, {"horizontal", SensorFit::Horizontal}, {"vertical", SensorFit::Vertical}};
const std::pair<const char*, RouletteMode> kRoulette[] = {
    {"none", RouletteMode::None}, {"classic", RouletteMode::Classic}, {"adrrs", RouletteMode::Adrrs}};
const std::pair<const char*, CachePoison> kPoison[] = {{"none", CachePoison::None},
                                                       {"zero", CachePoison::Zero},
                                                       {"scale", CachePoison::Scale},
                                                       {"nan", CachePoison::NaN},
                                                       {"inf", CachePoison::Inf}};
const std::pair<const char*, PixelFilter> kFilters[] = {{"box", PixelFilter::Box},
                                                        {"blackman_harris", PixelFilter::BlackmanHarris}};
const std::pair<const char*, MaterialKind> kMaterialKinds[] = {
    {"diffuse", MaterialKind::Surface}, {"surface", MaterialKind::Surface}, {"emission", MaterialKind::Emission}};
const std::pair<const char*, ClosureType> kClosureTypes[] = {{"diffuse", ClosureType::Diffuse},
                                                             {"glossy", ClosureType::Glossy},
                                                             {"glass", ClosureType::Glass},
                                                             {"principled", ClosureType::Principled},
                                                             {"principled_v1", ClosureType::PrincipledV1}};

// One closure from a dict {"type": ..., "weight": (r, g, b), "color": ..., "roughness": ..., ...}; unknown
// keys are an error (a typo would otherwise silently render the default).
ClosureSpec read_closure(nb::handle item, size_t index) {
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
                throw nb::type_error((field + ": must be a texture index (int) or -1").c_str());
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
        else if (key == "energy_compensation")
            c.energy_compensation = nb::cast<bool>(value);
        else if (key == "separable_shadowing")
            c.separable_shadowing = nb::cast<bool>(value);
        else
            throw nb::value_error((field + ": unknown closure parameter").c_str());
    }
    if (!has_type) throw nb::value_error((where + ": needs a 'type'").c_str());
    try {
        validate_closure(c, std::numeric_limits<size_t>::max());
    } catch (const std::invalid_argument& e) {
        throw nb::value_error((where + ": " + e.what()).c_str());
    }
    return c;
}

// The test hooks' BSDF: closures (add_material's dicts, no textures) at a surface with normal +z seen from wo.
Bsdf test_bsdf(nb::handle closures, std::tuple<float, float, float> wo, bool front) {
    std::vector<ClosureSpec> specs;
    size_t n = 0;
    for (nb::handle item : closures) specs.push_back(read_closure(item, n++));
    for (const ClosureSpec& c : specs) validate_closure(c, 0);
    const std::vector<Texture> no_textures;
    const Vec3 w(std::get<0>(wo), std::get<1>(wo), std::get<2>(wo));
    return Bsdf(specs, no_textures, 0.f, 0.f, {0.f, 0.f, 1.f}, {0.f, 0.f, 1.f}, normalize(w), front);
}

nb::dict counts_dict(const SceneCounts& c) {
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

// An (H, W, 3) uint8 or float32 image as a Texture (rows bottom to top, Blender's order).
Texture read_texture(nb::handle pixels, bool srgb, TextureWrap wrap, const std::string& filter) {
    static const std::pair<const char*, TextureFilter> filters[] = {{"linear", TextureFilter::Linear},
                                                                    {"closest", TextureFilter::Closest}};
    const TextureFilter f = parse_enum(filter, "filter", filters);
    const AnyArray a = as_array(pixels, "pixels");
    if (a.ndim() != 3 || a.shape(2) != 3 || a.shape(0) == 0 || a.shape(1) == 0)
        throw nb::value_error(
            ("pixels: expected an (H, W, 3) uint8 or float32 array, got shape " + shape_text(a)).c_str());
    const uint32_t h = uint32_t(a.shape(0)), w = uint32_t(a.shape(1));
    const char* expected = "a uint8 or float32 array of shape (H, W, 3), rows bottom to top";
    if (a.dtype() == nb::dtype<uint8_t>())
        return Texture::from_bytes(w, h, read_array<uint8_t>(pixels, "pixels", {-1, -1, 3}, expected), srgb, wrap, f);
    return Texture::from_floats(w, h, read_array<float>(pixels, "pixels", {-1, -1, 3}, expected), wrap, f);
}

}  // namespace

NB_MODULE(_core, m) {
    m.doc() = "ADRRS render core: Embree 4 path tracer (see adrrs_core for the documented Python API)";

    m.def("load_embree", &load_embree, nb::arg("library_path"),
          "Load Embree 4 from the given shared library (once per process). Returns a version description.");
    m.attr("MAX_LOBES") = Bsdf::kMaxLobes;  // what one material may expand into
    {
        nb::dict lobes;  // closure type -> the lobes it expands into (a Principled BSDF uses 4)
        for (const auto& [name, type] : kClosureTypes) {
            ClosureSpec c;
            c.type = type;
            lobes[name] = c.max_lobes();
        }
        m.attr("CLOSURE_LOBES") = lobes;
    }
    m.def(
        "session_counts",
        [] {
            nb::dict d;
            d["alive"] = RenderSession::sessions_alive();
            d["running"] = RenderSession::sessions_running();
            return d;
        },
        "RenderSessions of this process that exist ('alive') and whose render threads run ('running').");
    m.def(
        "sample_pixel_filter",
        [](const std::string& filter, float width, nb::handle u) {
            const auto values = read_array<float>(u, "u", {-1}, "a float32 array of shape (K,)");
            const FilterSampler sampler(parse_enum(filter, "filter", kFilters), width);
            std::vector<float> out(values.size());
            for (size_t i = 0; i < values.size(); ++i) out[i] = sampler.sample(values[i]);
            return to_numpy(std::move(out), {out.size()});
        },
        nb::arg("filter"), nb::arg("width"), nb::arg("u"),
        "Test hook: pixel-filter offsets (pixels from the centre) for uniform numbers u in [0, 1).");
    m.def(
        "sample_lamp",
        [](const Scene& scene, size_t index, std::tuple<float, float, float> x, std::tuple<float, float, float> n,
           nb::handle u) {
            if (index >= scene.num_lamps()) throw nb::value_error("sample_lamp: no such lamp");
            const auto uv = read_array<float>(u, "u", {-1, 2}, "a float32 array of shape (K, 2)");
            const size_t k = uv.size() / 2;
            const Vec3 px(std::get<0>(x), std::get<1>(x), std::get<2>(x)),
                pn(std::get<0>(n), std::get<1>(n), std::get<2>(n));
            std::vector<float> wi(3 * k), dist(k), value(3 * k), pdf(k);
            for (size_t i = 0; i < k; ++i) {
                const LampSample ls = sample_lamp(scene.lamp(index), px, pn, uv[2 * i], uv[2 * i + 1]);
                wi[3 * i] = ls.wi.x, wi[3 * i + 1] = ls.wi.y, wi[3 * i + 2] = ls.wi.z;
                dist[i] = ls.distance;
                value[3 * i] = ls.value.r, value[3 * i + 1] = ls.value.g, value[3 * i + 2] = ls.value.b;
                pdf[i] = ls.pdf;
            }
            nb::dict r;
            r["wi"] = to_numpy(std::move(wi), {k, 3});
            r["distance"] = to_numpy(std::move(dist), {k});
            r["value"] = to_numpy(std::move(value), {k, 3});
            r["pdf"] = to_numpy(std::move(pdf), {k});
            return r;
        },
        nb::arg("scene"), nb::arg("lamp"), nb::arg("x"), nb::arg("n"), nb::arg("u"),
        "Test hook: samples of lamp `lamp` seen from point x with normal n for uniform pairs u: wi, distance, "
        "value (incident radiance / pdf), pdf.");
    m.def(
        "lamp_hits",
        [](const Scene& scene, size_t index, std::tuple<float, float, float> x, nb::handle dirs) {
            if (index >= scene.num_lamps()) throw nb::value_error("lamp_hits: no such lamp");
            const auto d = read_array<float>(dirs, "dirs", {-1, 3}, "a float32 array of shape (K, 3)");
            const size_t k = d.size() / 3;
            const Vec3 px(std::get<0>(x), std::get<1>(x), std::get<2>(x));
            std::vector<float> dist(k), radiance(3 * k), pdf(k);
            std::vector<uint8_t> hit(k);
            for (size_t i = 0; i < k; ++i) {
                LampHit h;
                hit[i] =
                    lamp_hit(scene.lamp(index), px, normalize(Vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2])), kInfinity, h)
                        ? 1
                        : 0;
                dist[i] = h.distance;
                radiance[3 * i] = h.radiance.r, radiance[3 * i + 1] = h.radiance.g, radiance[3 * i + 2] = h.radiance.b;
                pdf[i] = h.pdf;
            }
            nb::dict r;
            r["hit"] = to_numpy(std::move(hit), {k});
            r["distance"] = to_numpy(std::move(dist), {k});
            r["radiance"] = to_numpy(std::move(radiance), {k, 3});
            r["pdf"] = to_numpy(std::move(pdf), {k});
            return r;
        },
        nb::arg("scene"), nb::arg("lamp"), nb::arg("x"), nb::arg("dirs"),
        "Test hook: BSDF rays from x along dirs meeting lamp `lamp` (no occluders): hit, distance, radiance, "
        "and the solid-angle pdf sample_lamp has for that direction.");
    m.def(
        "sample_environment",
        [](const Scene& scene, nb::handle u) {
            const auto compiled = scene.compile();
            const EnvironmentMap* env = compiled->environment();
            if (!env) throw nb::value_error("sample_environment: the scene has no environment map");
            const auto uv = read_array<float>(u, "u", {-1, 2}, "a float32 array of shape (K, 2)");
            const size_t k = uv.size() / 2;
            std::vector<float> dirs(3 * k), radiance(3 * k), pdf(k), pdf_eval(k);
            for (size_t i = 0; i < k; ++i) {
                Vec3 d{0.f, 0.f, 0.f};
                Color l{0.f};
                float p = 0.f;
                if (env->sample(uv[2 * i], uv[2 * i + 1], d, l, p)) pdf_eval[i] = env->pdf(d);
                dirs[3 * i] = d.x, dirs[3 * i + 1] = d.y, dirs[3 * i + 2] = d.z;
                radiance[3 * i] = l.r, radiance[3 * i + 1] = l.g, radiance[3 * i + 2] = l.b;
                pdf[i] = p;
            }
            nb::dict r;
            r["dir"] = to_numpy(std::move(dirs), {k, 3});
            r["radiance"] = to_numpy(std::move(radiance), {k, 3});
            r["pdf"] = to_numpy(std::move(pdf), {k});
            r["pdf_eval"] = to_numpy(std::move(pdf_eval), {k});
            return r;
        },
        nb::arg("scene"), nb::arg("u"),
        "Test hook: environment map samples for uniform pairs u: dir, radiance, pdf, and pdf() evaluated at dir.");
    m.def(
        "bsdf_samples",
        [](nb::handle closures, std::tuple<float, float, float> wo, nb::handle u, bool front) {
            const Bsdf bsdf = test_bsdf(closures, wo, front);
            const auto us = read_array<float>(u, "u", {-1, 3}, "a float32 array of shape (K, 3)");
            const size_t k = us.size() / 3;
            std::vector<float> wi(3 * k), weight(3 * k), pdf(k), pdf_eval(k), f_eval(3 * k);
            std::vector<uint8_t> delta(k), transmitted(k);
            for (size_t i = 0; i < k; ++i) {
                const BsdfSample bs = bsdf.sample(us[3 * i], us[3 * i + 1], us[3 * i + 2]);
                float pe = 0.f;
                const Color f = bs.valid() ? bsdf.eval(bs.wi, pe) : Color(0.f);
                wi[3 * i] = bs.wi.x, wi[3 * i + 1] = bs.wi.y, wi[3 * i + 2] = bs.wi.z;
                weight[3 * i] = bs.weight.r, weight[3 * i + 1] = bs.weight.g, weight[3 * i + 2] = bs.weight.b;
                f_eval[3 * i] = f.r, f_eval[3 * i + 1] = f.g, f_eval[3 * i + 2] = f.b;
                pdf[i] = bs.pdf;
                pdf_eval[i] = pe;
                delta[i] = bs.delta ? 1 : 0;
                transmitted[i] = bs.transmitted ? 1 : 0;
            }
            nb::dict r;
            r["wi"] = to_numpy(std::move(wi), {k, 3});
            r["weight"] = to_numpy(std::move(weight), {k, 3});
            r["pdf"] = to_numpy(std::move(pdf), {k});
            r["pdf_eval"] = to_numpy(std::move(pdf_eval), {k});
            r["f_eval"] = to_numpy(std::move(f_eval), {k, 3});
            r["delta"] = to_numpy(std::move(delta), {k});
            r["transmitted"] = to_numpy(std::move(transmitted), {k});
            return r;
        },
        nb::arg("closures"), nb::arg("wo"), nb::arg("u"), nb::arg("front") = true,
        "Test hook: a BSDF of `closures` (add_material's dicts, no textures) at a surface with normal +z seen "
        "from wo; samples for uniform triples u: wi, weight (f cos / pdf), pdf, delta, transmitted, and eval() at wi "
        "(f_eval = f cos, pdf_eval).");
    m.def(
        "bsdf_eval",
        [](nb::handle closures, std::tuple<float, float, float> wo, nb::handle wi, bool front) {
            const Bsdf bsdf = test_bsdf(closures, wo, front);
            const auto ws = read_array<float>(wi, "wi", {-1, 3}, "a float32 array of shape (K, 3)");
            const size_t k = ws.size() / 3;
            std::vector<float> f(3 * k), pdf(k);
            for (size_t i = 0; i < k; ++i) {
                const Color c = bsdf.eval(Vec3(ws[3 * i], ws[3 * i + 1], ws[3 * i + 2]), pdf[i]);
                f[3 * i] = c.r, f[3 * i + 1] = c.g, f[3 * i + 2] = c.b;
            }
            nb::dict r;
            r["f"] = to_numpy(std::move(f), {k, 3});
            r["pdf"] = to_numpy(std::move(pdf), {k});
            return r;
        },
        nb::arg("closures"), nb::arg("wo"), nb::arg("wi"), nb::arg("front") = true,
        "Test hook: eval() of a BSDF (as bsdf_samples) for directions wi: f cos and the mixture pdf.");
    m.def(
        "weight_window_decision",
        [](float expected, float pixel, float width, float min_survival, float max_split) {
            const WindowDecision d = WeightWindow{width, min_survival, max_split}.decide(expected, pixel);
            const char* kind = d.kind == WindowDecision::Kind::Split      ? "split"
                               : d.kind == WindowDecision::Kind::Roulette ? "roulette"
                                                                          : "pass";
            return std::make_tuple(std::string(kind), d.factor, d.capped);
        },
        nb::arg("expected"), nb::arg("pixel"), nb::arg("width"), nb::arg("min_survival"), nb::arg("max_split"),
        "Test hook: the weight window's decision (kind, factor q, capped) for an expected contribution.");

    // ---- Scene ----
    nb::class_<Scene>(m, "Scene")
        .def(nb::init<>())
        .def(
            "add_mesh",
            [](Scene& s, nb::handle positions, nb::handle triangles, nb::handle material_ids, nb::handle normals,
               nb::handle uvs, const std::string& name) {
                Mesh mesh;
                mesh.name = name;
                auto pos = read_array<float>(positions, "positions", {-1, 3}, "a float32 array of shape (N, 3)");
                require_finite(pos, 3, "positions");
                mesh.positions = to_vec3(pos);
                mesh.indices = read_array<uint32_t>(triangles, "triangles", {-1, 3}, "a uint32 array of shape (M, 3)");
                const size_t num_tris = mesh.indices.size() / 3;
                for (size_t i = 0; i < mesh.indices.size(); ++i)
                    if (mesh.indices[i] >= mesh.positions.size())
                        throw nb::value_error(("triangles[" + std::to_string(i / 3) + "] references vertex " +
                                               std::to_string(mesh.indices[i]) + " but positions has " +
                                               std::to_string(mesh.positions.size()) + " rows")
                                                  .c_str());
                mesh.material_ids =
                    read_array<uint32_t>(material_ids, "material_ids", {-1}, "a uint32 array of shape (M,)");
                if (mesh.material_ids.size() != num_tris)
                    throw nb::value_error(("material_ids: has " + std::to_string(mesh.material_ids.size()) +
                                           " entries for " + std::to_string(num_tris) + " triangles")
                                              .c_str());
                if (!normals.is_none()) {
                    auto n = read_array<float>(normals, "normals", {int64_t(num_tris), 3, 3},
                                               "a float32 array of shape (M, 3, 3) (one normal per triangle corner)");
                    require_finite(n, 9, "normals");
                    mesh.corner_normals = to_vec3(n);
                }
                if (!uvs.is_none()) {
                    mesh.corner_uvs =
                        read_array<float>(uvs, "uvs", {int64_t(num_tris), 3, 2},
                                          "a float32 array of shape (M, 3, 2) (one uv per triangle corner)");
                    require_finite(mesh.corner_uvs, 6, "uvs");
                }
                return s.add_mesh(std::move(mesh));
            },
            nb::arg("positions"), nb::arg("triangles"), nb::arg("material_ids"), nb::arg("normals") = nb::none(),
            nb::arg("uvs") = nb::none(), nb::arg("name") = "",
            "Add a mesh in object space; returns its id. It is not visible until instanced.")
        .def(
            "add_instance",
            [](Scene& s, uint32_t mesh, nb::handle transform, bool holdout, bool camera, bool shadow) {
                const uint8_t flags = (holdout ? kInstanceHoldout : 0) | (camera ? 0 : kInstanceCameraHidden) |
                                      (shadow ? 0 : kInstanceShadowHidden);
                return s.add_instance(mesh, read_matrix(transform, "transform"), flags);
            },
            nb::arg("mesh"), nb::arg("transform"), nb::arg("holdout") = false, nb::arg("camera") = true,
            nb::arg("shadow") = true,
            "Place mesh `mesh` with a 4x4 object-to-world matrix; returns its id. holdout: camera rays that hit "
            "it leave the pixel black with alpha 0; camera/shadow False: those rays pass through it.")
        .def(
            "add_material",
            [](Scene& s, const std::string& kind, std::tuple<float, float, float> albedo,
               std::tuple<float, float, float> emission, const std::string& name, int32_t albedo_texture,
               nb::handle closures) {
                Material mat;
                mat.name = name;
                mat.kind = parse_enum(kind, "kind", kMaterialKinds);
                mat.emission = read_color(emission, "emission", false);
                if (albedo_texture < -1) throw nb::value_error("albedo_texture must be a texture index or -1");
                if (!closures.is_none()) {
                    if (kind != "surface")
                        throw nb::value_error(
                            "closures need kind='surface' (albedo and albedo_texture then do not apply)");
                    if (!nb::isinstance<nb::sequence>(closures) || nb::isinstance<nb::str>(closures))
                        throw nb::type_error("closures must be a list of dicts");
                    size_t i = 0;
                    for (nb::handle item : closures) mat.closures.push_back(read_closure(item, i++));
                } else if (mat.kind == MaterialKind::Surface) {
                    ClosureSpec diffuse;  // the plain albedo form: one Lambertian closure
                    diffuse.type = ClosureType::Diffuse;
                    diffuse.color = read_color(albedo, "albedo", true);
                    diffuse.color_texture = albedo_texture;
                    mat.closures.push_back(diffuse);
                }
                return s.add_material(std::move(mat));
            },
            nb::arg("kind") = "diffuse", nb::arg("albedo") = std::make_tuple(0.8f, 0.8f, 0.8f),
            nb::arg("emission") = std::make_tuple(0.f, 0.f, 0.f), nb::arg("name") = "", nb::arg("albedo_texture") = -1,
            nb::arg("closures") = nb::none(),
            "Append a material; returns its index for material_ids. kind='diffuse': Lambertian with `albedo` "
            "(times the texture albedo_texture from add_texture, if given). kind='surface' with `closures`: a "
            "list of dicts, each {'type': 'diffuse'|'glossy'|'glass'|'principled'|'principled_v1', 'weight': rgb, "
            "'color': rgb, "
            "'roughness', 'ior', 'metallic', 'specular_level', 'specular_tint': rgb, 'transmission', "
            "'color_texture', 'roughness_texture', 'energy_compensation', 'separable_shadowing'} (Blender's shader "
            "nodes; Mix/Add "
            "folded into the weights). kind='emission': emits only.")
        .def(
            "add_texture",
            [](Scene& s, nb::handle pixels, bool srgb, const std::string& wrap, const std::string& filter) {
                static const std::pair<const char*, TextureWrap> wraps[] = {
                    {"repeat", TextureWrap::Repeat}, {"extend", TextureWrap::Extend}, {"clip", TextureWrap::Clip}};
                return s.add_texture(read_texture(pixels, srgb, parse_enum(wrap, "wrap", wraps), filter));
            },
            nb::arg("pixels"), nb::arg("srgb") = true, nb::arg("wrap") = "repeat", nb::arg("filter") = "linear",
            "Add an image texture (rows bottom to top, as Blender stores them): uint8 texels are decoded with the "
            "sRGB transfer function when srgb (else as linear), float32 texels are linear. Returns its index.")
        .def(
            "add_lamp",
            [](Scene& s, const std::string& kind, std::tuple<float, float, float> position,
               std::tuple<float, float, float> direction, std::tuple<float, float, float> intensity,
               std::tuple<float, float, float> radiance, std::tuple<float, float, float> irradiance, float radius,
               bool sphere, nb::handle spot_frame, float spot_cos_half, float spot_smooth, bool spot_cosine,
               float half_angle, bool tangent_disk, std::tuple<float, float, float> axis_u,
               std::tuple<float, float, float> axis_v, bool ellipse, float spread) {
                auto vec = [](const std::tuple<float, float, float>& t) {
                    return Vec3(std::get<0>(t), std::get<1>(t), std::get<2>(t));
                };
                Lamp l;
                if (kind == "point" || kind == "spot") {
                    l.kind = LampKind::Point;
                    l.spot = kind == "spot";
                } else if (kind == "sun") {
                    l.kind = LampKind::Sun;
                } else if (kind == "area") {
                    l.kind = LampKind::Area;
                } else {
                    throw nb::value_error(
                        ("kind: unknown value '" + kind + "' (choose from 'point', 'spot', 'sun', 'area')").c_str());
                }
                l.position = vec(position);
                l.direction = vec(direction);
                l.intensity = read_color(intensity, "intensity", false);
                l.radiance = read_color(radiance, "radiance", false);
                l.irradiance = read_color(irradiance, "irradiance", false);
                l.radius = radius;
                l.sphere = sphere;
                if (!spot_frame.is_none()) {
                    const auto m =
                        read_array<float>(spot_frame, "spot_frame", {3, 3}, "a float32 array of shape (3, 3)");
                    for (int r = 0; r < 3; ++r) l.spot_frame[r] = {m[3 * r], m[3 * r + 1], m[3 * r + 2]};
                }
                l.spot_cos_half = spot_cos_half;
                l.spot_smooth = spot_smooth;
                l.spot_cosine = spot_cosine;
                l.half_angle = half_angle;
                l.tangent_disk = tangent_disk;
                l.axis_u = vec(axis_u);
                l.axis_v = vec(axis_v);
                l.ellipse = ellipse;
                l.spread = spread;
                try {
                    return s.add_lamp(l);
                } catch (const std::invalid_argument& e) {
                    throw nb::value_error(e.what());
                }
            },
            nb::arg("kind"), nb::arg("position") = std::make_tuple(0.f, 0.f, 0.f),
            nb::arg("direction") = std::make_tuple(0.f, 0.f, 1.f),
            nb::arg("intensity") = std::make_tuple(0.f, 0.f, 0.f), nb::arg("radiance") = std::make_tuple(0.f, 0.f, 0.f),
            nb::arg("irradiance") = std::make_tuple(0.f, 0.f, 0.f), nb::arg("radius") = 0.f, nb::arg("sphere") = false,
            nb::arg("spot_frame") = nb::none(), nb::arg("spot_cos_half") = -1.f, nb::arg("spot_smooth") = 0.f,
            nb::arg("spot_cosine") = false, nb::arg("half_angle") = 0.f, nb::arg("tangent_disk") = false,
            nb::arg("axis_u") = std::make_tuple(0.5f, 0.f, 0.f), nb::arg("axis_v") = std::make_tuple(0.f, 0.5f, 0.f),
            nb::arg("ellipse") = false, nb::arg("spread") = kPi,
            "Add a lamp (see core/src/lamp.h for the units): 'point' / 'spot' (position, intensity W/sr, radius, "
            "sphere, spot_frame, spot_cos_half, spot_smooth, spot_cosine), 'sun' (direction towards the sun, "
            "half_angle, irradiance or radiance, tangent_disk), 'area' (position, axis_u, axis_v half extents, "
            "direction of "
            "emission, radiance, ellipse, spread). Returns its index.")
        .def_prop_ro("num_lamps", &Scene::num_lamps)
        .def(
            "set_environment",
            [](Scene& s, nb::handle pixels, bool srgb, std::tuple<float, float, float> strength, nb::handle rotation,
               const std::string& filter) {
                Texture texture = read_texture(pixels, srgb, TextureWrap::Equirect, filter);
                Vec3 rows[3] = {{1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, {0.f, 0.f, 1.f}};
                if (!rotation.is_none()) {
                    const auto m = read_array<float>(rotation, "rotation", {3, 3}, "a float32 array of shape (3, 3)");
                    require_finite(m, 9, "rotation");
                    for (int r = 0; r < 3; ++r) rows[r] = {m[3 * r], m[3 * r + 1], m[3 * r + 2]};
                }
                const Color k = read_color(strength, "strength", false);
                std::shared_ptr<const EnvironmentMap> env;
                {
                    nb::gil_scoped_release release;  // building the sampling distribution reads every texel
                    env = std::make_shared<const EnvironmentMap>(std::move(texture), k, rows);
                }
                s.set_environment(std::move(env));
            },
            nb::arg("pixels"), nb::arg("srgb") = false, nb::arg("strength") = std::make_tuple(1.f, 1.f, 1.f),
            nb::arg("rotation") = nb::none(), nb::arg("filter") = "linear",
            "World radiance from an equirectangular image (rows bottom to top; see environment.h for the mapping) "
            "times strength; rotation (3x3, rows) takes world directions into the map's frame. Replaces the "
            "constant background; set_background() replaces it again.")
        .def(
            "set_background",
            [](Scene& s, std::tuple<float, float, float> rgb) {
                s.set_background(read_color(rgb, "background", false));
            },
            nb::arg("radiance"))
        .def("clear_shading", &Scene::clear_shading,
             "Forget materials, lamps, textures and the world but keep meshes and instances: the next render "
             "reuses the acceleration structure (add the new materials, lamps and world first).")
        .def_prop_ro("geometry_builds", &Scene::geometry_builds,
                     "How many times this scene built its acceleration structure.")
        .def_prop_ro("num_meshes", &Scene::num_meshes)
        .def_prop_ro("num_instances", &Scene::num_instances)
        .def_prop_ro("num_materials", &Scene::num_materials)
        .def(
            "commit",
            [](const Scene& s) {
                std::shared_ptr<const CompiledScene> c;
                {
                    nb::gil_scoped_release release;
                    c = s.compile();
                }
                return counts_dict(c->counts());
            },
            "Validate and build the acceleration structure now (renders do it on demand); returns counts.")
        .def(
            "intersect",
            [](const Scene& s, nb::handle origins, nb::handle directions, float tnear, float tfar) {
                const auto o = read_array<float>(origins, "origins", {-1, 3}, "a float32 array of shape (R, 3)");
                const auto d = read_array<float>(directions, "directions", {-1, 3}, "a float32 array of shape (R, 3)");
                if (o.size() != d.size()) throw nb::value_error("origins and directions differ in length");
                const size_t n = o.size() / 3;
                std::vector<float> t(n), u(n), v(n);
                std::vector<int64_t> tri(n), inst(n);
                {
                    nb::gil_scoped_release release;
                    auto c = s.compile();
                    for (size_t i = 0; i < n; ++i) {
                        RayHit h;
                        const bool hit = c->accel().intersect({o[3 * i], o[3 * i + 1], o[3 * i + 2]},
                                                              {d[3 * i], d[3 * i + 1], d[3 * i + 2]}, tnear, tfar, h);
                        t[i] = hit ? h.t : kInfinity;
                        u[i] = hit ? h.u : 0.f;
                        v[i] = hit ? h.v : 0.f;
                        tri[i] = hit ? int64_t(h.triangle) : -1;
                        inst[i] = hit ? int64_t(h.instance) : -1;
                    }
                }
                nb::dict r;
                r["t"] = to_numpy(std::move(t), {n});
                r["u"] = to_numpy(std::move(u), {n});
                r["v"] = to_numpy(std::move(v), {n});
                r["triangle"] = to_numpy(std::move(tri), {n});
                r["instance"] = to_numpy(std::move(inst), {n});
                return r;
            },
            nb::arg("origins"), nb::arg("directions"), nb::arg("tnear") = 0.f, nb::arg("tfar") = kInfinity,
            "Closest hits of rays (one per row); misses have t = inf and ids -1.");

    // ---- Camera ----
    nb::class_<Camera> camera(m, "Camera");
    def_enum(camera, "projection", &Camera::projection, kProjections);
    def_enum(camera, "sensor_fit", &Camera::sensor_fit, kSensorFits);
    camera.def(nb::init<>())
        .def_prop_rw(
            "matrix",
            [](const Camera& c) {
                std::vector<float> m(16, 0.f);
                for (int r = 0; r < 3; ++r)
                    for (int k = 0; k < 4; ++k) m[4 * r + k] = c.camera_to_world.m[r][k];
                m[15] = 1.f;
                return to_numpy(std::move(m), {4, 4});
            },
            [](Camera& c, nb::handle h) { c.camera_to_world = read_matrix(h, "matrix"); },
            "Camera-to-world 4x4 matrix (the camera looks down its local -Z, +Y up).")
        .def_rw("fov", &Camera::fov, "Field of view in radians across the sensor-fit axis.")
        .def_rw("ortho_scale", &Camera::ortho_scale)
        .def_rw("shift_x", &Camera::shift_x)
        .def_rw("shift_y", &Camera::shift_y)
        .def_rw("clip_start", &Camera::clip_start)
        .def_rw("clip_end", &Camera::clip_end)
        .def_rw("width", &Camera::width)
        .def_rw("height", &Camera::height)
        .def_prop_rw(
            "border",
            [](const Camera& c) { return std::make_tuple(c.border_x0, c.border_y0, c.border_x1, c.border_y1); },
            [](Camera& c, std::tuple<uint32_t, uint32_t, uint32_t, uint32_t> b) {
                std::tie(c.border_x0, c.border_y0, c.border_x1, c.border_y1) = b;
            },
            "Pixel rectangle (x0, y0, x1, y1), raster coordinates with y down, x1/y1 exclusive; "
            "(0, 0, 0, 0) renders the whole frame.");

    // ---- Settings ----
    nb::class_<RenderSettings> settings(m, "RenderSettings");
    def_enum(settings, "roulette", &RenderSettings::roulette, kRoulette);
    def_enum(settings, "pixel_filter", &RenderSettings::filter, kFilters);
    def_enum(settings, "cache_poison", &RenderSettings::cache_poison, kPoison,
             "Test hook: corrupt the radiance cache after each training pass (none, zero, scale, nan, inf).");
    settings.def(nb::init<>())
        .def_rw("samples", &RenderSettings::samples)
        .def_rw("seed", &RenderSettings::seed)
        .def_rw("threads", &RenderSettings::threads)
        .def_rw("max_depth", &RenderSettings::max_depth)
        .def_rw("rr_min_depth", &RenderSettings::rr_min_depth)
        .def_rw("filter_width", &RenderSettings::filter_width)
        .def_rw("transparent_background", &RenderSettings::transparent_background)
        .def_rw("record_rays", &RenderSettings::record_rays)
        .def_rw("time_limit", &RenderSettings::time_limit, "Seconds; 0 = no limit.")
        .def_rw("max_pass_samples", &RenderSettings::max_pass_samples,
                "Largest pass in samples per pixel (passes grow 1, 1, 2, 4, ... up to it).")
        .def_rw("window_width", &RenderSettings::window_width)
        .def_rw("cache_resolution", &RenderSettings::cache_resolution,
                "Radiance cache cells along the longest axis of the scene bounds.")
        .def_rw("cache_directions", &RenderSettings::cache_directions)
        .def_rw("cache_min_samples", &RenderSettings::cache_min_samples)
        .def_rw("cache_max_megabytes", &RenderSettings::cache_max_megabytes)
        .def_rw("cache_max_relative_error", &RenderSettings::cache_max_relative_error)
        .def_rw("training_fraction", &RenderSettings::training_fraction)
        .def_rw("min_survival", &RenderSettings::min_survival)
        .def_rw("max_split", &RenderSettings::max_split)
        .def_rw("max_tree_copies", &RenderSettings::max_tree_copies)
        .def_rw("pixel_estimate_radius", &RenderSettings::pixel_estimate_radius)
        .def_rw("pixel_estimate_floor", &RenderSettings::pixel_estimate_floor)
        .def_rw("min_indirect_share", &RenderSettings::min_indirect_share)
        .def_rw("cache_poison_scale", &RenderSettings::cache_poison_scale);

    nb::class_<TrainedAdjoint>(m, "TrainedAdjoint",
                               "What an adrrs render's training learned (radiance cache and pixel estimate), "
                               "for RenderSession(..., prior=...): reused when only the weight window changed.")
        .def_prop_ro("training_samples", [](const TrainedAdjoint& t) { return t.training_samples; })
        .def(
            "mismatch",
            [](const TrainedAdjoint& t, const Scene& scene, const Camera& camera, const RenderSettings& settings) {
                return t.mismatch(scene.compile().get(), camera, settings);
            },
            "Empty when this training serves a render of (scene, camera, settings); else why not.");

    // ---- Render session ----
    nb::class_<RenderSession>(m, "RenderSession")
        .def(
            "__init__",
            [](RenderSession* self, const Scene& scene, const Camera& camera, const RenderSettings& settings,
               std::shared_ptr<const TrainedAdjoint> prior) {
                std::shared_ptr<const CompiledScene> compiled;
                {
                    nb::gil_scoped_release release;
                    compiled = scene.compile();
                }
                new (self) RenderSession(std::move(compiled), camera, settings, std::move(prior));
            },
            nb::arg("scene"), nb::arg("camera"), nb::arg("settings"), nb::arg("prior") = nb::none(),
            "prior: a TrainedAdjoint from an earlier session's trained(); its cache is used and training skipped "
            "when the scene (the same Scene object, unchanged), camera and settings other than the weight "
            "window match, else it is ignored (stats()['skipped'] and prior_mismatch say why).")
        .def("trained", &RenderSession::trained,
             "This render's training once it ended (or the prior it reused); None before, outside adrrs mode, "
             "or when cancelled while training.")
        .def("start", &RenderSession::start)
        .def("cancel", &RenderSession::cancel)
        .def(
            "wait",
            [](RenderSession& s, std::optional<double> timeout) {
                nb::gil_scoped_release release;
                return s.wait(timeout ? *timeout : -1.0);
            },
            nb::arg("timeout") = nb::none(), "Block (GIL released) until done or timeout; True when finished.")
        .def_prop_ro("finished", &RenderSession::finished)
        .def_prop_ro("progress", &RenderSession::progress)
        .def(
            "image",
            [](const RenderSession& s) {
                const Film& f = s.film();
                std::vector<float> img(size_t(f.width()) * f.height() * 4);
                f.resolve(img.data());
                return to_numpy(std::move(img), {f.height(), f.width(), 4});
            },
            "Current mean RGBA as float32 (H, W, 4), rows top to bottom.")
        .def(
            "cache_image",
            [](const RenderSession& s) {
                const Film& f = s.film();
                std::vector<float> img(size_t(f.width()) * f.height() * 4);
                {
                    nb::gil_scoped_release release;
                    s.cache_image(img.data());
                }
                return to_numpy(std::move(img), {f.height(), f.width(), 4});
            },
            "Debug view (adrrs): cached L_r at each pixel's primary hit in RGB, 1 in alpha where reliable.")
        .def("sample_counts",
             [](const RenderSession& s) {
                 const Film& f = s.film();
                 std::vector<uint32_t> n(size_t(f.width()) * f.height());
                 f.sample_counts(n.data());
                 return to_numpy(std::move(n), {f.height(), f.width()});
             })
        .def("stats",
             [](const RenderSession& s) {
                 const RenderStats st = s.stats();
                 const PathCounters& c = st.counters;
                 nb::dict d;
                 d["samples_per_pixel"] = st.samples_per_pixel;
                 d["seconds"] = st.seconds;
                 d["rays_per_second"] = st.seconds > 0.0 ? double(c.rays) / st.seconds : 0.0;
                 d["threads"] = st.threads;
                 d["cancelled"] = st.cancelled;
                 d["time_limit_reached"] = st.time_limit_reached;
                 d["passes_done"] = st.passes_done;
                 d["training"] = st.training;
                 nb::dict a;
                 a["training_samples"] = st.training_samples;
                 a["training_seconds"] = st.training_seconds;
                 a["training_passes"] = st.training_passes;
                 a["cache_cells"] = st.cache_cells;
                 a["cache_bytes"] = st.cache_bytes;
                 a["cache_reliable_share"] = st.cache_reliable_share;
                 a["cache_levels"] = st.cache_levels;
                 a["cache_cells_dropped"] = st.cache_cells_dropped;
#define ADRRS_EXPORT_COUNTER(type, field, initial, combine, group, key) (group[0] ? a : d)[key] = c.field;
                 ADRRS_PATH_COUNTERS(ADRRS_EXPORT_COUNTER)
#undef ADRRS_EXPORT_COUNTER
                 d["adrrs"] = a;
                 nb::list skipped;
                 for (const std::string& why : s.skipped()) skipped.append(why);
                 d["skipped"] = skipped;
                 d["reused_training"] = s.reused_training();
                 d["prior_mismatch"] = s.prior_mismatch();
                 d["scene"] = counts_dict(s.scene().counts());
                 return d;
             })
        .def(
            "time_recorded_rays",
            [](const RenderSession& s, uint32_t threads) {
                const RayRecorder* r = s.recorder();
                if (!r) throw nb::value_error("this render did not record rays (set settings.record_rays)");
                if (!s.finished()) throw nb::value_error("wait for the render to finish first");
                nb::gil_scoped_release release;
                const size_t n = r->size();
                return std::make_tuple(n, time_raw_queries(s.scene().accel(), r->rays(), n, threads));
            },
            nb::arg("threads"), "Replay the recorded rays through Embree alone; returns (ray count, seconds).");
}
