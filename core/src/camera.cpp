#include "camera.h"

#include <stdexcept>

#include "aperture.h"

namespace adrrs {

void Camera::validate() {
    auto fail = [](const std::string& what) { throw std::invalid_argument("camera: " + what); };
    if (width == 0 || height == 0) fail("resolution must be at least 1x1");
    if (width > 65536 || height > 65536) fail("resolution above 65536 pixels per side");
    if (projection == Projection::Perspective && !(fov > 0.f && fov < kPi))
        fail("fov must be in (0, pi) radians, got " + std::to_string(fov));
    if (projection == Projection::Orthographic && !(ortho_scale > 0.f && std::isfinite(ortho_scale)))
        fail("ortho_scale must be positive, got " + std::to_string(ortho_scale));
    if (!std::isfinite(shift_x) || !std::isfinite(shift_y)) fail("shift must be finite");
    if (projection == Projection::Panoramic) {
        const float angles[] = {longitude_min, longitude_max, latitude_min, latitude_max};
        for (float a : angles)
            if (!std::isfinite(a)) fail("panorama longitudes and latitudes must be finite");
        if (!std::isfinite(cylinder_height_min) || !std::isfinite(cylinder_height_max))
            fail("the central cylinder's heights must be finite");
        for (float f : panorama_frame)
            if (!std::isfinite(f)) fail("panorama_frame must be finite");
        if (!(fisheye_fov > 0.f && std::isfinite(fisheye_fov)))  // Blender allows up to 10 pi
            fail("fisheye_fov must be positive, got " + std::to_string(fisheye_fov));
        if (!(fisheye_lens > 0.f && std::isfinite(fisheye_lens)))
            fail("fisheye_lens must be positive, got " + std::to_string(fisheye_lens));
        if (!(sensor_width > 0.f && std::isfinite(sensor_width)) ||
            !(sensor_height > 0.f && std::isfinite(sensor_height)))
            fail("the panorama's sensor must have a positive width and height");
        for (float k : fisheye_polynomial)
            if (!std::isfinite(k)) fail("fisheye polynomial coefficients must be finite");
    }
    if (!(pixel_aspect > 0.f && std::isfinite(pixel_aspect)))
        fail("pixel_aspect must be positive, got " + std::to_string(pixel_aspect));
    if (!(clip_start >= 0.f) || !(clip_end > clip_start))
        fail("clipping needs 0 <= clip_start < clip_end, got " + std::to_string(clip_start) + ", " +
             std::to_string(clip_end));
    if (!(aperture_radius >= 0.f && std::isfinite(aperture_radius)))
        fail("aperture_radius must be 0 (no depth of field) or positive, got " + std::to_string(aperture_radius));
    if (aperture_radius > 0.f) {
        if (!(focus_distance > 0.f && std::isfinite(focus_distance)))
            fail("focus_distance must be positive with depth of field, got " + std::to_string(focus_distance));
        if (!(aperture_ratio > 0.f && std::isfinite(aperture_ratio)))
            fail("aperture_ratio must be positive, got " + std::to_string(aperture_ratio));
        if (!std::isfinite(aperture_rotation)) fail("aperture_rotation must be finite");
    }
    if (border_x1 == 0 && border_y1 == 0) {
        border_x0 = border_y0 = 0;
        border_x1 = width;
        border_y1 = height;
    }
    if (!(border_x0 < border_x1 && border_x1 <= width && border_y0 < border_y1 && border_y1 <= height))
        fail("border must be a non-empty pixel rectangle inside the frame");

    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            if (!std::isfinite(camera_to_world.m[r][c])) fail("matrix is not finite");
    const Vec3 x{camera_to_world.m[0][0], camera_to_world.m[1][0], camera_to_world.m[2][0]};
    const Vec3 y{camera_to_world.m[0][1], camera_to_world.m[1][1], camera_to_world.m[2][1]};
    const Vec3 z{camera_to_world.m[0][2], camera_to_world.m[1][2], camera_to_world.m[2][2]};
    if (!(length(x) > 0.f && length(y) > 0.f && length(z) > 0.f)) fail("matrix has a zero axis");
    right_ = normalize(x);
    up_ = normalize(y);
    back_ = normalize(z);
    origin_ = {camera_to_world.m[0][3], camera_to_world.m[1][3], camera_to_world.m[2][3]};

    // Blender's viewplane: the frame is width wide and height * pixel_aspect high, and Auto fits the
    // sensor to the wider of the two.
    const float frame_height = float(height) * pixel_aspect;
    const float aspect = float(width) / frame_height;
    const bool horizontal =
        sensor_fit == SensorFit::Horizontal || (sensor_fit == SensorFit::Auto && float(width) >= frame_height);
    const float span = projection == Projection::Perspective ? 2.f * std::tan(0.5f * fov) : ortho_scale;
    span_x_ = horizontal ? span : span * aspect;
    span_y_ = horizontal ? span / aspect : span;
    shift_span_ = span;
}

bool Camera::panorama_direction(float u, float v, Vec3& local) const {
    // A fisheye's direction at polar angle theta from the view axis, towards (du, dv) on the frame.
    auto fisheye = [&](float du, float dv, float r, float theta) {
        const float s = std::sin(theta), c = r > 0.f ? 1.f / r : 0.f;
        local = Vec3(du * c * s, dv * c * s, std::cos(theta));
        return true;
    };
    switch (panorama) {
        case PanoramaType::Equirectangular: {
            const float lon = longitude_min + (longitude_max - longitude_min) * u;
            const float lat = latitude_min + (latitude_max - latitude_min) * v;
            local = Vec3(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon));
            return true;
        }
        case PanoramaType::FisheyeEquidistant: {  // the circle spans the frame's unit square
            const float du = 2.f * u - 1.f, dv = 2.f * v - 1.f, r = std::sqrt(du * du + dv * dv);
            return r <= 1.f && fisheye(du, dv, r, 0.5f * r * fisheye_fov);
        }
        case PanoramaType::FisheyeEquisolid: {
            const float du = (u - 0.5f) * sensor_width, dv = (v - 0.5f) * sensor_height;
            const float r = std::sqrt(du * du + dv * dv);
            if (r > 2.f * fisheye_lens * std::sin(0.25f * fisheye_fov)) return false;
            return fisheye(du, dv, r, 2.f * std::asin(std::min(1.f, r / (2.f * fisheye_lens))));
        }
        case PanoramaType::FisheyeLensPolynomial: {
            const float du = (u - 0.5f) * sensor_width, dv = (v - 0.5f) * sensor_height;
            const float r = std::sqrt(du * du + dv * dv);
            const float* k = fisheye_polynomial;
            const float theta = -(k[0] + r * (k[1] + r * (k[2] + r * (k[3] + r * k[4]))));
            return std::fabs(theta) <= 0.5f * fisheye_fov && fisheye(du, dv, r, theta);
        }
        case PanoramaType::MirrorBall: {  // the view reflected off a ball filling the frame's unit square
            const float x = 2.f * u - 1.f, z = 2.f * v - 1.f;
            if (x * x + z * z > 1.f) return false;
            const float s = std::sqrt(std::max(0.f, 1.f - x * x - z * z));  // the ball's normal towards the view
            local = Vec3(2.f * s * x, 2.f * s * z, 2.f * s * s - 1.f);
            return true;
        }
        case PanoramaType::EquiangularCubemapFace:
            local = normalize(Vec3(std::tan((u - 0.5f) * 0.5f * kPi), std::tan((v - 0.5f) * 0.5f * kPi), 1.f));
            return true;
        case PanoramaType::CentralCylindrical: {  // a cylinder around the up axis, seen from its centre
            const float lon = longitude_min + (longitude_max - longitude_min) * u;
            const float h = cylinder_height_min + (cylinder_height_max - cylinder_height_min) * v;
            local = normalize(Vec3(std::sin(lon), h, std::cos(lon)));
            return true;
        }
    }
    return false;
}

