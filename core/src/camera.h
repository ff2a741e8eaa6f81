// Cameras, following Blender's conventions so the add-on can pass its values through unchanged:
// camera space looks down -Z with +Y up; the field of view (or orthographic scale) spans the sensor-fit
// axis; shift moves the image plane in units of that same span; clipping distances are measured along
// the view axis (planes, not spheres). Raster coordinates: x right, y down, (0, 0) the top-left corner.
#pragma once

#include <cstdint>
#include <string>

#include "math.h"

namespace adrrs {

enum class Projection : uint8_t { Perspective, Orthographic, Panoramic };
// Blender's panoramic camera types (Camera > Panorama Type), mapped as Cycles maps them.
enum class PanoramaType : uint8_t {
    Equirectangular,
    FisheyeEquidistant,
    FisheyeEquisolid,
    FisheyeLensPolynomial,
    MirrorBall,
    EquiangularCubemapFace,
    CentralCylindrical
};
enum class SensorFit : uint8_t { Auto, Horizontal, Vertical };

struct CameraRay {
    Vec3 origin, dir;  // dir is unit length
    float tnear = 0.f, tfar = kInfinity;
    bool valid = true;  // false: no ray (outside a fisheye's circle or a mirror ball): the sample is black
};

struct Camera {
    Projection projection = Projection::Perspective;
    Transform camera_to_world;  // rotation + translation; any scale is ignored
    float fov = 0.8575f;  // radians across the fit axis (Blender's 50 mm lens on a 36 mm sensor)
    float ortho_scale = 7.f;  // scene units across the fit axis
    SensorFit sensor_fit = SensorFit::Auto;
    float shift_x = 0.f, shift_y = 0.f;
    float clip_start = 0.1f, clip_end = 1000.f;
    uint32_t width = 640, height = 480;
    // A pixel's height over its width (Blender's pixel aspect Y / X): the frame spans width x
    // (height * pixel_aspect) in square units, which is what the sensor fit and the spans follow.
    float pixel_aspect = 1.f;
    // Panoramic cameras: the frame, as the unit square (u right, v up) moved by the shift, mapped to
    // directions. Clipping is along each ray (a sphere, not planes), Z depth the distance; depth of field
    // focuses on the sphere of radius focus_distance.
    PanoramaType panorama = PanoramaType::FisheyeEquisolid;
    // Where the frame's left, bottom, right and top edges lie in its unit square: (0, 0, 1, 1) for a
    // render; the viewport looking through the camera maps its region's edges (Cycles' viewplane there).
    float panorama_frame[4] = {0.f, 0.f, 1.f, 1.f};
    // Equirectangular and central cylindrical: the longitudes (radians) at the frame's left and right.
    float longitude_min = -kPi, longitude_max = kPi;
    float latitude_min = -0.5f * kPi, latitude_max = 0.5f * kPi;  // equirectangular: bottom and top
    float cylinder_height_min = -1.f, cylinder_height_max = 1.f;  // central cylindrical: over its radius
    float fisheye_fov = kPi;  // radians: the widest angle a fisheye sees (equidistant: the circle's)
    float fisheye_lens = 10.5f;  // equisolid: focal length, mm
    float sensor_width = 36.f, sensor_height = 24.f;  // equisolid and lens polynomial: the frame in mm
    float fisheye_polynomial[5] = {0.f, 0.f, 0.f, 0.f, 0.f};  // lens polynomial: angle(r mm) = -sum k_i r^i
    // Depth of field: a thin lens of this radius (scene units; 0: a pinhole) in the camera's plane,
    // sharp at focus_distance along the view axis (Blender's f-stop: radius = focal length / (2 f-stop)
    // for perspective, 1 / (2 f-stop) for orthographic cameras). The aperture's shape: aperture.h; its
    // x extent is divided by aperture_ratio (anamorphic bokeh, as Blender's Ratio).
    float aperture_radius = 0.f;
    float focus_distance = 10.f;
    uint32_t aperture_blades = 0;  // below 3: a disc
    float aperture_rotation = 0.f;  // radians
    float aperture_ratio = 1.f;
    // Render border in pixels, [x0, x1) x [y0, y1) in raster coordinates; the image covers just this.
    uint32_t border_x0 = 0, border_y0 = 0, border_x1 = 0, border_y1 = 0;  // x1 == 0: whole frame

