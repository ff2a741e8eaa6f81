// Analytic light sources (Blender's lamp objects): point and spot lamps with an optional radius, sun,
// and rectangular or elliptical area lamps, in physical units. How Blender's Power/Strength maps onto
// these units (it changed between Blender 3.x and 4.x) is the add-on's business (addon/lights.py).
//
// Lamps are sampled by next-event estimation and, when they have a size, also hit by BSDF rays (so that
// mirrors and glass show them, and glossy highlights get MIS): lamp_hit() intersects a ray with a lamp and
// returns the radiance and the solid-angle density sample_lamp() has for that direction. As in Cycles,
// lamps are invisible to camera rays and transparent to every ray (they neither block rays nor cast
// shadows). Point lamps without radius and suns without angle are delta lights: NEE only.
#pragma once

#include <cstdint>

#include "math.h"

namespace adrrs {

enum class LampKind : uint8_t {
    Point,  // also spot lamps: a point lamp with a cone mask (spot_* fields)
    Sun,  // distant light within a cone of half_angle around `direction`
    Area,  // one-sided rectangle or ellipse spanned by axis_u, axis_v (half extents) around `position`
};

struct Lamp {
    LampKind kind = LampKind::Point;
    Vec3 position{0.f, 0.f, 0.f};
    // Point: radius 0 is a true point. With a radius the lamp is a disk of that radius facing the shaded
    // point (Blender's "soft falloff", its default) or, with `sphere`, a sphere; either way its radiance is
    // intensity / (pi radius^2).
    float radius = 0.f;
    bool sphere = false;
    Color intensity{0.f};  // point/spot: W/sr
    // Spot: the cone is tested on the direction from the lamp to the shaded point mapped by spot_frame
    // (rows; the lamp's inverse rotation, and in Blender 4+ its inverse scale) and normalised: the axis is
    // its -z. mask = smoothstep((cos_theta - spot_cos_half) / spot_smooth), times cos_theta when
    // spot_cosine (Blender 3.x).
    bool spot = false;
    Vec3 spot_frame[3] = {{1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, {0.f, 0.f, 1.f}};
    float spot_cos_half = -1.f, spot_smooth = 0.f;
    bool spot_cosine = false;
    // Sun: `direction` points from the scene towards the sun. half_angle 0: `irradiance` (W/m^2 on a
    // surface facing it); otherwise `radiance` within the cone, or with `tangent_disk` (Blender 3.x)
    // directions uniform over the disk of radius tan(half_angle) at unit distance, each bringing the
    // full `irradiance` (so a surface facing the sun receives 2 cos a / (1 + cos a) of it).
    Vec3 direction{0.f, 0.f, 1.f};
    float half_angle = 0.f;
    bool tangent_disk = false;
    Color irradiance{0.f};
    // Area: emits `radiance` from the side `direction` (unit) points to; `spread` (radians, pi = none)
    // narrows the emission like Blender's Spread.
    Vec3 axis_u{0.5f, 0.f, 0.f}, axis_v{0.f, 0.5f, 0.f};
    bool ellipse = false;
    float spread = kPi;
    Color radiance{0.f};

    float area() const;  // area lamps: emitting area
    float power(float scene_radius) const;  // rough mean emitted power, for choosing among lights
    // Throws std::invalid_argument naming what is wrong (non-finite values, negative colours, ...).
    void validate() const;
};

struct LampSample {
    Vec3 wi;  // unit direction from the shaded point towards the sampled light point
    float distance = 0.f;  // to that point; infinity for the sun
    Color value{0.f};  // incident radiance over the solid-angle pdf (delta lamps: the irradiance)
    float pdf = 0.f;  // solid-angle pdf, infinity for delta lamps (tests, never for weighting)
    bool valid() const { return !value.is_zero(); }
};

// A BSDF ray from surface point x (shading normal n) along unit dir, up to distance tmax, meeting the
// lamp: sets distance, the radiance arriving at x, and sample_lamp()'s solid-angle pdf for dir (the same
// density, so MIS weights agree). False for delta lamps, misses, and inside a sphere lamp (there the
// lamp is left to NEE alone, whose cosine sampling is not a density over the lamp).
struct LampHit {
    float distance = 0.f;
    Color radiance{0.f};
    float pdf = 0.f;
};
bool lamp_hit(const Lamp& lamp, Vec3 x, Vec3 dir, float tmax, LampHit& hit);
// Whether rays can hit the lamp at all (it has a size).
bool lamp_has_area(const Lamp& lamp);

// One sample of the light a lamp sends towards point x (with shading normal n, used only inside a
// sphere lamp); u1, u2 in [0, 1). Returns an invalid sample when the lamp sends nothing towards x.
LampSample sample_lamp(const Lamp& lamp, Vec3 x, Vec3 n, float u1, float u2);

}  // namespace adrrs