CameraRay Camera::panoramic_ray(float x, float y, float lens_u, float lens_v) const {
    // Cycles' panoramic frame: the unit square (v up), moved by the shift, whatever the image's shape.
    const float* f = panorama_frame;
    const float u = f[0] + (f[2] - f[0]) * (x / float(width)) + shift_x;
    const float v = f[1] + (f[3] - f[1]) * (1.f - y / float(height)) + shift_y;
    CameraRay ray;
    Vec3 local;
    if (!panorama_direction(u, v, local) || !is_finite(local)) {
        ray.valid = false;
        ray.origin = origin_;
        ray.dir = -back_;
        return ray;
    }
    Vec3 origin = origin_, d = normalize(right_ * local.x + up_ * local.y - back_ * local.z);
    if (aperture_radius > 0.f) {
        // The lens lies across the ray, its first axis as near the view axis as it can be (Cycles'
        // choice; the mirror ball's camera looks along its own first axis, the camera's right).
        const Vec3 axis = panorama == PanoramaType::MirrorBall ? right_ : -back_;
        Vec3 across = axis - d * dot(axis, d);
        if (!(dot(across, across) > 1e-12f)) across = up_ - d * dot(up_, d);  // a ray along that axis itself
        const Vec3 lens_x = normalize(across);
        const Vec3 lens_y = panorama == PanoramaType::MirrorBall ? cross(lens_x, d) : cross(d, lens_x);
        const AperturePoint a = sample_aperture(aperture_blades, aperture_rotation, lens_u, lens_v);
        const Vec3 focus = origin + d * focus_distance;
        origin = origin + lens_x * (a.x * aperture_radius / aperture_ratio) + lens_y * (a.y * aperture_radius);
        d = normalize(focus - origin);
    }
    ray.origin = origin;
    ray.dir = d;
    ray.tnear = clip_start;  // along the ray, as Cycles clips panoramas
    ray.tfar = clip_end;
    return ray;
}

