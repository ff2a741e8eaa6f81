// Surface scattering: what a material's shader nodes become at one shading point.
//
// A material is a weighted sum of closures (Blender's Diffuse, Glossy, Glass and Principled BSDF nodes,
// combined by Mix and Add shaders). At a hit, each closure expands into lobes - Lambertian, GGX
// reflection with a Fresnel term, GGX glass (reflection + refraction) - with textures looked up and, for
// the Principled layering, weights that depend on the view direction. The Bsdf then evaluates the sum of
// its lobes and samples one lobe chosen by its sample weight (so its pdf is the mixture's pdf, which MIS
// needs). Perfectly smooth lobes are delta lobes: eval() and pdf() ignore them, sample() flags them.
//
// Everything is in the shading frame (normal ns at +z) with wo the direction towards the previous vertex.
// Reflection needs wi on wo's side of the geometric normal, transmission the other side: a shading
// normal never lets light through an opaque surface or reflect through glass.
#pragma once

#include <cstdint>
#include <new>
#include <string>
#include <type_traits>
#include <vector>

#include "math.h"
#include "shader_graph.h"

namespace adrrs {

class Texture;

// The kinds of scattering Blender's light passes separate (Diffuse, Glossy, Transmission).
enum class ScatterKind : uint8_t { Diffuse, Glossy, Transmission };
constexpr int kScatterKinds = 3;

enum class ClosureType : uint8_t {
    Diffuse,  // Lambertian: color / pi
    Glossy,  // GGX reflection, color x single-scattering GGX (no Fresnel), as Blender's Glossy BSDF
    Glass,  // GGX dielectric: reflection and refraction with exact Fresnel, color tints both
    Principled,  // Blender 4's Principled BSDF (metallic, dielectric specular over diffuse, transmission)
    PrincipledV1,  // Blender 2.8-3.x's Principled BSDF: Disney diffuse plus an added Schlick specular;
                   // `specular_level` holds its "Specular" (F0 = 0.08 x specular), `specular_tint.r` its tint
    Transparent,  // Blender's Transparent BSDF: light goes straight on through, tinted by weight x color (no lobe)
    Sheen,  // Blender 4+'s Sheen BSDF (Microfiber): color x the fibre layer's reflection (microfiber_sheen.h)
    Velvet,  // Blender 3.x's Velvet BSDF and 4+'s Sheen BSDF (Ashikhmin): Ashikhmin's velvet, roughness its sigma
    Translucent,  // Blender's Translucent BSDF: Lambertian transmission, color / pi on the far side of the normal
};

// How a closure's weight varies over the surface: as given, or times the material's alpha a(u, v) (its
// alpha_texture: Principled Alpha or a Mix factor from an image's alpha), or times 1 - a.
enum class Coverage : uint8_t { None, Alpha, InverseAlpha };

// One closure of a material, as exported from Blender. Parameters a type does not use are ignored.
struct ClosureSpec {
    ClosureType type = ClosureType::Diffuse;
    Color weight{1.f};  // from Mix/Add shaders
    Color color{0.8f};  // base colour (multiplied by color_texture when set)
    int32_t color_texture = -1;
    float roughness = 0.5f;  // replaced by roughness_texture's luminance when set
    int32_t roughness_texture = -1;
    // Texture and colour nodes (shader_graph.h) feeding the colour or the roughness: the graph's value
    // replaces colour x color_texture (kept non-negative) or the roughness (its first channel); -1: none.
    int32_t color_graph = -1;
    int32_t roughness_graph = -1;
    float ior = 1.5f;
    float metallic = 0.f;  // Principled
    float specular_level = 0.5f;  // Principled "Specular IOR Level": 0.5 leaves the IOR as it is
    Color specular_tint{1.f};  // Principled: tints dielectric reflection; metals' edge (F82) tint
    float transmission = 0.f;  // Principled
    // Principled (4+): a dielectric GGX coat over everything else, weighted by `coat`, its roughness and
    // IOR, and `coat_tint` the colour light picks up crossing it once at normal incidence.
    float coat = 0.f;
    float coat_roughness = 0.03f;
    // Diffuse and Principled (4+): Oren-Nayar roughness of the diffuse lobe (0: Lambertian), with the
    // energy-preserving multiple-scattering term of Blender 4.3+ or (false) the single-scattering model
    // earlier Blenders use.
    float diffuse_roughness = 0.f;
    bool oren_nayar_multiscatter = true;
    float coat_ior = 1.5f;
    Color coat_tint{1.f};
    // Anisotropic GGX for the closure's reflection lobes (Glossy; Principled's metal and specular, not its
    // coat or glass): alpha_x = alpha x ratio along the surface tangent (ShadingNormals::tangent) turned
    // about the normal by 2 pi x rotation, alpha_y = alpha / ratio across it. 1: isotropic. The add-on
    // turns each Blender node's Anisotropy into the ratio (the product alpha_x alpha_y stays alpha^2).
    float anisotropy_ratio = 1.f;
    float anisotropic_rotation = 0.f;
    // Principled (3.x): Disney's sheen over the diffuse part, f = sheen x tint x Schlick(wi . h) (no 1/pi),
    // the tint blending white with the base colour's hue by sheen_tint.
    // Principled (4+): `sheen` weighs a microfiber layer on top of everything (the coat too), coloured by
    // sheen_color, as rough as sheen_roughness; what it reflects is taken from the layers below.
    float sheen = 0.f;
    float sheen_tint = 0.5f;
    float sheen_roughness = 0.5f;
    Color sheen_color{1.f};
    bool energy_compensation = false;  // Multiscatter GGX: add back the energy single scattering loses
    bool separable_shadowing = false;  // G1(wo) G1(wi) instead of the height-correlated G2 (Blender 3.x)
    bool beckmann = false;  // Glossy, Glass: Beckmann's distribution instead of GGX (microfacet.h)
    Coverage coverage = Coverage::None;

