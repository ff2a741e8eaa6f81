// Test hooks (adrrs_core._core.testing): the sampling routines, lamp hits, BSDFs and the weight window,
// called directly so the tests can check them against their densities and formulas.
#include "convert.h"

#include "../aperture.h"
#include "../efficiency_aware.h"
#include "../guiding_field.h"
#include "../image_statistics.h"
#include "../normal_map.h"
#include "../radiance_cache.h"
#include "../sample_sequence.h"
#include "../texture.h"
#include "../weight_window.h"

namespace adrrs::python {

namespace {
// The test hooks' BSDF: closures (add_material's dicts, no textures) at a surface with normal +z seen from wo.
Bsdf test_bsdf(nb::handle closures, std::tuple<float, float, float> wo, bool front,
               std::tuple<float, float, float> tangent) {
    std::vector<ClosureSpec> specs;
    size_t n = 0;
    for (nb::handle item : closures) specs.push_back(read_closure(item, n++));
    for (const ClosureSpec& c : specs) validate_closure(c, 0, 0);
    const std::vector<Texture> no_textures;
    const Vec3 w(std::get<0>(wo), std::get<1>(wo), std::get<2>(wo));
    const Vec3 z(0.f, 0.f, 1.f);
    ShadingNormals normals{z, z, z};
    normals.tangent = Vec3(std::get<0>(tangent), std::get<1>(tangent), std::get<2>(tangent));
    return Bsdf(specs, no_textures, 0.f, 0.f, normals, z, normalize(w), front);
}
}  // namespace

void bind_testing(nb::module_& m) {
    m.def(
        "camera_rays",
        [](Camera camera, nb::handle raster) {
            const auto p = read_array<float>(raster, "raster", {-1, 4}, "a float32 array of shape (N, 4)");
            camera.validate();
            const size_t n = p.size() / 4;
            std::vector<float> origins(3 * n), dirs(3 * n), range(2 * n), valid(n);
            for (size_t i = 0; i < n; ++i) {
                const CameraRay r = camera.generate_ray(p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3]);
                for (int a = 0; a < 3; ++a) origins[3 * i + a] = r.origin[a], dirs[3 * i + a] = r.dir[a];
                range[2 * i] = r.tnear, range[2 * i + 1] = r.tfar, valid[i] = r.valid ? 1.f : 0.f;
            }
            return nb::make_tuple(to_numpy(std::move(origins), {n, 3}), to_numpy(std::move(dirs), {n, 3}),
                                  to_numpy(std::move(range), {n, 2}), to_numpy(std::move(valid), {n}));
        },
        nb::arg("camera"), nb::arg("raster"),
        "Test hook: the camera's rays through raster points (x, y, lens u, lens v) per row: origins, unit "
        "directions, (tnear, tfar) and whether each ray exists (1) or not (0).");
    m.def(
        "eval_graph",
        [](const Scene& s, uint32_t graph, nb::handle points) {
            bool normals = false;
            if (nb::hasattr(points, "shape")) {
                const nb::object shape = nb::getattr(points, "shape");
                normals = nb::len(shape) == 2 && nb::cast<int64_t>(shape[1]) == 11;
            }
            const size_t width = normals ? 11 : 8;
            const auto p =
                read_array<float>(points, "points", {-1, int64_t(width)}, "a float32 array of shape (N, 8) or (N, 11)");
            auto c = s.compile();
            if (graph >= c->graphs().size()) throw nb::value_error("no such graph");
            const size_t n = p.size() / width;
            std::vector<float> out(3 * n);
            for (size_t i = 0; i < n; ++i) {
                const float* q = &p[width * i];
                ShadingPoint sp;
                sp.u = q[0], sp.v = q[1], sp.object = {q[2], q[3], q[4]}, sp.generated = {q[5], q[6], q[7]};
                if (normals) sp.object_normal = {q[8], q[9], q[10]};
                const Color r = c->graphs()[graph].eval(sp, c->textures());
                out[3 * i] = r.r, out[3 * i + 1] = r.g, out[3 * i + 2] = r.b;
            }
            return to_numpy(std::move(out), {n, 3});
        },
        nb::arg("scene"), nb::arg("graph"), nb::arg("points"),
        "A shader graph's value at points (u, v, object xyz, generated xyz[, object-space normal xyz]) per "
        "row; (N, 3).");
    m.def(
        "guiding_tree",
        [](nb::handle dirs, nb::handle energies, uint32_t refinements, float threshold, uint32_t max_depth,
           uint32_t samples, uint64_t seed, nb::handle query, bool stratified) {
            const auto d = read_array<float>(dirs, "dirs", {-1, 3}, "a float32 array of shape (N, 3)");
            const auto e = read_array<float>(energies, "energies", {-1}, "a float32 array of shape (N,)");
            const auto q = read_array<float>(query, "query", {-1, 3}, "a float32 array of shape (K, 3)");
            if (d.size() != 3 * e.size()) throw nb::value_error("dirs and energies differ in length");
            // Learn the records, then refine and learn them again `refinements` times (a training run's
            // passes on a fixed field).
            auto learn = [&](DirectionalTree& t) {
                for (size_t i = 0; i < e.size(); ++i)
                    t.record(normalize(Vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2])), e[i]);
            };
            // As the field does it: each learned tree is frozen, the next refined from it.
            DirectionalTree tree;
            learn(tree);
            tree.freeze();
            for (uint32_t r = 0; r < refinements; ++r) {
                DirectionalTree next = tree.refined(threshold, max_depth);
                learn(next);
                next.freeze();
                tree = std::move(next);
            }
            std::vector<float> out(3 * size_t(samples)), sample_pdf(samples), pdf_out(q.size() / 3);
            Rng rng(seed, 7);
            const GuideDistribution distribution = tree.distribution();
            for (uint32_t i = 0; distribution && i < samples; ++i) {
                float u, v;
                if (stratified) {  // the render's Sobol pairs: the first 2^m points are a (0, m, 2)-net
                    sobol::pair_point(sobol::reverse_bits(i), uint32_t(seed), 0, u, v);
                } else {
                    u = rng.uniform();
                    v = rng.uniform();
                }
                const Vec3 w = distribution.sample(u, v, sample_pdf[i]);
                out[3 * i] = w.x, out[3 * i + 1] = w.y, out[3 * i + 2] = w.z;
            }
            for (size_t i = 0; i < pdf_out.size(); ++i)
                pdf_out[i] = distribution.pdf(Vec3(q[3 * i], q[3 * i + 1], q[3 * i + 2]));
            nb::dict r;
            r["samples"] = to_numpy(std::move(out), {size_t(samples), 3});
            r["sample_pdf"] = to_numpy(std::move(sample_pdf), {size_t(samples)});
            r["pdf"] = to_numpy(std::move(pdf_out), {q.size() / 3});
            r["usable"] = tree.usable();
            r["nodes"] = tree.nodes();
            r["depth"] = tree.depth();
            return r;
        },
        nb::arg("dirs"), nb::arg("energies"), nb::arg("refinements") = 3, nb::arg("threshold") = 0.01f,
        nb::arg("max_depth") = 12, nb::arg("samples") = 0, nb::arg("seed") = 1, nb::arg("query") = nb::none(),
        nb::arg("stratified") = false,
        "Test hook: a guiding DirectionalTree learned from (direction, energy) records and refined: `samples` "
        "directions drawn from it (from independent points of the square, or `stratified`: the render's "
        "Sobol pairs) and its solid-angle pdf at the `query` directions.");
    m.def(
        "guiding_square",
        [](nb::handle dirs) {
            const auto d = read_array<float>(dirs, "dirs", {-1, 3}, "a float32 array of shape (N, 3)");
            std::vector<float> u(d.size() / 3), v(d.size() / 3);
            for (size_t i = 0; i < u.size(); ++i)
                direction_to_square(Vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]), u[i], v[i]);
            return nb::make_tuple(to_numpy(std::move(u), {d.size() / 3}), to_numpy(std::move(v), {d.size() / 3}));
        },
        nb::arg("dirs"), "Test hook: the guiding's equal-area square coordinates (u, v) of unit directions.");
    m.def(
        "valid_shading_normal",
        [](std::tuple<float, float, float> ng, std::tuple<float, float, float> wo, std::tuple<float, float, float> n,
           bool legacy) {
            auto v = [](std::tuple<float, float, float> t) {
                return Vec3(std::get<0>(t), std::get<1>(t), std::get<2>(t));
            };
            const Vec3 r = valid_shading_normal(normalize(v(ng)), normalize(v(wo)), normalize(v(n)), legacy);
            return std::make_tuple(r.x, r.y, r.z);
        },
        nb::arg("ng"), nb::arg("wo"), nb::arg("n"), nb::arg("legacy") = false,
        "Test hook: the shading normal n bent towards ng until wo's mirror direction rises above the surface.");
    m.def(
        "texture_gradient",
        [](nb::handle pixels, bool srgb, const std::string& wrap, const std::string& filter, float u, float v) {
            const Texture texture = read_texture(pixels, srgb, parse_enum(wrap, "wrap", kTextureWraps), filter);
            Color d_du, d_dv;
            const Color c = texture.lookup_gradient(u, v, d_du, d_dv);
            auto rgb = [](Color x) { return std::make_tuple(x.r, x.g, x.b); };
            return std::make_tuple(rgb(c), rgb(d_du), rgb(d_dv));
        },
        nb::arg("pixels"), nb::arg("srgb"), nb::arg("wrap") = "repeat", nb::arg("filter") = "linear", nb::arg("u"),
        nb::arg("v"), "Test hook: a texture's colour at (u, v) and its derivatives along u and v (bump maps').");
    m.def(
        "sample_aperture",
        [](uint32_t blades, float rotation, nb::handle u) {
            const auto uv = read_array<float>(u, "u", {-1, 2}, "a float32 array of shape (K, 2)");
            std::vector<float> out(uv.size());
            for (size_t i = 0; i < uv.size() / 2; ++i) {
                const AperturePoint p = sample_aperture(blades, rotation, uv[2 * i], uv[2 * i + 1]);
                out[2 * i] = p.x, out[2 * i + 1] = p.y;
            }
            return to_numpy(std::move(out), {uv.size() / 2, 2});
        },
        nb::arg("blades"), nb::arg("rotation"), nb::arg("u"),
        "Test hook: points on the unit aperture (disc for blades < 3, else the turned regular polygon) for "
        "uniform numbers u in [0, 1)^2.");
    m.def(
        "sample_sequence",
        [](const std::string& pattern, uint64_t seed, uint64_t pixel, uint64_t first, uint32_t count,
           uint32_t vertices) {
            if (count > (1u << 24) || vertices > 64) throw nb::value_error("sample_sequence: too many numbers");
            const SamplePattern p = parse_enum(pattern, "pattern", kSamplePatterns);
            const size_t dims = 2 * (kCameraPairs + size_t(vertices) * kVertexPairs);
            std::vector<float> out(size_t(count) * dims);
            for (uint32_t i = 0; i < count; ++i) {
                Sampler sampler(p, seed, pixel, first + i);
                float* row = out.data() + size_t(i) * dims;
                for (uint32_t c = 0; c < kCameraPairs; ++c) sampler.camera(CameraPair(c), row[2 * c], row[2 * c + 1]);
                for (uint32_t v = 0; v < vertices; ++v) {
                    sampler.begin_vertex(v);
                    float* block = row + 2 * (kCameraPairs + size_t(v) * kVertexPairs);
                    for (uint32_t k = 0; k < kVertexPairs; ++k)
                        sampler.vertex(VertexPair(k), block[2 * k], block[2 * k + 1]);
                }
            }
            return to_numpy(std::move(out), {size_t(count), dims});
        },
        nb::arg("pattern"), nb::arg("seed"), nb::arg("pixel"), nb::arg("first"), nb::arg("count"), nb::arg("vertices"),
        "Test hook: the 2-D numbers camera samples first .. first + count - 1 of a pixel draw, one row per "
        "sample: the camera's pairs (pixel, lens), then each vertex's (light point, BSDF direction), as a path "
        "of that many vertices reads them.");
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
        [](nb::handle closures, std::tuple<float, float, float> wo, nb::handle u, bool front,
           std::tuple<float, float, float> tangent) {
            const Bsdf bsdf = test_bsdf(closures, wo, front, tangent);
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
        nb::arg("tangent") = std::make_tuple(1.f, 0.f, 0.f),
        "Test hook: a BSDF of `closures` (add_material's dicts, no textures) at a surface with normal +z and "
        "tangent `tangent` (what anisotropic closures align with) seen from wo; samples for uniform triples u: wi, "
        "weight (f cos / pdf), pdf, delta, transmitted, and eval() at wi (f_eval = f cos, pdf_eval).");
    m.def(
        "bsdf_eval",
        [](nb::handle closures, std::tuple<float, float, float> wo, nb::handle wi, bool front,
           std::tuple<float, float, float> tangent) {
            const Bsdf bsdf = test_bsdf(closures, wo, front, tangent);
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
        nb::arg("tangent") = std::make_tuple(1.f, 0.f, 0.f),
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
    m.def(
        "ears_decision",
        [](std::tuple<float, float, float> nu, float pixel, std::tuple<float, float, float> moment_per_cost,
           std::tuple<float, float, float> variance_per_cost, float image_factor, float min_survival, float max_split) {
            auto color = [](const std::tuple<float, float, float>& t) {
                return Color(std::get<0>(t), std::get<1>(t), std::get<2>(t));
            };
            RadianceCache::Efficiency e;
            e.moment_per_cost = color(moment_per_cost);
            e.variance_per_cost = color(variance_per_cost);
            e.reliable = true;
            const WindowDecision d =
                EfficiencyAwareRule{min_survival, max_split}.decide(color(nu), pixel, e, image_factor);
            const char* kind = d.kind == WindowDecision::Kind::Split      ? "split"
                               : d.kind == WindowDecision::Kind::Roulette ? "roulette"
                                                                          : "pass";
            return std::make_tuple(std::string(kind), d.factor, d.capped);
        },
        nb::arg("nu"), nb::arg("pixel"), nb::arg("moment_per_cost"), nb::arg("variance_per_cost"),
        nb::arg("image_factor"), nb::arg("min_survival"), nb::arg("max_split"),
        "Test hook: EARS's splitting factor (kind, q, capped) from a path weight, the pixel estimate, a cell's "
        "second moment and variance per unit cost and the image factor.");
    m.def(
        "radiance_cache_lookup",
        [](nb::handle points, nb::handle values, nb::handle costs, nb::handle queries, float extent,
           uint32_t resolution, uint32_t min_samples, float max_relative_error, uint32_t directional_bins,
           nb::handle directions, nb::handle query_directions, nb::handle directional, nb::handle query_directional) {
            const auto p = read_array<float>(points, "points", {-1, 3}, "a float32 array of shape (N, 3)");
            const auto v = read_array<float>(values, "values", {-1, 3}, "a float32 array of shape (N, 3)");
            const auto c = read_array<float>(costs, "costs", {-1}, "a float32 array of shape (N,)");
            const auto q = read_array<float>(queries, "queries", {-1, 3}, "a float32 array of shape (K, 3)");
            if (p.size() != v.size() || v.size() != 3 * c.size()) throw nb::value_error("arrays differ in length");
            if (!(extent > 0.f) || resolution < 1) throw nb::value_error("extent and resolution must be positive");
            // Optional per-point directions towards the previous vertex and directional flags; by default
            // straight up, directional.
            auto optional = [](nb::handle a, const char* name, size_t n, size_t width) {
                std::vector<float> out;
                if (a.is_none()) return out;
                out = width == 3 ? read_array<float>(a, name, {-1, 3}, "a float32 array of shape (N, 3)")
                                 : read_array<float>(a, name, {-1}, "a float32 array of shape (N,)");
                if (out.size() != n * width) throw nb::value_error((std::string(name) + " differs in length").c_str());
                return out;
            };
            const size_t n_records = c.size(), n_queries = q.size() / 3;
            const auto dir = optional(directions, "directions", n_records, 3);
            const auto query_dir = optional(query_directions, "query_directions", n_queries, 3);
            const auto flag = optional(directional, "directional", n_records, 1);
            const auto query_flag = optional(query_directional, "query_directional", n_queries, 1);
            Bounds bounds;
            bounds.extend(Vec3(0.f, 0.f, 0.f));
            bounds.extend(Vec3(extent, extent, extent));
            CacheSettings settings;
            settings.resolution = resolution;
            settings.min_samples = min_samples;
            settings.max_relative_error = max_relative_error;
            settings.directional_bins = directional_bins;
            RadianceCache cache(bounds, settings);
            // Every record and query on a floor facing up.
            const Vec3 up(0.f, 0.f, 1.f);
            auto at = [&](const std::vector<float>& a, const std::vector<float>& dirs, const std::vector<float>& flags,
                          size_t i) {
                const Vec3 towards = dirs.empty() ? up : normalize(Vec3(dirs[3 * i], dirs[3 * i + 1], dirs[3 * i + 2]));
                return cache.point(Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]), up, towards,
                                   flags.empty() || flags[i] != 0.f);
            };
            std::vector<CacheRecord> records(c.size());
            for (size_t i = 0; i < c.size(); ++i)
                records[i] = {at(p, dir, flag, i), Color(v[3 * i], v[3 * i + 1], v[3 * i + 2]), c[i]};
            cache.add(records);
            cache.freeze();
            const size_t k = q.size() / 3;
            std::vector<float> mean(3 * k), moment(3 * k);
            std::vector<uint8_t> reliable(k), efficiency_reliable(k);
            std::vector<int32_t> level(k), efficiency_level(k);
            // ADRRS's lookup, which reads the slot alone, must agree with the full one in what it returns.
            std::vector<uint8_t> mean_only_agrees(k);
            for (size_t i = 0; i < k; ++i) {
                const RadianceCache::Estimate e = cache.lookup(at(q, query_dir, query_flag, i));
                const RadianceCache::Estimate m = cache.lookup_mean(at(q, query_dir, query_flag, i));
                mean_only_agrees[i] = m.mean.r == e.mean.r && m.mean.g == e.mean.g && m.mean.b == e.mean.b &&
                                      m.reliable == e.reliable && m.level == e.level && !m.efficiency.reliable;
                for (int ch = 0; ch < 3; ++ch) {
                    mean[3 * i + ch] = e.mean[ch];
                    moment[3 * i + ch] = e.efficiency.moment_per_cost[ch];
                }
                reliable[i] = e.reliable;
                level[i] = e.level;
                efficiency_reliable[i] = e.efficiency.reliable;
                efficiency_level[i] = e.efficiency.level;
            }
            nb::dict r;
            r["mean"] = to_numpy(std::move(mean), {k, 3});
            r["reliable"] = to_numpy(std::move(reliable), {k});
            r["level"] = to_numpy(std::move(level), {k});
            r["moment_per_cost"] = to_numpy(std::move(moment), {k, 3});
            r["efficiency_reliable"] = to_numpy(std::move(efficiency_reliable), {k});
            r["efficiency_level"] = to_numpy(std::move(efficiency_level), {k});
            r["mean_only_agrees"] = to_numpy(std::move(mean_only_agrees), {k});
            return r;
        },
        nb::arg("points"), nb::arg("values"), nb::arg("costs"), nb::arg("queries"), nb::arg("extent"),
        nb::arg("resolution"), nb::arg("min_samples") = 16, nb::arg("max_relative_error") = 0.3f,
        nb::arg("directional_bins") = 1, nb::arg("directions") = nb::none(), nb::arg("query_directions") = nb::none(),
        nb::arg("directional") = nb::none(), nb::arg("query_directional") = nb::none(),
        "Test hook: a radiance cache over the cube [0, extent]^3 trained on records (point, RGB value, cost) "
        "on an upward floor, then looked up at `queries`: the ADRRS mean and EARS's efficiency, each with the "
        "level (0 finest) that answered and whether it is reliable; `mean_only_agrees`: ADRRS's lookup (the "
        "mean alone) gave the same mean, reliability and level. Optional: `directional_bins` (K*K), per record "
        "and query the direction towards the previous vertex (default up) and whether the surface is "
        "directional (non-zero, the default) or diffuse (0: the cell's shared bin).");
    m.def(
        "image_statistics",
        [](nb::handle pixels, nb::handle values, nb::handle costs, nb::handle estimate) {
            const auto p = read_array<int64_t>(pixels, "pixels", {-1}, "an int64 array of shape (N,)");
            const auto v = read_array<double>(values, "values", {-1}, "a float64 array of shape (N,)");
            const auto c = read_array<double>(costs, "costs", {-1}, "a float64 array of shape (N,)");
            const auto e = read_array<float>(estimate, "estimate", {-1}, "a float32 array of shape (P,)");
            if (p.size() != v.size() || v.size() != c.size()) throw nb::value_error("arrays differ in length");
            ImageStatistics stats;
            stats.begin(e.size());
            for (size_t i = 0; i < p.size(); ++i) {
                if (p[i] < 0 || size_t(p[i]) >= e.size()) throw nb::value_error("pixel index out of range");
                stats.add(size_t(p[i]), v[i], c[i]);
            }
            stats.summarize(e);
            nb::dict r;
            r["valid"] = stats.valid();
            r["relative_variance"] = stats.relative_variance();
            r["cost"] = stats.cost();
            r["ears_factor"] = stats.ears_factor();
            return r;
        },
        nb::arg("pixels"), nb::arg("values"), nb::arg("costs"), nb::arg("estimate"),
        "Test hook: EARS's image statistics of samples (pixel index, mean RGB, cost) summarised against a "
        "pixel estimate: relative variance and cost per sample without the worst pixels, and the factor.");
}

}  // namespace adrrs::python