    // Throws std::invalid_argument naming the bad field; fills in the border default.
    void validate();

    // The same rays for every pixel (all the user-facing fields equal).
    bool same_view(const Camera& o) const {
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c)
                if (camera_to_world.m[r][c] != o.camera_to_world.m[r][c]) return false;
        return projection == o.projection && fov == o.fov && ortho_scale == o.ortho_scale &&
               sensor_fit == o.sensor_fit && shift_x == o.shift_x && shift_y == o.shift_y &&
               clip_start == o.clip_start && clip_end == o.clip_end && aperture_radius == o.aperture_radius &&
               focus_distance == o.focus_distance && aperture_blades == o.aperture_blades &&
               aperture_rotation == o.aperture_rotation && aperture_ratio == o.aperture_ratio && width == o.width &&
               height == o.height && pixel_aspect == o.pixel_aspect && border_x0 == o.border_x0 &&
               border_y0 == o.border_y0 && border_x1 == o.border_x1 && border_y1 == o.border_y1 &&
               (projection != Projection::Panoramic || same_panorama(o));
    }
    bool same_panorama(const Camera& o) const {
        for (int i = 0; i < 5; ++i)
            if (fisheye_polynomial[i] != o.fisheye_polynomial[i]) return false;
        for (int i = 0; i < 4; ++i)
            if (panorama_frame[i] != o.panorama_frame[i]) return false;
        return panorama == o.panorama && longitude_min == o.longitude_min && longitude_max == o.longitude_max &&
               latitude_min == o.latitude_min && latitude_max == o.latitude_max && fisheye_fov == o.fisheye_fov &&
               fisheye_lens == o.fisheye_lens && sensor_width == o.sensor_width && sensor_height == o.sensor_height &&
               cylinder_height_min == o.cylinder_height_min && cylinder_height_max == o.cylinder_height_max;
    }
    uint32_t image_width() const { return border_x1 - border_x0; }
    uint32_t image_height() const { return border_y1 - border_y0; }

    // Ray through raster position (x, y) (continuous, pixel (i, j) covers [i, i+1) x [j, j+1)) from the
    // centre of the lens: the pinhole camera's ray.
    CameraRay generate_ray(float x, float y) const { return generate_ray(x, y, 0.5f, 0.5f); }
    // The same from the aperture point (lens_u, lens_v) in [0, 1)^2 selects (aperture.h); without
    // depth of field every lens point is the centre.
    CameraRay generate_ray(float x, float y, float lens_u, float lens_v) const;
    bool has_depth_of_field() const { return aperture_radius > 0.f; }
    // Cycles' Z depth: a point's distance along the view axis (a panoramic camera's: from the camera).
    float view_depth(Vec3 p) const {
        return projection == Projection::Panoramic ? length(p - origin_) : -dot(p - origin_, back_);
    }
    // Distance of a point from the camera as Cycles' mist measures it: from the camera's position, or
    // along the view axis for an orthographic camera (whose rays do not start at one point).
    float distance(Vec3 p) const {
        return projection == Projection::Orthographic ? std::fabs(view_depth(p)) : length(p - origin_);
    }
    // A world direction in camera space with z forward (Cycles' camera space: x right, y up, z forward).
    Vec3 to_camera_forward(Vec3 d) const { return Vec3(dot(d, right_), dot(d, up_), -dot(d, back_)); }

private:
    // A panoramic camera's direction at frame coordinates (u, v) (unit square, v up), in the camera's
    // (right, up, forward) components; false where the panorama has none.
    bool panorama_direction(float u, float v, Vec3& local) const;
    CameraRay panoramic_ray(float x, float y, float lens_u, float lens_v) const;
    Vec3 right_, up_, back_, origin_;
    float span_x_ = 1.f, span_y_ = 1.f, shift_span_ = 1.f;
};

}  // namespace adrrs