    // The weight at a point where the material's alpha is `alpha`.
    Color weight_at(float alpha) const {
        return coverage == Coverage::None ? weight : weight * (coverage == Coverage::Alpha ? alpha : 1.f - alpha);
    }

    // How many lobes the closure can expand into (a material holds at most Bsdf::kMaxLobes).
    int max_lobes() const {
        return type == ClosureType::Principled     ? 4 + (coat > 0.f) + (sheen > 0.f)
               : type == ClosureType::PrincipledV1 ? (sheen > 0.f ? 4 : 3)
               : type == ClosureType::Transparent  ? 0
                                                   : 1;
    }
};

// Validates a closure (finite, in range); throws std::invalid_argument naming the parameter.
void validate_closure(const ClosureSpec& c, size_t num_textures, size_t num_graphs);

// The scene's shader graphs and the point a Bsdf's closures read them at.
struct GraphInputs {
    const std::vector<ShaderGraph>* graphs = nullptr;
    const std::vector<Texture>* textures = nullptr;
    ShadingPoint point;
    Color eval(int32_t graph) const { return (*graphs)[size_t(graph)].eval(point, *textures); }
};

struct BsdfSample {
    Vec3 wi;  // world space
    Color weight{0.f};  // f |cos| / pdf (for a delta lobe: its reflectance over its pick probability)
    float pdf = 0.f;  // solid-angle pdf of the mixture (0 for delta lobes)
    bool delta = false;
    bool transmitted = false;  // wi is on the other side of the geometric normal
    bool diffuse = false;  // from a diffuse lobe: a "diffuse ray" for Object > Visibility (else glossy)
    bool valid() const { return !weight.is_black(); }
};

// The normals a hit shades with: the diffuse lobes', the glossy and glass lobes' (with a normal map the
// map's, bent for those lobes where it tilts away from the view: normal_map.h) and the smooth surface
// normal a map tilted. Where a lobe's normal is not the smooth one, light is dimmed as it grazes the
// smooth surface (Cycles' bump shadowing: Conty Estevez et al. 2019 in 4+, Chiang et al. 2019 in 3.x).
struct ShadingNormals {
    Vec3 diffuse, specular, smooth;
    bool legacy = false;  // Blender 3.x's bump shadowing
    Vec3 tangent;  // what anisotropic closures align with (world; zero: none, they render isotropic)
};

class Bsdf {
public:
    static constexpr int kMaxLobes = 8;

