// Embree 4 adapter. The declarations below are the subset of the Embree 4 C API this renderer uses,
// written from Embree's API documentation (types, enum values and signatures); no Embree header is used,
// so the core builds without an Embree SDK and binds to whichever libembree4 the Python side points at.
#include "embree_adapter.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstddef>
#include <mutex>
#include <stdexcept>
#include <sys/types.h>
#include <unordered_map>

namespace adrrs {

namespace {

// ---- Embree 4 API subset -------------------------------------------------------------------------

using RTCDevice = struct RTCDeviceTy*;
using RTCScene = struct RTCSceneTy*;
using RTCGeometry = struct RTCGeometryTy*;

enum RTCError : int { RTC_ERROR_NONE = 0 };
enum RTCDeviceProperty : int {
    RTC_DEVICE_PROPERTY_VERSION = 0,
    RTC_DEVICE_PROPERTY_VERSION_MAJOR = 1,
    RTC_DEVICE_PROPERTY_VERSION_MINOR = 2,
    RTC_DEVICE_PROPERTY_VERSION_PATCH = 3,
};
enum RTCGeometryType : int { RTC_GEOMETRY_TYPE_TRIANGLE = 0, RTC_GEOMETRY_TYPE_INSTANCE = 121 };
enum RTCBufferType : int { RTC_BUFFER_TYPE_INDEX = 0, RTC_BUFFER_TYPE_VERTEX = 1 };
enum RTCFormat : int {
    RTC_FORMAT_UINT3 = 0x5003,
    RTC_FORMAT_FLOAT3 = 0x9003,
    RTC_FORMAT_FLOAT3X4_ROW_MAJOR = 0x9134,
};
enum RTCSceneFlags : int { RTC_SCENE_FLAG_ROBUST = 1 << 2 };
enum RTCBuildQuality : int { RTC_BUILD_QUALITY_HIGH = 2 };
constexpr unsigned kInvalidGeometryId = ~0u;

struct alignas(16) EmbreeRay {
    float org_x, org_y, org_z, tnear;
    float dir_x, dir_y, dir_z, time;
    float tfar;
    unsigned mask, id, flags;
};

// RTCHit ends with instID[L] (and, in builds with instance arrays, instPrimID[L]) where L is the
// library's compile-time instancing depth. We read only fields whose offsets do not depend on L and
// leave room after instID[0] so a library built with a deeper L cannot write past our struct.
struct alignas(16) EmbreeHit {
    float Ng_x, Ng_y, Ng_z;
    float u, v;
    unsigned primID, geomID;
    unsigned instID0;
    unsigned reserved[24];
};

struct alignas(16) EmbreeRayHit {
    EmbreeRay ray;
    EmbreeHit hit;
};
static_assert(offsetof(EmbreeRayHit, hit) == 48, "RTCRayHit layout: hit follows the 48-byte ray");
static_assert(offsetof(EmbreeHit, instID0) == 28, "RTCHit layout: instID[0] at byte 28");

// The 8-wide packets: the same fields, each an array over the packet's lanes (structure of arrays).
// RTCHit8 ends with instID[L][8] (and instPrimID[L][8] in builds with instance arrays): as above,
// room for a deeper L after the lanes of instID[0]. Eight, not sixteen: on recorded tracer rays (AVX2,
// `bench rays`-style replay) packets of 8 ran 1.09-1.13x the one-ray calls, packets of 16 0.90-0.98x.
constexpr int kLanes = 8;
struct alignas(64) EmbreeRay8 {
    float org_x[kLanes], org_y[kLanes], org_z[kLanes], tnear[kLanes];
    float dir_x[kLanes], dir_y[kLanes], dir_z[kLanes], time[kLanes];
    float tfar[kLanes];
    unsigned mask[kLanes], id[kLanes], flags[kLanes];
};
struct alignas(64) EmbreeHit8 {
    float Ng_x[kLanes], Ng_y[kLanes], Ng_z[kLanes];
    float u[kLanes], v[kLanes];
    unsigned primID[kLanes], geomID[kLanes];
    unsigned instID0[kLanes];
    unsigned reserved[32 * kLanes];
};
struct alignas(64) EmbreeRayHit8 {
    EmbreeRay8 ray;
    EmbreeHit8 hit;
};
static_assert(offsetof(EmbreeRayHit8, hit) == 12 * 4 * kLanes, "RTCRayHit8 layout: hit follows the ray's lanes");
static_assert(offsetof(EmbreeHit8, instID0) == 7 * 4 * kLanes, "RTCHit8 layout: instID[0] after 7 fields");

using RTCErrorFunction = void (*)(void* user, RTCError code, const char* message);

}  // namespace

struct EmbreeApi {
    void* handle = nullptr;
    std::string description;
    RTCDevice device = nullptr;

