#include "bsdf.h"

#include <array>
#include <atomic>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "microfacet.h"
#include "microfiber_sheen.h"
#include "sampling.h"
#include "texture.h"

namespace adrrs {

namespace {
bool finite_color(Color c) { return c.is_finite() && c.r >= 0.f && c.g >= 0.f && c.b >= 0.f; }
float clamp01(float x) { return std::clamp(x, 0.f, 1.f); }
Color clamp01(Color c) { return {clamp01(c.r), clamp01(c.g), clamp01(c.b)}; }
Color lerp(Color a, Color b, float t) { return a * (1.f - t) + b * t; }
Color csqrt(Color c) { return {std::sqrt(c.r), std::sqrt(c.g), std::sqrt(c.b)}; }
Color cmin(Color c, float m) { return {std::min(c.r, m), std::min(c.g, m), std::min(c.b, m)}; }

// Schlick's (1 - u)^5 with u clamped to [0, 1] (Disney's sheen weight).
float schlick_weight(float u) {
    const float m = clamp01(1.f - u), m2 = m * m;
    return m2 * m2 * m;
}

float f0_of(float eta) {
    const float r = (eta - 1.f) / (eta + 1.f);
    return r * r;
}

// The directional albedo of Fujii's Oren-Nayar lobe is A pi + B G(cos) (Portsmouth et al. 2025), with
// G in closed form (its series near grazing, where tan blows up).
float oren_nayar_g(float cos_theta) {
    if (cos_theta < 1e-6f) return (0.5f * kPi - 2.f / 3.f) - cos_theta;
    const float sin_theta = std::sqrt(std::max(0.f, 1.f - cos_theta * cos_theta));
    const float theta = std::acos(std::clamp(cos_theta, -1.f, 1.f));
    return sin_theta * (theta - 2.f / 3.f - sin_theta * cos_theta) +
           2.f / 3.f * (sin_theta / cos_theta) * (1.f - sin_theta * sin_theta * sin_theta);
}

// The Schlick remap of the exact Fresnel: 0 at normal incidence, 1 at grazing / total internal reflection.
float schlick_remap(float cos_h, float eta) {
    const float f0 = f0_of(eta);
    return f0 < 1.f ? clamp01((fresnel_dielectric(cos_h, eta) - f0) / (1.f - f0)) : 1.f;
}

// Multiscatter GGX (Kulla-Conty style, as Blender 4): a lobe is scaled by 1 / E(mu) so that a white lobe
// keeps all energy, and darkened by E + F_ms (1 - E), F_ms the average Fresnel after many bounces.
Color multiscatter_factor(float e, float e_avg, Color f_ss) {
    e = std::max(e, 1e-4f);
    auto channel = [&](float f) {
        const float f_ms = f * e_avg / std::max(1e-6f, 1.f - f * (1.f - e_avg));
        return (e + f_ms * (1.f - e)) / e;
    };
    return {channel(f_ss.r), channel(f_ss.g), channel(f_ss.b)};
}

// Average Fresnel of a dielectric interface over the hemisphere (cosine weighted): published rational fits.
float fresnel_dielectric_average(float eta) {
    if (eta < 1.f) return 0.997118f + eta * (0.1014f - eta * (0.965241f + eta * 0.130607f));
    return (eta - 1.f) / (4.08567f + 1.00071f * eta);
}
}  // namespace

void validate_closure(const ClosureSpec& c, size_t num_textures, size_t num_graphs) {
    auto fail = [](const std::string& what) { throw std::invalid_argument("closure: " + what); };
    if (!finite_color(c.weight)) fail("weight must be finite and non-negative");
    if (!finite_color(c.color)) fail("color must be finite and non-negative");
    if (!finite_color(c.specular_tint)) fail("specular_tint must be finite and non-negative");
    if (!finite_color(c.coat_tint)) fail("coat_tint must be finite and non-negative");
    if (!finite_color(c.sheen_color)) fail("sheen_color must be finite and non-negative");
    for (float x : {c.roughness, c.ior, c.metallic, c.specular_level, c.transmission, c.coat, c.coat_roughness,
                    c.coat_ior, c.diffuse_roughness, c.sheen, c.sheen_tint, c.sheen_roughness, c.anisotropic_rotation})
        if (!std::isfinite(x))
            fail(
                "roughness, ior, metallic, specular_level, transmission, diffuse_roughness, anisotropic_rotation, the "
                "coat's and the sheen's parameters must be finite");
    if (!(c.ior > 0.f)) fail("ior must be positive");
    // Blender's extremes: Glossy's anisotropy 0.99 gives 0.01 (or 100), Principled's 1 gives 1 / sqrt(0.1).
    if (!(c.anisotropy_ratio >= 1e-3f && c.anisotropy_ratio <= 1e3f)) fail("anisotropy_ratio must be in [0.001, 1000]");
    for (int32_t t : {c.color_texture, c.roughness_texture})
        if (t < -1 || (t >= 0 && size_t(t) >= num_textures))
            fail("uses texture " + std::to_string(t) + " but the scene has " + std::to_string(num_textures) +
                 " textures");
    for (int32_t g : {c.color_graph, c.roughness_graph})
        if (g < -1 || (g >= 0 && size_t(g) >= num_graphs))
            fail("uses shader graph " + std::to_string(g) + " but the scene has " + std::to_string(num_graphs) +
                 " graphs");
}

namespace {
bool same(Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
}  // namespace

Bsdf::Bsdf(const std::vector<ClosureSpec>& closures, const std::vector<Texture>& textures, float u, float v,
           const ShadingNormals& normals, Vec3 ng, Vec3 wo_world, bool front, float alpha, const GraphInputs* graphs)
    : frame_(normals.diffuse),
      ng_local_(frame_.to_local(ng)),
      wo_(frame_.to_local(wo_world)),
      tangent_(normals.tangent) {
    two_frames_ = !same(normals.specular, normals.diffuse);
    mapped_ = two_frames_ || !same(normals.smooth, normals.diffuse);
    if (mapped_) {
        static_assert(std::is_trivially_destructible<Mapped>::value, "Mapped lives in raw storage");
        const Frame specular(normals.specular);
        new (mapped_bytes_) Mapped{specular,
                                   specular.to_local(ng),
                                   specular.to_local(wo_world),
                                   frame_.to_local(normals.smooth),
                                   specular.to_local(normals.smooth),
                                   !same(normals.smooth, normals.diffuse),
                                   !same(normals.smooth, normals.specular),
                                   normals.legacy};
    }
    // What depends on the view at construction (energy compensation, layering) is the specular lobes'.
    const float mu = clamp01(two_frames_ ? mapped().specular_wo.z : wo_.z);
    for (const ClosureSpec& c : closures) {
        const Color weight = c.weight_at(alpha);
        if (weight.is_black() || c.type == ClosureType::Transparent) continue;
        separable_ = c.separable_shadowing;
        anisotropy_ratio_ = c.anisotropy_ratio;
        anisotropic_rotation_ = c.anisotropic_rotation;
        Color base = c.color;
        if (c.color_texture >= 0) base *= textures[size_t(c.color_texture)].lookup(u, v);
        float roughness = c.roughness;
        if (c.roughness_texture >= 0) roughness = luminance(textures[size_t(c.roughness_texture)].lookup(u, v));
        if (graphs && c.color_graph >= 0) {
            const Color g = graphs->eval(c.color_graph);
            for (int k = 0; k < 3; ++k) base[k] = std::isfinite(g[k]) ? std::max(g[k], 0.f) : 0.f;
        }
        if (graphs && c.roughness_graph >= 0) roughness = graphs->eval(c.roughness_graph).r;
        roughness = clamp01(std::isfinite(roughness) ? roughness : 0.f);
        const float alpha = roughness * roughness;
        const bool delta = alpha < kDeltaAlpha;
        const bool compensate = c.energy_compensation && !delta;
        Lobe l;
        l.alpha = alpha;
        l.delta = delta;
        l.beckmann = c.beckmann && (c.type == ClosureType::Glossy || c.type == ClosureType::Glass);
        switch (c.type) {
            case ClosureType::Diffuse:
                add_diffuse(c, weight, base, wo_.z);
                break;
            case ClosureType::Glossy:  // F = 1: the colour is the reflectance
                l.kind = LobeKind::Reflection;
                l.weight = weight * base;
                make_anisotropic(l);
                if (compensate)
                    l.weight *= multiscatter_factor(ggx_albedo(roughness, mu), ggx_average_albedo(roughness), base);
                add(l, Color(1.f));
                break;
            case ClosureType::Glass: {  // colour tints reflection and refraction alike
                l.kind = LobeKind::Glass;
                l.fresnel = FresnelKind::Dielectric;
                const float ior = std::max(c.ior, 1e-5f);
                l.eta = front ? ior : 1.f / ior;
                l.weight = weight * base;
                if (compensate)
                    l.weight *= multiscatter_factor(ggx_glass_albedo(roughness, mu, l.eta),
                                                    ggx_glass_average_albedo(roughness, l.eta), base);
                add(l, Color(1.f));
                break;
            }
            case ClosureType::Principled:
                expand_principled(c, weight, base, roughness, mu, front);
                break;
            case ClosureType::PrincipledV1:
                expand_principled_v1(c, weight, base, roughness, mu, front);
                break;
            case ClosureType::Sheen:
                add_microfiber_sheen(weight * base, roughness);
                break;
            case ClosureType::Velvet: {
                Lobe v;
                v.kind = LobeKind::Velvet;
                v.weight = weight * base;
                v.alpha = std::max(roughness, 0.01f);
                add(v, Color(1.f));  // its albedo is not known here: picked by its weight
                break;
            }
            case ClosureType::Translucent: {
                Lobe t;
                t.kind = LobeKind::Translucent;
                t.weight = weight * base;
                add(t, Color(1.f));
                break;
            }
            case ClosureType::Transparent:  // skipped above
                break;
        }
    }
    for (int i = 0; i < n_; ++i) total_sample_weight_ += lobes()[i].sample_weight;
}

void Bsdf::add(const Lobe& lobe, Color albedo) {
    if (n_ == kMaxLobes || lobe.weight.is_black()) return;
    Lobe l = lobe;
    if (!l.anisotropic) l.alpha_y = l.alpha;
    l.separable = separable_;
    l.specular_frame = two_frames_ && (l.kind == LobeKind::Reflection || l.kind == LobeKind::Glass);
    l.sample_weight = std::fabs(l.weight.mean()) * albedo.mean();
    if (!(l.sample_weight > 1e-7f) || !std::isfinite(l.sample_weight)) return;
    static_assert(std::is_trivially_copyable<Lobe>::value && std::is_trivially_destructible<Lobe>::value,
                  "lobes live in raw storage");
    new (&lobes()[n_++]) Lobe(l);
    if (!l.delta) ++non_delta_;
    albedo_ += l.weight * albedo;
}

// As Cycles: the tangent projected onto the lobe's plane and turned about its normal; since alpha_x alpha_y
// keeps alpha^2, delta lobes, energy compensation and the layering (which read alpha) stay as they are.
void Bsdf::make_anisotropic(Lobe& l) const {
    if (anisotropy_ratio_ == 1.f || l.delta) return;
    const Frame& frame = two_frames_ ? mapped().specular_frame : frame_;  // a reflection lobe's frame (add())
    const Vec3 t = frame.to_local(tangent_);
    const float len = std::sqrt(t.x * t.x + t.y * t.y);
    if (!(len > 1e-12f) || !std::isfinite(len)) return;  // no tangent here: isotropic
    const float angle = 2.f * kPi * anisotropic_rotation_;
    const float c = t.x / len, s = t.y / len, cr = std::cos(angle), sr = std::sin(angle);
    l.tangent_cos = c * cr - s * sr;
    l.tangent_sin = c * sr + s * cr;
    l.alpha_y = l.alpha / anisotropy_ratio_;
    l.alpha *= anisotropy_ratio_;
    l.anisotropic = true;
}

// Blender 4's Principled BSDF (without subsurface): a sheen over a coat over a metal lobe blended by
// `metallic`, then glass blended by `transmission`, then a dielectric specular layer over a Lambertian
// base. Each layer passes on what it does not reflect: weight x (1 - max over RGB of the layer's
// reflectance estimate at mu).
void Bsdf::expand_principled(const ClosureSpec& c, Color weight, Color base, float roughness, float mu, bool front) {
    const float alpha = roughness * roughness;
    const bool delta = alpha < kDeltaAlpha;
    const bool compensate = c.energy_compensation && !delta;
    const float metallic = clamp01(c.metallic), transmission = clamp01(c.transmission);
    const Color clamped_base = cmin(base, 1.f);
    const float ior = std::max(c.ior, 1e-5f);
    Color w = weight;
    if (c.sheen > 0.f) {
        const Color tint = c.sheen_color * std::max(c.sheen, 0.f);
        const float albedo = add_microfiber_sheen(w * tint, c.sheen_roughness);
        w = w * clamp01(1.f - (tint * albedo).max_component());
    }
    if (c.coat > 0.f) w = add_coat(c, w, mu);
    if (w.is_black()) return;

    if (metallic > 0.f) {
        Lobe l;
        l.kind = LobeKind::Reflection;
        l.fresnel = FresnelKind::F82;
        l.weight = w * metallic;
        l.f0 = clamped_base;
        l.f82 = cmin(c.specular_tint, 1.f);
        l.alpha = alpha;
        l.delta = delta;
        make_anisotropic(l);
        if (compensate) {
            // Average of the F82 Fresnel over the hemisphere, in closed form.
            const Color b = fresnel_f82(1.f / 7.f, l.f0, Color(1.f)) * (7.f / std::pow(6.f / 7.f, 6.f));
            const Color tint_term = Color(1.f - l.f82.r, 1.f - l.f82.g, 1.f - l.f82.b);
            const Color f_ss = lerp(l.f0, Color(1.f), 1.f / 21.f) + (b * tint_term) * (-1.f / 126.f);
            l.weight *= multiscatter_factor(ggx_albedo(roughness, mu), ggx_average_albedo(roughness), f_ss);
        }
        add(l, fresnel_f82(mu, l.f0, l.f82));
        w = w * (1.f - metallic);
    }
    if (w.is_black()) return;

    if (transmission > 0.f) {
        Lobe l;
        l.kind = LobeKind::Glass;
        l.fresnel = FresnelKind::Schlick;
        l.eta = front ? ior : 1.f / ior;
        l.f0 = clamp01(c.specular_tint * f0_of(ior));
        l.transmit_tint = csqrt(clamped_base);
        l.weight = w * transmission;
        l.alpha = alpha;
        l.delta = delta;
        if (compensate)
            l.weight *= multiscatter_factor(ggx_glass_albedo(roughness, mu, l.eta),
                                            ggx_glass_average_albedo(roughness, l.eta), l.transmit_tint);
        add(l, Color(1.f));
        w = w * (1.f - transmission);
    }
    if (w.is_black()) return;

    // "Specular IOR Level" scales F0 by 2 x level (0.5 keeps the IOR); the layer's eta follows from it.
    // An opaque layer has no inside, so its eta is the same from both sides.
    const float f0 = std::min(f0_of(ior) * 2.f * std::max(0.f, c.specular_level), 0.99f);
    float eta_spec = (1.f + std::sqrt(f0)) / (1.f - std::sqrt(f0));
    if (ior < 1.f) eta_spec = 1.f / eta_spec;
    Color diffuse_weight = w;
    if (std::fabs(eta_spec - 1.f) > 1e-6f) {
        Lobe l;
        l.kind = LobeKind::Reflection;
        l.fresnel = FresnelKind::Schlick;
        l.eta = eta_spec;
        l.f0 = clamp01(c.specular_tint * f0);
        l.weight = w;
        l.alpha = alpha;
        l.delta = delta;
        make_anisotropic(l);
        const float s = delta ? schlick_remap(mu, eta_spec) : ggx_schlick_remap_mean(roughness, mu, eta_spec);
        const Color reflectance = lerp(l.f0, Color(1.f), s);
        Color darkening(1.f);
        if (compensate) {
            const float e = ggx_albedo(roughness, mu), e_avg = ggx_average_albedo(roughness);
            const float s_avg = clamp01((fresnel_dielectric_average(eta_spec) - f0) / (1.f - f0));
            const Color factor = multiscatter_factor(e, e_avg, lerp(l.f0, Color(1.f), s_avg));
            l.weight *= factor;
            darkening = factor * e;  // E + F_ms (1 - E): the layer's albedo without the 1/E renormalisation
        }
        add(l, reflectance);
        const Color k = darkening * reflectance;
        diffuse_weight = w * clamp01(1.f - k.max_component());
    }
    add_diffuse(c, diffuse_weight, base, wo_.z);
}

float Bsdf::add_microfiber_sheen(Color tint, float roughness) {
    const MicrofiberSheenLtc ltc = microfiber_sheen_ltc(wo_.z, roughness);
    if (!ltc.reflects()) return 0.f;
    Lobe l;
    l.kind = LobeKind::Microfiber;
    l.weight = tint * ltc.albedo;
    l.alpha = ltc.a;
    l.eta = ltc.b;
    const float len = std::sqrt(wo_.x * wo_.x + wo_.y * wo_.y);
    if (len > 1e-7f) {  // seen head-on any tangent will do: the lobe is then symmetric
        l.tangent_cos = wo_.x / len;
        l.tangent_sin = wo_.y / len;
    }
    add(l, Color(1.f));
    return ltc.albedo;
}

void Bsdf::add_diffuse(const ClosureSpec& c, Color weight, Color base, float wo_z) {
    Lobe d;
    d.weight = weight * base;
    const float sigma = clamp01(c.diffuse_roughness);
    if (sigma >= 1e-5f) {  // Cycles' threshold for "almost zero"
        d.kind = LobeKind::OrenNayar;
        d.alpha = 1.f / (kPi + sigma * (0.5f * kPi - 2.f / 3.f));
        d.eta = sigma * d.alpha;
        if (c.oren_nayar_multiscatter) {
            // What single scattering loses, given back as Portsmouth et al. do (E: the directional
            // albedo of the single-scattering part, E_avg its mean), for an albedo of the base colour.
            const float a = d.alpha, b = d.eta;
            const float e_avg = a * kPi + (2.f * kPi - 5.6f) / 3.f * b;
            const float e_o = a * kPi + b * oren_nayar_g(std::max(wo_z, 0.f));
            const Color albedo = clamp01(base);
            for (int ch = 0; ch < 3; ++ch)
                d.f0[ch] = kInvPi * albedo[ch] * albedo[ch] * (e_avg / (1.f - e_avg)) /
                           (1.f - albedo[ch] * (1.f - e_avg)) * (1.f - e_o);
        }
    }
    add(d, Color(1.f));
}

// The Principled coat, as Blender 4+ has it: GGX reflection with the exact dielectric Fresnel at the
// coat's IOR, always energy compensated (Multiscatter GGX), weighted by `coat`; below it `weight` keeps
// what the coat does not reflect and is tinted by coat_tint ^ (1 / cos of the view refracted into the
// coat), blended with 1 by `coat`. Its normal is the specular lobes' (mu: wo's cosine with it).
Color Bsdf::add_coat(const ClosureSpec& c, Color weight, float mu) {
    const float coat = std::max(c.coat, 0.f), roughness = clamp01(c.coat_roughness);
    const float eta = std::max(c.coat_ior, 1.f);
    Lobe l;
    l.kind = LobeKind::Reflection;
    l.fresnel = FresnelKind::Dielectric;
    l.eta = eta;
    l.alpha = roughness * roughness;
    l.delta = l.alpha < kDeltaAlpha;
    l.weight = weight * coat;
    float s = l.delta ? schlick_remap(mu, eta) : ggx_schlick_remap_mean(roughness, mu, eta);
    const float reflectance = f0_of(eta) + (1.f - f0_of(eta)) * s;
    Color albedo = Color(reflectance);
    if (!l.delta) {
        const float e = ggx_albedo(roughness, mu);
        const Color factor =
            multiscatter_factor(e, ggx_average_albedo(roughness), Color(fresnel_dielectric_average(eta)));
        l.weight *= factor;
        albedo = albedo * factor * e;  // E + F_ms (1 - E): what the compensated lobe reflects
    }
    add(l, Color(reflectance));
    Color below = weight * clamp01(1.f - (albedo * coat).max_component());
    if (c.coat_tint.r != 1.f || c.coat_tint.g != 1.f || c.coat_tint.b != 1.f) {
        const float sin2 = (1.f - mu * mu) / (eta * eta);
        const float depth = 1.f / std::sqrt(std::max(1e-6f, 1.f - sin2));
        for (int ch = 0; ch < 3; ++ch)
            below[ch] *= 1.f + coat * (std::pow(std::max(c.coat_tint[ch], 0.f), depth) - 1.f);
    }
    return below;
}

// Blender 3.x's Principled BSDF: lobes added, not layered. Diffuse (1 - metallic)(1 - transmission) x
// Disney diffuse; specular GGX with Schlick-remapped Fresnel, F0 = lerp(0.08 specular tint, base,
// metallic), the eta that gives 0.08 specular; transmission as glass tinted by the base colour.
void Bsdf::expand_principled_v1(const ClosureSpec& c, Color weight, Color base, float roughness, float mu, bool front) {
    const float alpha = roughness * roughness;
    const bool delta = alpha < kDeltaAlpha;
    const float metallic = clamp01(c.metallic), transmission = clamp01(c.transmission);
    const float final_transmission = transmission * (1.f - metallic);
    const float tint = clamp01(c.specular_tint.r);
    const float lum = 0.3f * base.r + 0.6f * base.g + 0.1f * base.b;
    const Color hue = lum > 0.f ? base / lum : Color(1.f);
    const Color tint_color = lerp(Color(1.f), hue, tint);
    const float specular = std::max(0.f, c.specular_level);

    const float diffuse_weight = (1.f - metallic) * (1.f - transmission);
    Lobe d;
    d.kind = LobeKind::DisneyDiffuse;
    d.weight = weight * base * diffuse_weight;
    d.alpha = roughness;
    add(d, Color(1.f));

    if (c.sheen > 0.f && diffuse_weight > 0.f) {
        // The tint's hue from Rec. 709 luminance (Cycles' scene-linear grey), unlike the specular tint's.
        const float grey = luminance(base);
        const Color sheen_hue = grey > 0.f ? base / grey : Color(1.f);
        Lobe s;
        s.kind = LobeKind::Sheen;
        s.weight = weight * lerp(Color(1.f), sheen_hue, c.sheen_tint) * (c.sheen * diffuse_weight);
        // Its albedo, for picking it and for classic roulette: a fit to the integral of Schlick(wi . h)
        // cos_i over the hemisphere (0.0003 head-on, 0.085 at grazing; within 0.003 of it everywhere).
        // Cycles picks by Schlick(mu) mu, which is 0 head-on: light arriving there only by this lobe
        // would then never be sampled.
        add(s, Color(0.0003f + 0.085f * std::pow(1.f - clamp01(mu), 2.5f)));
    }

    Lobe l;
    l.kind = LobeKind::Reflection;
    l.fresnel = FresnelKind::Schlick;
    const float f0 = std::min(0.08f * specular, 0.99f);
    l.eta = 2.f / (1.f - std::sqrt(f0)) - 1.f;
    l.f0 = lerp(tint_color * f0, base, metallic);
    l.weight = weight * (1.f - final_transmission);
    l.alpha = alpha;
    l.delta = delta;
    make_anisotropic(l);
    if (c.energy_compensation && !delta)
        l.weight *= multiscatter_factor(ggx_albedo(roughness, mu), ggx_average_albedo(roughness), l.f0);
    add(l, fresnel(l, mu));

    if (final_transmission > 0.f) {
        Lobe g;
        g.kind = LobeKind::Glass;
        g.fresnel = FresnelKind::Dielectric;
        const float ior = std::max(c.ior, 1e-5f);
        g.eta = front ? ior : 1.f / ior;
        g.reflect_tint = lerp(Color(1.f), base, tint);
        g.transmit_tint = base;
        g.weight = weight * final_transmission;
        g.alpha = alpha;
        g.delta = delta;
        add(g, Color(1.f));
    }
}

// ---- Evaluation -----------------------------------------------------------------------------------
Color Bsdf::fresnel(const Lobe& l, float cos_h) {
    switch (l.fresnel) {
        case FresnelKind::None:
            return l.reflect_tint;
        case FresnelKind::Dielectric:
            return l.reflect_tint * fresnel_dielectric(cos_h, l.eta);
        case FresnelKind::Schlick:
            return l.reflect_tint * lerp(l.f0, Color(1.f), schlick_remap(cos_h, l.eta));
        case FresnelKind::F82:
            return l.reflect_tint * fresnel_f82(cos_h, l.f0, l.f82);
    }
    return Color(0.f);
}

namespace {
// Glass: reflectance R and transmittance T at a microfacet, and the probability of choosing reflection.
struct GlassSplit {
    Color r, t;
    float p_reflect;
};
GlassSplit glass_split(const Bsdf::Lobe& l, float cos_h) {
    GlassSplit g;
    const Color f = Bsdf::fresnel(l, cos_h);
    const float tir = fresnel_dielectric(cos_h, l.eta) >= 1.f ? 0.f : 1.f;
    g.r = f;
    g.t = Color(1.f - f.r, 1.f - f.g, 1.f - f.b) * l.transmit_tint * tir;
    const float sum = g.r.mean() + g.t.mean();
    g.p_reflect = sum > 0.f ? g.r.mean() / sum : 1.f;
    return g;
}
}  // namespace

namespace {
// A reflection or glass lobe's microfacet density at h (the lobe's tangent frame).
float microfacet_D(const Bsdf::Lobe& l, Vec3 h) {
    return l.beckmann ? beckmann_D(h, l.alpha, l.alpha_y) : ggx_D(h, l.alpha, l.alpha_y);
}
// The density over microfacet normals a Beckmann lobe samples h with (beckmann_sample_normal): D cos.
// (GGX lobes sample visible normals, ggx_visible_D.)
float beckmann_normal_density(const Bsdf::Lobe& l, Vec3 h) { return beckmann_D(h, l.alpha, l.alpha_y) * h.z; }
// Smith's Lambda of the lobe's distribution for w (the lobe's tangent frame).
float microfacet_lambda(const Bsdf::Lobe& l, Vec3 w) {
    return l.beckmann ? beckmann_lambda(w, l.alpha, l.alpha_y) : ggx_lambda(w, l.alpha, l.alpha_y);
}
// wo and wi in the lobe's tangent frame (into_tangent).
float shadowing(const Bsdf::Lobe& l, Vec3 wo, Vec3 wi) {
    const float lo = microfacet_lambda(l, wo), li = microfacet_lambda(l, wi);
    return l.separable ? 1.f / ((1.f + lo) * (1.f + li)) : 1.f / (1.f + lo + li);
}
// A lobe-frame direction in the frame turned about z to the lobe's x axis (tangent_cos, tangent_sin: an
// anisotropic lobe's tangent, a microfiber lobe's view direction), and back.
Vec3 into_lobe_axis(const Bsdf::Lobe& l, Vec3 w) {
    return {l.tangent_cos * w.x + l.tangent_sin * w.y, l.tangent_cos * w.y - l.tangent_sin * w.x, w.z};
}
Vec3 from_lobe_axis(const Bsdf::Lobe& l, Vec3 w) {
    return {l.tangent_cos * w.x - l.tangent_sin * w.y, l.tangent_sin * w.x + l.tangent_cos * w.y, w.z};
}
// An anisotropic lobe's tangent frame (the lobe's own frame when isotropic).
Vec3 into_tangent(const Bsdf::Lobe& l, Vec3 w) { return l.anisotropic ? into_lobe_axis(l, w) : w; }
Vec3 from_tangent(const Bsdf::Lobe& l, Vec3 w) { return l.anisotropic ? from_lobe_axis(l, w) : w; }
// Lobes that take light while wo is below their normal (see eval_lobe).
bool accepts_wo_below(Bsdf::LobeKind k) {
    return k == Bsdf::LobeKind::Diffuse || k == Bsdf::LobeKind::OrenNayar || k == Bsdf::LobeKind::Microfiber ||
           k == Bsdf::LobeKind::Translucent;
}
}  // namespace

float Bsdf::bump_shadowing(const Lobe& l, Vec3 wi) const {
    const Mapped& m = mapped();
    if (!(l.specular_frame ? m.specular_bumped : m.bumped)) return 1.f;  // this lobe's normal is the smooth one
    const Vec3 smooth = l.specular_frame ? m.smooth_specular_local : m.smooth_local;
    const bool diffuse = diffuse_kind(l.kind);
    const float cos_si = dot(smooth, wi), cos_sn = smooth.z;  // the lobe's normal is local +z
    if (m.legacy) {  // 3.x: diffuse lobes, g = cos_si / (cos_ni cos_sn) smoothed
        if (!diffuse) return 1.f;
        const float denominator = wi.z * cos_sn;
        const float g = denominator != 0.f ? cos_si / denominator : 0.f;
        if (g >= 1.f) return 1.f;
        if (g < 0.f) return 0.f;
        return g + g * g - g * g * g;
    }
    // 4+: no light from the other side of the smooth surface than the lobe's normal says, and for
    // diffuse lobes GGX's shadowing at the smooth normal's cosine, as rough as the tilt.
    if (cos_si * cos_sn * wi.z < 0.f) return 0.f;
    if (!diffuse) return 1.f;
    const float cos_i = std::fabs(cos_si), cos_d = std::fabs(cos_sn);
    if (cos_d >= 1.f || cos_i >= 1.f) return 1.f;
    if (cos_i < 1e-6f) return 0.f;
    const float tan2_d = (1.f - cos_d * cos_d) / (cos_d * cos_d);
    const float alpha2 = std::clamp(0.125f * tan2_d, 0.f, 1.f);
    const float tan2_i = (1.f - cos_i * cos_i) / (cos_i * cos_i);
    return 2.f / (1.f + std::sqrt(1.f + alpha2 * tan2_i));
}

// The Lambertian lobe's f cos and density: inline where the commonest lobe would otherwise pay eval_lobe's
// call (its many cases keep many registers: ~60 instructions of the ~300 an eval() cost).
namespace {
inline Color lambert(const Bsdf::Lobe& l, Vec3 wi, bool transmitted, float& pdf) {
    if (transmitted || wi.z <= 0.f) return Color(0.f);
    pdf = wi.z * kInvPi;
    return l.weight * (wi.z * kInvPi);
}
}  // namespace

Color Bsdf::eval_lobe(const Lobe& l, Vec3 wo, Vec3 wi, bool transmitted, float& pdf) const {
    pdf = 0.f;
    // A Lambertian, Oren-Nayar or microfiber lobe does not need wo in its hemisphere (as in Cycles): a
    // shading normal turned away from the view (a normal map's, a smooth mesh's at its silhouette) still
    // receives light. The others need wo there.
    if (wo.z <= 0.f && !accepts_wo_below(l.kind)) return Color(0.f);
    switch (l.kind) {
        case LobeKind::Diffuse:
            return lambert(l, wi, transmitted, pdf);
        case LobeKind::Translucent:
            if (!transmitted || wi.z >= 0.f) return Color(0.f);
            pdf = -wi.z * kInvPi;
            return l.weight * (-wi.z * kInvPi);
        case LobeKind::OrenNayar: {
            if (transmitted || wi.z <= 0.f) return Color(0.f);
            pdf = wi.z * kInvPi;
            const float nv = std::max(wo.z, 0.f);
            float t = dot(wi, wo) - wi.z * nv;
            if (t > 0.f) t /= std::max(wi.z, nv) + 1e-30f;
            const float a = l.alpha, b = l.eta;
            const Color multiple = l.f0 * (1.f - (a * kPi + b * oren_nayar_g(wi.z)));
            return l.weight * (Color(a + b * t) + multiple) * wi.z;
        }
        case LobeKind::DisneyDiffuse: {
            if (transmitted || wi.z <= 0.f) return Color(0.f);
            pdf = wi.z * kInvPi;
            const float fl = std::pow(1.f - wi.z, 5.f), fv = std::pow(1.f - std::min(wo.z, 1.f), 5.f);
            const float rr = l.alpha * (1.f + dot(wi, wo));  // 2 roughness cos^2(half angle)
            const float shape = (1.f - 0.5f * fv) * (1.f - 0.5f * fl) + rr * (fl + fv + fl * fv * (rr - 1.f));
            return l.weight * (wi.z * kInvPi * shape);
        }
        case LobeKind::Sheen: {
            if (transmitted || wi.z <= 0.f) return Color(0.f);
            pdf = wi.z * kInvPi;
            const Vec3 h = normalize(wo + wi);
            return l.weight * (schlick_weight(dot(wi, h)) * wi.z);
        }
        case LobeKind::Velvet: {
            if (transmitted || wi.z <= 0.f) return Color(0.f);
            const Vec3 h = normalize(wo + wi);
            const float cos_h = h.z, cos_oh = std::fabs(dot(wo, h));
            if (!(std::fabs(cos_h) < 1.f - 1e-5f && cos_oh > 1e-5f)) return Color(0.f);
            pdf = 0.5f * kInvPi;
            const float ratio = std::max(cos_h / cos_oh, 1e-5f);
            const float g = std::min(1.f, 2.f * ratio * std::min(wo.z, wi.z));
            const float sin2 = 1.f - cos_h * cos_h, inv_s2 = 1.f / (l.alpha * l.alpha);
            const float d = std::exp(-(cos_h * cos_h / sin2) * inv_s2) * inv_s2 * kInvPi / (sin2 * sin2);
            return l.weight * (0.25f * d * g / wo.z);
        }
        case LobeKind::Microfiber: {
            if (transmitted || wi.z <= 0.f) return Color(0.f);
            pdf = microfiber_sheen_density(into_lobe_axis(l, wi), l.alpha, l.eta);
            return l.weight * pdf;
        }
        case LobeKind::Reflection:
        case LobeKind::Glass: {
            if (!transmitted) {
                if (wi.z <= 0.f) return Color(0.f);
                wo = into_tangent(l, wo);
                wi = into_tangent(l, wi);
                const Vec3 h = normalize(wo + wi);
                const float oh = dot(wo, h);
                if (!(oh > 0.f)) return Color(0.f);
                float p_branch = 1.f;
                Color r = fresnel(l, oh);
                if (l.kind == LobeKind::Glass) {
                    const GlassSplit g = glass_split(l, oh);
                    r = g.r;
                    p_branch = g.p_reflect;
                }
                const float density =
                    l.beckmann ? beckmann_normal_density(l, h) : ggx_visible_D(wo, h, l.alpha, l.alpha_y);
                pdf = p_branch * density / (4.f * oh);
                return l.weight * r * (microfacet_D(l, h) * shadowing(l, wo, wi) / (4.f * wo.z));
            }
            if (l.kind != LobeKind::Glass || wi.z >= 0.f) return Color(0.f);
            Vec3 h = wo + wi * l.eta;
            const float hl = length(h);
            if (!(hl > 0.f)) return Color(0.f);
            h = h / hl;
            if (h.z < 0.f) h = -h;
            const float oh = dot(wo, h), ih = dot(wi, h);
            if (!(oh > 0.f) || !(ih < 0.f)) return Color(0.f);
            const float denom = ih + oh / l.eta;
            const GlassSplit g = glass_split(l, oh);
            const float jacobian = -ih / (denom * denom);  // d(omega_h) / d(omega_i)
            const float density = l.beckmann ? beckmann_normal_density(l, h) : ggx_visible_D(wo, h, l.alpha);
            pdf = (1.f - g.p_reflect) * density * jacobian;  // glass is isotropic
            // As Blender: no 1/eta^2 radiance compression (it cancels for closed objects anyway).
            const float value = microfacet_D(l, h) * shadowing(l, wo, wi) * oh * jacobian / wo.z;
            return l.weight * g.t * value;
        }
    }
    return Color(0.f);
}

[[gnu::always_inline]] inline Color Bsdf::eval_lobe_inline(const Lobe& l, Vec3 wi, bool transmitted, float& pdf) const {
    return l.kind == LobeKind::Diffuse ? lambert(l, wi, transmitted, pdf)
                                       : eval_lobe(l, wo_of(l), wi, transmitted, pdf);
}

Color Bsdf::eval(Vec3 wi_world, float& pdf) const {
    pdf = 0.f;
    if (non_delta_ == 0) return Color(0.f);
    const Vec3 wi = frame_.to_local(wi_world);
    const Vec3 wi_specular = two_frames_ ? mapped().specular_frame.to_local(wi_world) : wi;
    const bool transmitted = dot(wi, ng_local_) < 0.f;  // the same in either frame
    Color f(0.f);
    for (int i = 0; i < n_; ++i) {
        const Lobe& l = lobes()[i];
        if (l.delta) continue;
        float p = 0.f;
        const Vec3 w = l.specular_frame ? wi_specular : wi;
        const Color fl = eval_lobe_inline(l, w, transmitted, p);
        f += mapped_ ? fl * bump_shadowing(l, w) : fl;
        pdf += p * (l.sample_weight / total_sample_weight_);
    }
    return f;
}

void Bsdf::eval_by_kind(Vec3 wi_world, Color out[kScatterKinds]) const {
    for (int k = 0; k < kScatterKinds; ++k) out[k] = Color(0.f);
    const Vec3 wi = frame_.to_local(wi_world);
    const Vec3 wi_specular = two_frames_ ? mapped().specular_frame.to_local(wi_world) : wi;
    const bool transmitted = dot(wi, ng_local_) < 0.f;
    for (int i = 0; i < n_; ++i) {
        const Lobe& l = lobes()[i];
        if (l.delta) continue;
        float p = 0.f;
        const bool diffuse = diffuse_kind(l.kind);
        const ScatterKind kind = diffuse       ? ScatterKind::Diffuse
                                 : transmitted ? ScatterKind::Transmission
                                               : ScatterKind::Glossy;
        const Vec3 w = l.specular_frame ? wi_specular : wi;
        const Color fl = eval_lobe(l, wo_of(l), w, transmitted, p);
        out[int(kind)] += mapped_ ? fl * bump_shadowing(l, w) : fl;
    }
}

void Bsdf::colours_by_kind(Color out[kScatterKinds]) const {
    for (int k = 0; k < kScatterKinds; ++k) out[k] = Color(0.f);
    for (int i = 0; i < n_; ++i) {
        const Lobe& l = lobes()[i];
        switch (l.kind) {
            case LobeKind::Diffuse:
            case LobeKind::DisneyDiffuse:
            case LobeKind::OrenNayar:
            case LobeKind::Sheen:
            case LobeKind::Microfiber:
            case LobeKind::Velvet:
            case LobeKind::Translucent:
                out[int(ScatterKind::Diffuse)] += l.weight;
                break;
            case LobeKind::Reflection:
                out[int(ScatterKind::Glossy)] += l.weight * l.reflect_tint;
                break;
            case LobeKind::Glass: {
                const GlassSplit g = glass_split(l, wo_of(l).z);
                out[int(ScatterKind::Glossy)] += l.weight * g.r;
                out[int(ScatterKind::Transmission)] += l.weight * g.t;
                break;
            }
        }
    }
}

BsdfSample Bsdf::sample(float u_lobe, float u1, float u2) const {
    BsdfSample out;
    if (n_ == 0) return out;
    // Pick a lobe; the leftover of u_lobe within the lobe's interval is a fresh uniform number.
    float target = u_lobe * total_sample_weight_;
    int pick = n_ - 1;
    for (int i = 0; i < n_; ++i) {
        if (target < lobes()[i].sample_weight) {
            pick = i;
            break;
        }
        target -= lobes()[i].sample_weight;
    }
    const Lobe& l = lobes()[pick];
    const float pick_probability = l.sample_weight / total_sample_weight_;
    const float u_rest = std::clamp(target / l.sample_weight, 0.f, 0.99999994f);
    const Vec3 wo = wo_of(l);
    if (wo.z <= 0.f && !accepts_wo_below(l.kind)) return out;
    const Frame& frame = frame_of(l);

    Vec3 wi;
    if (l.delta) {
        Color value(0.f);
        const Vec3 mirror(-wo.x, -wo.y, wo.z);
        if (l.kind == LobeKind::Reflection) {
            wi = mirror;
            value = l.weight * fresnel(l, wo.z);
        } else {  // smooth glass: reflect with probability p_reflect, else refract
            const GlassSplit g = glass_split(l, wo.z);
            if (u_rest < g.p_reflect || !refract(wo, {0.f, 0.f, 1.f}, l.eta, wi)) {
                wi = mirror;
                value = l.weight * g.r / g.p_reflect;
            } else {
                value = l.weight * g.t / (1.f - g.p_reflect);
            }
        }
        out.transmitted = dot(wi, ng_of(l)) < 0.f;
        if ((wi.z > 0.f) == out.transmitted) return BsdfSample{};  // crosses the geometric surface wrongly
        out.wi = frame.to_world(wi);
        out.weight = value * ((mapped_ ? bump_shadowing(l, wi) : 1.f) / pick_probability);
        out.delta = true;
        return out;
    }

    switch (l.kind) {
        case LobeKind::Diffuse:
        case LobeKind::DisneyDiffuse:
        case LobeKind::OrenNayar:
        case LobeKind::Sheen:
            wi = sample_cosine_hemisphere(u1, u2);
            break;
        case LobeKind::Microfiber:
            wi = from_lobe_axis(l, microfiber_sheen_sample(l.alpha, l.eta, u1, u2));
            break;
        case LobeKind::Translucent:
            wi = sample_cosine_hemisphere(u1, u2);
            wi.z = -wi.z;
            break;
        case LobeKind::Velvet: {  // uniform over the hemisphere
            const float r = std::sqrt(std::max(0.f, 1.f - u1 * u1)), phi = 2.f * kPi * u2;
            wi = Vec3(r * std::cos(phi), r * std::sin(phi), u1);
            break;
        }
        case LobeKind::Reflection: {
            const Vec3 w = into_tangent(l, wo);
            const Vec3 m = l.beckmann ? beckmann_sample_normal(l.alpha, l.alpha_y, u1, u2)
                                      : ggx_sample_visible_normal(w, l.alpha, l.alpha_y, u1, u2);
            wi = from_tangent(l, reflect(w, m));
            break;
        }
        case LobeKind::Glass: {
            const Vec3 m = l.beckmann ? beckmann_sample_normal(l.alpha, l.alpha, u1, u2)
                                      : ggx_sample_visible_normal(wo, l.alpha, u1, u2);
            const GlassSplit g = glass_split(l, dot(wo, m));
            const bool reflected = u_rest < g.p_reflect || !refract(wo, m, l.eta, wi);
            if (reflected) wi = reflect(wo, m);
            // A microfacet can send either branch to the wrong hemisphere; eval() would read such a direction
            // as the other branch, so it is no sample.
            if ((wi.z > 0.f) != reflected) return out;
            break;
        }
    }
    const Vec3 wi_world = frame.to_world(wi);
    const bool transmitted = dot(wi, ng_of(l)) < 0.f;
    float pdf = 0.f;
    Color f;
    if (n_ == 1) {
        // One lobe (most surfaces): its density is the mixture's, and wi is already in its frame, where
        // eval() would first have to map it back to.
        f = eval_lobe_inline(l, wi, transmitted, pdf);
        if (mapped_) f = f * bump_shadowing(l, wi);
    } else {
        f = eval(wi_world, pdf);
    }
    if (!(pdf > 0.f) || f.is_black()) return out;
    out.wi = wi_world;
    out.transmitted = transmitted;
    out.diffuse = diffuse_kind(l.kind);
    out.pdf = pdf;
    out.weight = f / pdf;
    return out;
}

// ---- Albedo tables ------------------------------------------------------------------------------------
// Deterministic: a stratified midpoint rule over the visible-normal sampler (the same every run). Grid
// nodes sit at i / (n - 1) on each axis and lookups interpolate linearly between them.
namespace {
constexpr int kStrata = 32;  // 32 x 32 visible normals per table entry
constexpr float kMinAxis = 1e-4f;

float node(int i, int n) { return std::max(kMinAxis, float(i) / float(n - 1)); }
float eta_of_z(float z) {
    z = std::clamp(z, kMinAxis, 0.99f);
    return (1.f + z * z) / (1.f - z * z);
}
float z_of_eta(float eta) {
    if (eta < 1.f) eta = 1.f / eta;
    return std::sqrt((eta - 1.f) / (eta + 1.f));
}

Vec3 view(float mu) { return {std::sqrt(std::max(0.f, 1.f - mu * mu)), 0.f, mu}; }

// Mean of fn(m, wo) over the visible normals of wo.
template <typename Fn>
float visible_normal_mean(float mu, float alpha, Fn fn) {
    const Vec3 wo = view(mu);
    double sum = 0.0;
    for (int a = 0; a < kStrata; ++a)
        for (int b = 0; b < kStrata; ++b)
            sum += double(fn(ggx_sample_visible_normal(wo, alpha, (a + 0.5f) / kStrata, (b + 0.5f) / kStrata), wo));
    return float(sum / double(kStrata * kStrata));
}

float reflection_weight(Vec3 m, Vec3 wo, float alpha) {
    const Vec3 wi = reflect(wo, m);
    return wi.z > 0.f ? ggx_G2(wo.z, wi.z, alpha) / ggx_G1(wo.z, alpha) : 0.f;
}

float glass_weight(Vec3 m, Vec3 wo, float alpha, float eta) {
    const float f = fresnel_dielectric(dot(wo, m), eta);
    float w = f * reflection_weight(m, wo, alpha);
    Vec3 wi;
    if (f < 1.f && refract(wo, m, eta, wi) && wi.z < 0.f)
        w += (1.f - f) * ggx_G2(wo.z, wi.z, alpha) / ggx_G1(wo.z, alpha);
    return w;
}

struct Table {
    std::array<int, 3> dims{1, 1, 1};
    std::vector<float> values;
    float at(int i, int j, int k) const { return values[(size_t(k) * dims[1] + j) * dims[0] + i]; }
    // Separable linear interpolation; coordinates in [0, 1].
    float lookup(float x, float y = 0.f, float z = 0.f) const {
        const float c[3] = {x, y, z};
        int i0[3], i1[3];
        float f[3];
        for (int a = 0; a < 3; ++a) {
            const float t = clamp01(std::isfinite(c[a]) ? c[a] : 0.f) * float(dims[a] - 1);
            i0[a] = std::min(int(t), std::max(0, dims[a] - 2));
            i1[a] = std::min(i0[a] + 1, dims[a] - 1);
            f[a] = t - float(i0[a]);
        }
        float out = 0.f;
        for (int corner = 0; corner < 8; ++corner) {
            float w = 1.f;
            int idx[3];
            for (int a = 0; a < 3; ++a) {
                const bool hi = (corner >> a) & 1;
                w *= hi ? f[a] : 1.f - f[a];
                idx[a] = hi ? i1[a] : i0[a];
            }
            if (w > 0.f) out += w * at(idx[0], idx[1], idx[2]);
        }
        return out;
    }
};

// The tables are built on first use while a render waits (on one core the Principled ones took 0.6 s,
// Multiscatter glass 1.4 s): the big ones spread their rows over the cores. Each entry depends on its own
// coordinates only, so the values are the same on any number of threads.
template <typename Fn>
Table build(std::array<int, 3> dims, Fn fn) {
    Table t;
    t.dims = dims;
    t.values.resize(size_t(dims[0]) * dims[1] * dims[2]);
    const int rows = dims[1] * dims[2];
    std::atomic<int> next{0};
    auto work = [&] {
        for (int row; (row = next.fetch_add(1)) < rows;) {
            const int j = row % dims[1], k = row / dims[1];
            for (int i = 0; i < dims[0]; ++i) t.values[(size_t(k) * dims[1] + j) * dims[0] + i] = clamp01(fn(i, j, k));
        }
    };
    const unsigned workers =
        t.values.size() >= 1024 ? std::min(std::thread::hardware_concurrency(), unsigned(rows)) : 1u;
    std::vector<std::thread> helpers;
    for (unsigned w = 1; w < workers; ++w) {
        try {
            helpers.emplace_back(work);
        } catch (const std::system_error&) {  // no more threads: this one does the rest
            break;
        }
    }
    work();
    for (std::thread& h : helpers) h.join();
    return t;
}

// Average over mu with the 2 mu weight, from the table's own entries (trapezoid on the mu nodes).
template <typename Lookup>
float average_over_mu(Lookup e) {
    constexpr int n = 64;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
        const float mu = (float(i) + 0.5f) / float(n);
        sum += 2.0 * mu * e(mu);
    }
    return float(sum / n);
}

const Table& e_table() {  // (roughness, mu)
    static const Table t = build({32, 32, 1}, [](int i, int j, int) {
        const float alpha = node(i, 32) * node(i, 32);
        return visible_normal_mean(node(j, 32), alpha,
                                   [alpha](Vec3 m, Vec3 wo) { return reflection_weight(m, wo, alpha); });
    });
    return t;
}
const Table& e_avg_table() {  // (roughness)
    static const Table t = build({32, 1, 1}, [](int i, int, int) {
        const float r = node(i, 32);
        return average_over_mu([r](float mu) { return e_table().lookup(r, mu); });
    });
    return t;
}
const Table& glass_table(bool inside) {  // (roughness, mu, z)
    auto make = [](bool inv) {
        return build({16, 16, 16}, [inv](int i, int j, int k) {
            const float alpha = node(i, 16) * node(i, 16);
            const float eta = inv ? 1.f / eta_of_z(node(k, 16)) : eta_of_z(node(k, 16));
            return visible_normal_mean(node(j, 16), alpha,
                                       [alpha, eta](Vec3 m, Vec3 wo) { return glass_weight(m, wo, alpha, eta); });
        });
    };
    static const Table outside_table = make(false);
    static const Table inside_table = make(true);
    return inside ? inside_table : outside_table;
}
const Table& glass_avg_table(bool inside) {  // (roughness, z)
    auto make = [](bool inv) {
        return build({16, 16, 1}, [inv](int i, int k, int) {
            const float r = node(i, 16), z = node(k, 16);
            return average_over_mu([r, z, inv](float mu) { return glass_table(inv).lookup(r, mu, z); });
        });
    };
    static const Table outside_table = make(false);
    static const Table inside_table = make(true);
    return inside ? inside_table : outside_table;
}
const Table& remap_table() {  // (roughness, mu, z)
    static const Table t = build({16, 16, 16}, [](int i, int j, int k) {
        const float alpha = node(i, 16) * node(i, 16), eta = eta_of_z(node(k, 16));
        return visible_normal_mean(node(j, 16), alpha, [eta](Vec3 m, Vec3 wo) {
            return reflect(wo, m).z > 0.f ? schlick_remap(dot(wo, m), eta) : 0.f;
        });
    });
    return t;
}
}  // namespace

float ggx_albedo(float roughness, float mu) { return e_table().lookup(roughness, mu); }
float ggx_average_albedo(float roughness) { return e_avg_table().lookup(roughness); }
float ggx_glass_albedo(float roughness, float mu, float eta) {
    return glass_table(eta < 1.f).lookup(roughness, mu, z_of_eta(eta));
}
float ggx_glass_average_albedo(float roughness, float eta) {
    return glass_avg_table(eta < 1.f).lookup(roughness, z_of_eta(eta));
}
float ggx_schlick_remap_mean(float roughness, float mu, float eta) {
    return remap_table().lookup(roughness, mu, z_of_eta(eta));
}

}  // namespace adrrs