    // Expands a material's closures at a shading point (Transparent ones have no lobe: the tracer passes
    // through them). front: the ray hit the side the geometric normal faces (glass then refracts into the
    // inside); wo: towards the previous vertex (world); alpha: the material's alpha there (Coverage).
    Bsdf(const std::vector<ClosureSpec>& closures, const std::vector<Texture>& textures, float u, float v, Vec3 ns,
         Vec3 ng, Vec3 wo, bool front)
        : Bsdf(closures, textures, u, v, ShadingNormals{ns, ns, ns}, ng, wo, front) {}
    // graphs: what closures with a colour or roughness graph read (null: those inputs keep their values).
    Bsdf(const std::vector<ClosureSpec>& closures, const std::vector<Texture>& textures, float u, float v,
         const ShadingNormals& normals, Vec3 ng, Vec3 wo, bool front, float alpha = 1.f,
         const GraphInputs* graphs = nullptr);

    // f |cos(wi)| summed over non-delta lobes, and the mixture pdf of sampling wi.
    Color eval(Vec3 wi, float& pdf) const;
    // The same f |cos(wi)| by ScatterKind: diffuse lobes, reflection (glass's too), glass's refraction.
    void eval_by_kind(Vec3 wi, Color out[kScatterKinds]) const;
    // The colour weights by ScatterKind (what Blender's Diffuse/Glossy/Transmission Color passes hold):
    // each lobe's closure weight x colour, a glass lobe's split by its Fresnel reflectance seen from wo.
    void colours_by_kind(Color out[kScatterKinds]) const;
    BsdfSample sample(float u_lobe, float u1, float u2) const;

    bool empty() const { return n_ == 0; }
    bool has_non_delta() const { return non_delta_ > 0; }
    bool all_delta() const { return n_ > 0 && non_delta_ == 0; }
    bool no_delta() const { return n_ > 0 && non_delta_ == n_; }  // every lobe has a density: guidable
    bool has_diffuse() const {
        for (int i = 0; i < n_; ++i)
            if (diffuse_kind(lobes()[i].kind)) return true;
        return false;
    }
    // An estimate of the fraction of light it reflects or transmits per channel (the lobes' weights
    // times their albedos): what classic roulette multiplies the path weight by.
    Color albedo_estimate() const { return albedo_; }

    // Test hooks work in the local frame.
    Vec3 to_local(Vec3 w) const { return frame_.to_local(w); }
    Vec3 to_world(Vec3 w) const { return frame_.to_world(w); }