    RTCDevice (*rtcNewDevice)(const char*);
    void (*rtcReleaseDevice)(RTCDevice);
    RTCError (*rtcGetDeviceError)(RTCDevice);
    void (*rtcSetDeviceErrorFunction)(RTCDevice, RTCErrorFunction, void*);
    ssize_t (*rtcGetDeviceProperty)(RTCDevice, RTCDeviceProperty);
    RTCScene (*rtcNewScene)(RTCDevice);
    void (*rtcReleaseScene)(RTCScene);
    void (*rtcSetSceneFlags)(RTCScene, RTCSceneFlags);
    void (*rtcSetSceneBuildQuality)(RTCScene, RTCBuildQuality);
    void (*rtcCommitScene)(RTCScene);
    RTCGeometry (*rtcNewGeometry)(RTCDevice, RTCGeometryType);
    void* (*rtcSetNewGeometryBuffer)(RTCGeometry, RTCBufferType, unsigned, RTCFormat, size_t, size_t);
    void (*rtcSetGeometryInstancedScene)(RTCGeometry, RTCScene);
    void (*rtcSetGeometryTransform)(RTCGeometry, unsigned, RTCFormat, const void*);
    void (*rtcCommitGeometry)(RTCGeometry);
    unsigned (*rtcAttachGeometry)(RTCScene, RTCGeometry);
    void (*rtcReleaseGeometry)(RTCGeometry);
    void (*rtcIntersect1)(RTCScene, EmbreeRayHit*, void*);
    void (*rtcOccluded1)(RTCScene, EmbreeRay*, void*);
    void (*rtcIntersect8)(const int*, RTCScene, EmbreeRayHit8*, void*);
    void (*rtcOccluded8)(const int*, RTCScene, EmbreeRay8*, void*);
};

namespace {

std::mutex g_load_mutex;
EmbreeApi* g_api = nullptr;  // loaded once, lives for the process (unloading Embree is never safe mid-render)

std::mutex g_error_mutex;
std::string g_last_error;

void on_embree_error(void*, RTCError code, const char* message) {
    std::lock_guard<std::mutex> lock(g_error_mutex);
    g_last_error = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "(no message)");
}

void throw_if_embree_failed(const EmbreeApi& api, const char* what) {
    const RTCError code = api.rtcGetDeviceError(api.device);
    if (code == RTC_ERROR_NONE) return;
    std::lock_guard<std::mutex> lock(g_error_mutex);
    throw std::runtime_error(std::string(what) + " failed: " +
                             (g_last_error.empty() ? "Embree error " + std::to_string(int(code)) : g_last_error));
}

template <typename Fn>
void bind_symbol(void* handle, const char* name, Fn& fn, const std::string& path) {
    void* sym = dlsym(handle, name);
    if (!sym)
        throw std::runtime_error("the library " + path + " has no symbol " + name +
                                 "; it is not an Embree 4 library (install embreex==4.4.0.post1)");
    fn = reinterpret_cast<Fn>(sym);
}

const EmbreeApi& api() {
    std::lock_guard<std::mutex> lock(g_load_mutex);
    if (!g_api) throw std::runtime_error("Embree is not loaded: call adrrs_core.load_embree() first");
    return *g_api;
}

}  // namespace