CameraRay Camera::generate_ray(float x, float y, float lens_u, float lens_v) const {
    if (projection == Projection::Panoramic) return panoramic_ray(x, y, lens_u, lens_v);
    const float sx = (x / float(width) - 0.5f) * span_x_ + shift_x * shift_span_;
    const float sy = (0.5f - y / float(height)) * span_y_ + shift_y * shift_span_;
    // The pinhole ray: from the camera's centre (perspective) or from its plane (orthographic), with a
    // direction whose component along the view axis is 1.
    Vec3 origin = origin_, d = right_ * sx + up_ * sy - back_;
    if (projection == Projection::Orthographic) {
        origin = origin_ + right_ * sx + up_ * sy;
        d = -back_;
    }
    if (aperture_radius > 0.f) {
        // Every ray through the lens meets the pinhole ray where it crosses the plane of focus.
        const AperturePoint a = sample_aperture(aperture_blades, aperture_rotation, lens_u, lens_v);
        const Vec3 focus = origin + d * focus_distance;
        origin = origin + right_ * (a.x * aperture_radius / aperture_ratio) + up_ * (a.y * aperture_radius);
        d = (focus - origin) / focus_distance;
    }
    // Clipping planes are along the view axis: along the unit ray, view depth grows by 1/|d| per unit
    // (the orthographic pinhole's d is the unit view axis already: kept exact).
    const bool unit = projection == Projection::Orthographic && aperture_radius == 0.f;
    const float inv_len = unit ? 1.f : 1.f / length(d);
    CameraRay ray;
    ray.origin = origin;
    ray.dir = d * inv_len;
    ray.tnear = clip_start / inv_len;
    ray.tfar = clip_end / inv_len;
    return ray;
}

}  // namespace adrrs