    // DisneyDiffuse: Burley's retro-reflective diffuse (Blender 3.x Principled); `alpha` holds its roughness.
    // OrenNayar: Fujii's Oren-Nayar as Cycles has it, f cos = cos_i (A + B t) plus Portsmouth et al.'s
    // multiple-scattering term; `alpha` holds A, `eta` B and `f0` that term's part fixed by wo.
    // Sheen: Blender 3.x's Principled sheen, f cos = weight x Schlick(wi . h) x cos_i, sampled as cosine;
    // a diffuse closure in Cycles (its passes and ray visibility).
    // Microfiber: Blender 4+'s sheen, f cos = weight x D(wi) with the LTC density D (microfiber_sheen.h),
    // `alpha` and `eta` holding its A and B, tangent_cos/sin wo's tangent direction; weight includes the
    // layer's albedo R. Diffuse in Cycles too.
    // Velvet: Ashikhmin's velvet as Cycles has it, f cos_i = D G / (4 cos_o) with D = exp(-cot^2 h / s^2) /
    // (pi s^2 sin^4 h) and G = min(1, 2 cos_h |cos_i|, 2 cos_h |cos_o|) over cos(wo . h), s (at least 0.01) in
    // `alpha`; sampled uniformly over the hemisphere, as in Cycles. Diffuse in Cycles.
    // Translucent: Lambertian transmission, f cos = weight x |cos_i| / pi for wi below the normal (and on the
    // geometric surface's far side), sampled as cosine there; diffuse in Cycles (its passes and visibility).
    enum class LobeKind : uint8_t {
        Diffuse,
        DisneyDiffuse,
        Reflection,
        Glass,
        OrenNayar,
        Sheen,
        Microfiber,
        Velvet,
        Translucent
    };
    static bool diffuse_kind(LobeKind k) {
        return k == LobeKind::Diffuse || k == LobeKind::DisneyDiffuse || k == LobeKind::OrenNayar ||
               k == LobeKind::Sheen || k == LobeKind::Microfiber || k == LobeKind::Velvet || k == LobeKind::Translucent;
    }
    // None: F = 1. Dielectric: exact unpolarised Fresnel at eta. Schlick: Blender 4's generalised form,
    // lerp(f0, 1, remap) with remap = (F_dielectric(eta) - F0(eta)) / (1 - F0(eta)), which is the exact
    // Fresnel when f0 = F0(eta) and otherwise keeps its angular shape. F82: metals (microfacet.h).
    enum class FresnelKind : uint8_t { None, Dielectric, Schlick, F82 };
    struct Lobe {
        LobeKind kind = LobeKind::Diffuse;
        FresnelKind fresnel = FresnelKind::None;
        Color weight{0.f};  // closure weight x colour (x Multiscatter GGX energy factor)
        Color reflect_tint{1.f};  // what reflection is multiplied by (after Fresnel)
        Color transmit_tint{1.f};  // glass: what refraction is multiplied by (after 1 - Fresnel)
        Color f0{0.f}, f82{1.f};  // Schlick / F82 parameters
        float eta = 1.5f;  // index beyond the surface / index on wo's side
        float alpha = 0.f;  // GGX: alpha_x, along the lobe's tangent
        // Anisotropic GGX: alpha_y, across it, and the tangent (cos, sin of its angle from the frame's x
        // axis). Others: add() sets alpha_y = alpha and the frame's own axes.
        float alpha_y = 0.f;
        float tangent_cos = 1.f, tangent_sin = 0.f;
        bool anisotropic = false;
        float sample_weight = 0.f;
        bool delta = false;
        bool separable = false;  // shadowing G1(wo) G1(wi) (Blender 3.x) instead of height-correlated G2
        bool beckmann = false;  // D, Lambda and the sampled normals are Beckmann's (microfacet.h)
        bool specular_frame = false;  // in the frame of ns_specular (glossy and glass lobes, when it differs)
    };
    // Reflectance at a microfacet seen under cos_h: Fresnel times the reflection tint.
    static Color fresnel(const Lobe& l, float cos_h);

private:
    void add(const Lobe& lobe, Color albedo);
    // Makes a reflection lobe of the closure being expanded anisotropic (if it is and the point has a tangent).
    void make_anisotropic(Lobe& l) const;
    void expand_principled(const ClosureSpec& c, Color weight, Color base, float roughness, float cos_o, bool front);
    Color add_coat(const ClosureSpec& c, Color weight, float cos_o);  // returns the weight left below it
    // A microfiber sheen lobe of `tint` x the layer's albedo (in the diffuse frame); returns the albedo
    // (zero where the layer reflects nothing), of which the layers below lose tint's share.
    float add_microfiber_sheen(Color tint, float roughness);
    // A Lambertian lobe, or Oren-Nayar with the closure's diffuse_roughness (wo_z: wo's cosine).
    void add_diffuse(const ClosureSpec& c, Color weight, Color base, float wo_z);
    void expand_principled_v1(const ClosureSpec& c, Color weight, Color base, float roughness, float cos_o, bool front);
    Color eval_lobe(const Lobe& l, Vec3 wo, Vec3 wi, bool transmitted, float& pdf) const;
    // eval_lobe at wo_of(l), with the Lambertian lobe, the commonest, evaluated inline (what eval() and
    // sample() call).
    Color eval_lobe_inline(const Lobe& l, Vec3 wi, bool transmitted, float& pdf) const;