std::string load_embree(const std::string& path) {
    std::lock_guard<std::mutex> lock(g_load_mutex);
    if (g_api) return g_api->description;
    if (path.empty()) throw std::runtime_error("no Embree library path given");

#ifdef ADRRS_SANITIZE
    // The sanitizer runtime refuses RTLD_DEEPBIND; sanitizer runs are plain Python processes, where no
    // other Embree is loaded, so binding to our own symbols first is not needed there.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
#else
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
#endif
    if (!handle) {
        const char* err = dlerror();
        throw std::runtime_error("cannot load Embree 4 from " + path + ": " + (err ? err : "unknown dlopen error"));
    }
    auto loaded = std::make_unique<EmbreeApi>();
    try {
        EmbreeApi& a = *loaded;
        a.handle = handle;
        bind_symbol(handle, "rtcNewDevice", a.rtcNewDevice, path);
        bind_symbol(handle, "rtcReleaseDevice", a.rtcReleaseDevice, path);
        bind_symbol(handle, "rtcGetDeviceError", a.rtcGetDeviceError, path);
        bind_symbol(handle, "rtcSetDeviceErrorFunction", a.rtcSetDeviceErrorFunction, path);
        bind_symbol(handle, "rtcGetDeviceProperty", a.rtcGetDeviceProperty, path);
        bind_symbol(handle, "rtcNewScene", a.rtcNewScene, path);
        bind_symbol(handle, "rtcReleaseScene", a.rtcReleaseScene, path);
        bind_symbol(handle, "rtcSetSceneFlags", a.rtcSetSceneFlags, path);
        bind_symbol(handle, "rtcSetSceneBuildQuality", a.rtcSetSceneBuildQuality, path);
        bind_symbol(handle, "rtcCommitScene", a.rtcCommitScene, path);
        bind_symbol(handle, "rtcNewGeometry", a.rtcNewGeometry, path);
        bind_symbol(handle, "rtcSetNewGeometryBuffer", a.rtcSetNewGeometryBuffer, path);
        bind_symbol(handle, "rtcSetGeometryInstancedScene", a.rtcSetGeometryInstancedScene, path);
        bind_symbol(handle, "rtcSetGeometryTransform", a.rtcSetGeometryTransform, path);
        bind_symbol(handle, "rtcCommitGeometry", a.rtcCommitGeometry, path);
        bind_symbol(handle, "rtcAttachGeometry", a.rtcAttachGeometry, path);
        bind_symbol(handle, "rtcReleaseGeometry", a.rtcReleaseGeometry, path);
        bind_symbol(handle, "rtcIntersect1", a.rtcIntersect1, path);
        bind_symbol(handle, "rtcOccluded1", a.rtcOccluded1, path);
        bind_symbol(handle, "rtcIntersect8", a.rtcIntersect8, path);
        bind_symbol(handle, "rtcOccluded8", a.rtcOccluded8, path);

        a.device = a.rtcNewDevice("verbose=0");
        if (!a.device)
            throw std::runtime_error("Embree from " + path + " could not create a device (unsupported CPU?)");
        a.rtcSetDeviceErrorFunction(a.device, on_embree_error, nullptr);
        const long major = long(a.rtcGetDeviceProperty(a.device, RTC_DEVICE_PROPERTY_VERSION_MAJOR));
        const long minor = long(a.rtcGetDeviceProperty(a.device, RTC_DEVICE_PROPERTY_VERSION_MINOR));
        const long patch = long(a.rtcGetDeviceProperty(a.device, RTC_DEVICE_PROPERTY_VERSION_PATCH));
        if (major < 4) {
            a.rtcReleaseDevice(a.device);
            throw std::runtime_error("the library " + path + " is Embree " + std::to_string(major) + "." +
                                     std::to_string(minor) + "; Embree 4.0 or newer is required");
        }
        a.description = "Embree " + std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(patch) +
                        " (" + path + ")";
    } catch (...) {
        dlclose(handle);
        throw;
    }
    g_api = loaded.release();
    return g_api->description;
}

// ---- Accelerator ----------------------------------------------------------------------------------

struct Accelerator::Impl {
    const EmbreeApi* api = nullptr;
    RTCScene top = nullptr;
    std::vector<RTCScene> mesh_scenes;  // per mesh; null when the mesh is baked or unused
    std::vector<uint32_t> instance_of_geom;  // top-level geometry id -> our instance index

    ~Impl() {
        if (!api) return;
        if (top) api->rtcReleaseScene(top);
        for (RTCScene s : mesh_scenes)
            if (s) api->rtcReleaseScene(s);
    }

