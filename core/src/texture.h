// Image textures: RGB (or single-channel: an image's alpha, read as grey) texels looked up at a surface's UV
// coordinates, as Blender's Image Texture node does (texel centres at (i + 0.5) / width, v = 0 at the bottom row,
// Linear = bilinear, Closest, Cubic = the cubic B-spline).
//
// 8-bit images keep their bytes (a 4K texture is 48 MiB, not 200). Like Cycles (which keeps sRGB byte
// images "compressed as sRGB"), sRGB bytes are filtered as encoded values and the result decoded with
// the sRGB transfer function; linear bytes are filtered as byte / 255. Float images keep linear floats.
//
// A UDIM (tiled) image is a Texture of tiles: tile 1001 + tu + 10 tv covers [tu, tu + 1) x [tv, tv + 1) of
// UV space and is looked up at the UV minus that offset. As in Cycles the tile is picked by truncating the
// UV towards zero (so u in (-1, 0) still reads the first column), and a UV with no tile reads magenta,
// Cycles' colour for an image it cannot find.
#pragma once

#include <cstdint>
#include <vector>

#include "math.h"

namespace adrrs {

// Blender's extension modes, and Equirect for environment maps (repeat across u, extend along v).
enum class TextureWrap : uint8_t { Repeat, Extend, Clip, Mirror, Equirect };
// Blender's interpolations; Cubic is the uniform cubic B-spline over 4 x 4 texels (Cycles' Cubic, and its
// Smart on the CPU).
enum class TextureFilter : uint8_t { Linear, Closest, Cubic };

class Texture {
public:
    // texels: width * height * channels (3, or 1: grey), rows bottom to top (Blender's order).
    static Texture from_bytes(uint32_t width, uint32_t height, std::vector<uint8_t> texels, bool srgb, TextureWrap wrap,
                              TextureFilter filter, uint32_t channels = 3);
    static Texture from_floats(uint32_t width, uint32_t height, std::vector<float> texels, TextureWrap wrap,
                               TextureFilter filter, uint32_t channels = 3);
    // tiles: (UDIM number in 1001..1999, that tile's texture); numbers need not be contiguous.
    static Texture udim(std::vector<std::pair<uint32_t, Texture>> tiles);

    Color lookup(float u, float v) const;
    // The looked-up colour and its derivatives along u and v: those of the bilinear interpolant (through
    // the sRGB decoding) for Linear, zero for Closest (piecewise constant). Bump maps read heights this way.
    Color lookup_gradient(float u, float v, Color& d_du, Color& d_dv) const;
    Color texel_value(uint32_t x, uint32_t y) const;  // one texel, decoded to linear (no filtering)
    uint32_t width() const { return width_; }
    uint32_t height() const { return height_; }
    size_t bytes() const;
    bool tiled() const { return !tiles_.empty(); }

private:
    Color filtered(float u, float v, Color* d_du = nullptr, Color* d_dv = nullptr) const;  // before sRGB decoding
    Color cubic(float x, float y, Color* d_du, Color* d_dv) const;  // at texel coordinates (x, y)
    const Texture* tile_at(float& u, float& v) const;  // the UDIM tile holding (u, v), made tile-local; or null
    Color texel(int64_t x, int64_t y) const;  // wrapped; black outside for Clip
    int64_t wrap_index(int64_t i, bool along_v) const;  // a texel index in range by the wrap mode; -1: clipped
    Color stored(size_t x, size_t y) const;  // the texel at an index already in range

    uint32_t width_ = 0, height_ = 0, channels_ = 3;
    TextureWrap wrap_ = TextureWrap::Repeat;
    TextureFilter filter_ = TextureFilter::Linear;
    std::vector<uint8_t> bytes_;
    std::vector<float> floats_;
    bool srgb_ = false;
    std::vector<Texture> tiles_;  // a UDIM image's tiles (then the fields above are unused)
    std::vector<int32_t> tile_of_number_;  // UDIM number - 1001 -> index into tiles_, or -1
};

constexpr Color kMissingImageColor{1.f, 0.f, 1.f};

}  // namespace adrrs