    // Each lobe's frame, geometric normal and wo in it: the shading frame, or the specular one.
    const Frame& frame_of(const Lobe& l) const { return l.specular_frame ? mapped().specular_frame : frame_; }
    Vec3 wo_of(const Lobe& l) const { return l.specular_frame ? mapped().specular_wo : wo_; }
    Vec3 ng_of(const Lobe& l) const { return l.specular_frame ? mapped().specular_ng_local : ng_local_; }

    // Light from wi_local (the lobe's frame) dimmed by the bump shadowing term (only with mapped_).
    float bump_shadowing(const Lobe& l, Vec3 wi_local) const;

    // What a normal map adds: the specular lobes' frame (two_frames_) and the smooth normal in each frame.
    struct Mapped {
        Frame specular_frame;
        Vec3 specular_ng_local, specular_wo;
        Vec3 smooth_local, smooth_specular_local;
        bool bumped, specular_bumped;  // the diffuse / specular frame's normal is not the smooth one
        bool legacy;  // Blender 3.x's bump shadowing
    };
    const Mapped& mapped() const { return *std::launder(reinterpret_cast<const Mapped*>(mapped_bytes_)); }

    Frame frame_;
    Vec3 ng_local_;  // geometric normal in the shading frame (on wo's side)
    Vec3 wo_;  // local
    bool mapped_ = false;  // a normal map tilted the normal here: Mapped holds the rest
    bool two_frames_ = false;  // glossy and glass lobes have a frame of their own
    // Left unbuilt without a normal map, as the lobes are (below): most vertices have none.
    alignas(Mapped) unsigned char mapped_bytes_[sizeof(Mapped)];
    // Raw storage: a Bsdf is built at every path vertex, and default-constructing kMaxLobes lobes there
    // cost more than most scenes' single lobe (measured: ~5% of a diffuse render).
    alignas(Lobe) unsigned char lobe_bytes_[sizeof(Lobe) * kMaxLobes];
    Lobe* lobes() { return std::launder(reinterpret_cast<Lobe*>(lobe_bytes_)); }
    const Lobe* lobes() const { return std::launder(reinterpret_cast<const Lobe*>(lobe_bytes_)); }
    int n_ = 0, non_delta_ = 0;
    float total_sample_weight_ = 0.f;
    Color albedo_{0.f};
    bool separable_ = false;  // of the closure being expanded
    float anisotropy_ratio_ = 1.f, anisotropic_rotation_ = 0.f;  // of the closure being expanded
    Vec3 tangent_;  // ShadingNormals::tangent, while the closures expand
};

// Tables integrated once (on first use) from this file's own lobes, for Multiscatter GGX energy
// compensation and the Principled layering. Axes: roughness r and mu = cos(theta_o) in [0, 1]; for
// dielectrics z = sqrt(|eta - 1| / (eta + 1)), so that F0(eta) = z^4.
float ggx_albedo(float roughness, float mu);  // E: single-scattering GGX, F = 1
float ggx_average_albedo(float roughness);  // E_avg = integral of 2 mu E(mu)
float ggx_glass_albedo(float roughness, float mu, float eta);  // reflection + refraction, F exact
float ggx_glass_average_albedo(float roughness, float eta);
// Mean over visible normals of the Schlick remap (F_dielectric(eta) - F0) / (1 - F0): the reflectance
// estimate lerp(f0, 1, s) of a generalised-Schlick layer, which sets how much reaches the layer below.
float ggx_schlick_remap_mean(float roughness, float mu, float eta);

}  // namespace adrrs
