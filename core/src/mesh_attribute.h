// Named per-corner data of a mesh (Blender's colour attributes, generic attributes, extra UV maps), and
// how a shader graph's Attribute node reads them at a point of a triangle, as Cycles' Attribute node does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "math.h"

namespace adrrs {

struct MeshAttribute {
    std::string name;
    int components = 4;  // 1 float, 2 (a UV map), 3 vector, 4 colour with alpha
    std::vector<float> corners;  // 4 floats per triangle corner, 12 per triangle (unused components 0)
};

// What an Attribute node outputs: the colour/vector, the float (Cycles: the mean of a colour's or a
// vector's channels, a UV map's u) or the alpha (1 for data without one).
enum class AttributeOutput : uint8_t { Color, Float, Alpha };

// The attributes of the mesh a point lies on, and where on which triangle.
struct SurfaceAttributes {
    const std::vector<MeshAttribute>* list = nullptr;
    uint32_t triangle = 0;
    float b1 = 0.f, b2 = 0.f;  // barycentrics of the triangle's second and third corners

    // The named attribute's value there; an attribute the mesh lacks reads 0 (its alpha 1), as in Cycles.
    Color read(const std::string& name, AttributeOutput output) const {
        const MeshAttribute* a = nullptr;
        if (list)
            for (const MeshAttribute& m : *list)
                if (m.name == name) {
                    a = &m;
                    break;
                }
        if (!a) return output == AttributeOutput::Alpha ? Color(1.f) : Color(0.f);
        const float* c = &a->corners[12 * size_t(triangle)];
        const float b0 = 1.f - b1 - b2;
        float v[4];
        for (int k = 0; k < 4; ++k) v[k] = c[k] * b0 + c[4 + k] * b1 + c[8 + k] * b2;
        switch (output) {
            case AttributeOutput::Alpha:
                return Color(a->components == 4 ? v[3] : 1.f);
            case AttributeOutput::Float:
                return Color(a->components == 1 || a->components == 2 ? v[0] : (v[0] + v[1] + v[2]) * (1.f / 3.f));
            case AttributeOutput::Color:
                break;
        }
        return a->components == 1 ? Color(v[0]) : Color(v[0], v[1], v[2]);
    }
};

}  // namespace adrrs