    RTCGeometry make_triangles(const AccelMesh& mesh, const Transform* bake) const {
        RTCGeometry geom = api->rtcNewGeometry(api->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        if (!geom) throw_if_embree_failed(*api, "creating a triangle geometry");
        // Embree allocates these buffers with the padding its SIMD loads need.
        auto* verts = static_cast<float*>(api->rtcSetNewGeometryBuffer(
            geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.num_vertices));
        auto* tris = static_cast<uint32_t*>(api->rtcSetNewGeometryBuffer(
            geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.num_triangles));
        if (!verts || !tris) {
            api->rtcReleaseGeometry(geom);
            throw_if_embree_failed(*api, "allocating geometry buffers");
            throw std::runtime_error("Embree could not allocate geometry buffers");
        }
        for (size_t i = 0; i < mesh.num_vertices; ++i) {
            // The same Transform::point the shading code uses, so baked hits match shading exactly.
            const Vec3 p = bake ? bake->point(mesh.positions[i]) : mesh.positions[i];
            verts[3 * i + 0] = p.x;
            verts[3 * i + 1] = p.y;
            verts[3 * i + 2] = p.z;
        }
        std::copy(mesh.indices, mesh.indices + 3 * mesh.num_triangles, tris);
        api->rtcCommitGeometry(geom);
        return geom;
    }

    RTCScene new_scene() const {
        RTCScene s = api->rtcNewScene(api->device);
        if (!s) throw_if_embree_failed(*api, "creating a scene");
        // Robust (watertight) traversal: without it 1.4% of rays aimed at a closed box's edges slipped
        // out between two triangles (test_embree_crosscheck.py); it costs ~15% of a Cornell-box render.
        api->rtcSetSceneFlags(s, RTC_SCENE_FLAG_ROBUST);
        api->rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_HIGH);
        return s;
    }
};

Accelerator::Accelerator(const std::vector<AccelMesh>& meshes, const std::vector<AccelInstance>& instances)
    : impl_(std::make_unique<Impl>()) {
    Impl& im = *impl_;
    im.api = &api();
    const EmbreeApi& a = *im.api;

    std::vector<uint32_t> uses(meshes.size(), 0);
    for (const AccelInstance& inst : instances) ++uses[inst.mesh];

    im.top = im.new_scene();
    im.mesh_scenes.assign(meshes.size(), nullptr);
    for (size_t m = 0; m < meshes.size(); ++m) {
        if (uses[m] < 2 || meshes[m].num_triangles == 0) continue;
        RTCScene s = im.new_scene();
        im.mesh_scenes[m] = s;
        RTCGeometry g = im.make_triangles(meshes[m], nullptr);
        a.rtcAttachGeometry(s, g);
        a.rtcReleaseGeometry(g);
        a.rtcCommitScene(s);
        throw_if_embree_failed(a, "building a mesh BVH");
        ++shared_;
    }

    for (size_t i = 0; i < instances.size(); ++i) {
        const AccelInstance& inst = instances[i];
        const AccelMesh& mesh = meshes[inst.mesh];
        if (mesh.num_triangles == 0) continue;
        RTCGeometry g;
        if (im.mesh_scenes[inst.mesh]) {
            g = a.rtcNewGeometry(a.device, RTC_GEOMETRY_TYPE_INSTANCE);
            if (!g) throw_if_embree_failed(a, "creating an instance");
            a.rtcSetGeometryInstancedScene(g, im.mesh_scenes[inst.mesh]);
            a.rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, &inst.object_to_world.m[0][0]);
            a.rtcCommitGeometry(g);
        } else {
            g = im.make_triangles(mesh, &inst.object_to_world);
            ++baked_;
        }
        const unsigned id = a.rtcAttachGeometry(im.top, g);
        a.rtcReleaseGeometry(g);
        if (id >= im.instance_of_geom.size()) im.instance_of_geom.resize(id + 1, ~0u);
        im.instance_of_geom[id] = uint32_t(i);
    }
    a.rtcCommitScene(im.top);
    throw_if_embree_failed(a, "building the scene BVH");
}

Accelerator::~Accelerator() = default;

namespace {
inline bool valid_query(Vec3 o, Vec3 d, float tnear, float tfar) {
    // Embree's behaviour for NaN/Inf rays is undefined; such rays simply miss.
    return is_finite(o) && is_finite(d) && (d.x != 0.f || d.y != 0.f || d.z != 0.f) && tnear >= 0.f && tnear <= tfar &&
           !std::isnan(tfar);
}
}  // namespace

