// An environment map (Blender's Environment Texture on the world, equirectangular): radiance by
// direction, and importance sampling of directions proportional to luminance x sin(theta) on a grid of
// at most 1024 x 512 cells (each cell uniform in (u, v)), so next-event estimation finds a sun in an HDRI.
//
// Directions map like Cycles' direction_to_equirectangular: for the direction d in the map's frame
// (d_map = rotation * d_world), u = 0.5 - atan2(d.y, d.x) / (2 pi), v = 1 - acos(d.z) / pi (v = 1 is up,
// the image's top row); the image's centre column faces +x.
#pragma once

#include <vector>

#include "math.h"
#include "sampling.h"
#include "texture.h"

namespace adrrs {

class EnvironmentMap {
public:
    // rotation: rows of the 3x3 matrix taking world directions into the map's frame (a rotation).
    EnvironmentMap(Texture texture, Color strength, const Vec3 rotation[3]);

    Color eval(Vec3 dir) const;  // radiance arriving from world direction dir (unit)
    float pdf(Vec3 dir) const;  // solid-angle density of sample()
    // A world direction with its radiance and solid-angle pdf; false when the map is black.
    bool sample(float u1, float u2, Vec3& dir, Color& radiance, float& pdf) const;
    // Rough emitted power towards a scene of this radius, for choosing among lights.
    float power(float scene_radius) const;
    bool black() const { return !(total_ > 0.0); }

private:
    Vec3 to_map(Vec3 d) const { return {dot(rows_[0], d), dot(rows_[1], d), dot(rows_[2], d)}; }
    Vec3 to_world(Vec3 d) const { return rows_[0] * d.x + rows_[1] * d.y + rows_[2] * d.z; }

    Texture texture_;
    Color strength_;
    Vec3 rows_[3];
    uint32_t cells_x_ = 0, cells_y_ = 0;  // the sampling grid (rows bottom to top, like the texture)
    Distribution1D rows_dist_;  // marginal over grid rows
    std::vector<Distribution1D> columns_;  // conditional over columns per row
    double total_ = 0.0;
    float mean_radiance_ = 0.f;
};

}  // namespace adrrs