bool Accelerator::intersect(Vec3 o, Vec3 d, float tnear, float tfar, RayHit& out) const {
    if (!valid_query(o, d, tnear, tfar)) return false;
    EmbreeRayHit rh;
    rh.ray = {o.x, o.y, o.z, tnear, d.x, d.y, d.z, 0.f, tfar, ~0u, 0u, 0u};
    rh.hit.geomID = kInvalidGeometryId;
    rh.hit.instID0 = kInvalidGeometryId;
    impl_->api->rtcIntersect1(impl_->top, &rh, nullptr);
    if (rh.hit.geomID == kInvalidGeometryId) return false;
    const unsigned top_id = rh.hit.instID0 != kInvalidGeometryId ? rh.hit.instID0 : rh.hit.geomID;
    out.t = rh.ray.tfar;
    out.u = rh.hit.u;
    out.v = rh.hit.v;
    out.triangle = rh.hit.primID;
    out.instance = impl_->instance_of_geom[top_id];
    return true;
}

bool Accelerator::occluded(Vec3 o, Vec3 d, float tnear, float tfar) const {
    if (!valid_query(o, d, tnear, tfar)) return false;
    EmbreeRay r = {o.x, o.y, o.z, tnear, d.x, d.y, d.z, 0.f, tfar, ~0u, 0u, 0u};
    impl_->api->rtcOccluded1(impl_->top, &r, nullptr);
    return r.tfar < 0.f;  // Embree sets tfar to -inf on any hit
}

namespace {
static_assert(Accelerator::kPacketWidth == kLanes, "one packet width on both sides of the adapter");
// Fills the packet's ray lanes; lanes past `count` and invalid queries are switched off in `valid`.
void fill_lanes(const Accelerator::Query* q, int count, EmbreeRay8& r, int* valid) {
    for (int i = 0; i < kLanes; ++i) {
        const bool on = i < count && valid_query(q[i].origin, q[i].dir, q[i].tnear, q[i].tfar);
        valid[i] = on ? -1 : 0;
        const Accelerator::Query& x = on ? q[i] : q[0];
        r.org_x[i] = x.origin.x, r.org_y[i] = x.origin.y, r.org_z[i] = x.origin.z, r.tnear[i] = on ? x.tnear : 0.f;
        r.dir_x[i] = x.dir.x, r.dir_y[i] = x.dir.y, r.dir_z[i] = x.dir.z, r.time[i] = 0.f;
        r.tfar[i] = on ? x.tfar : 0.f;
        r.mask[i] = ~0u, r.id[i] = 0u, r.flags[i] = 0u;
    }
}
}  // namespace

void Accelerator::intersect_packet(const Query* queries, int count, RayHit* hits, bool* found) const {
    count = std::max(0, std::min(count, kLanes));
    if (count == 0) return;
    EmbreeRayHit8 rh;
    int valid[kLanes];
    fill_lanes(queries, count, rh.ray, valid);
    for (int i = 0; i < kLanes; ++i) rh.hit.geomID[i] = rh.hit.instID0[i] = kInvalidGeometryId;
    impl_->api->rtcIntersect8(valid, impl_->top, &rh, nullptr);
    for (int i = 0; i < count; ++i) {
        found[i] = valid[i] && rh.hit.geomID[i] != kInvalidGeometryId;
        if (!found[i]) continue;
        const unsigned top_id = rh.hit.instID0[i] != kInvalidGeometryId ? rh.hit.instID0[i] : rh.hit.geomID[i];
        hits[i].t = rh.ray.tfar[i];
        hits[i].u = rh.hit.u[i];
        hits[i].v = rh.hit.v[i];
        hits[i].triangle = rh.hit.primID[i];
        hits[i].instance = impl_->instance_of_geom[top_id];
    }
}

void Accelerator::occluded_packet(const Query* queries, int count, bool* blocked) const {
    count = std::max(0, std::min(count, kLanes));
    if (count == 0) return;
    EmbreeRay8 r;
    int valid[kLanes];
    fill_lanes(queries, count, r, valid);
    impl_->api->rtcOccluded8(valid, impl_->top, &r, nullptr);
    for (int i = 0; i < count; ++i) blocked[i] = valid[i] && r.tfar[i] < 0.f;
}

}  // namespace adrrs
