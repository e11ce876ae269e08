// The CPU peer of tests/benchmarks/side_by_side.sh: Intel Embree 3 (Debian's libembree-dev) ray
// casting the same spheres as glyphcast, the way a CPU particle renderer built on Embree does it:
// its built-in sphere primitive (RTC_GEOMETRY_TYPE_SPHERE_POINT: a copy of the centres and the
// radius, 16 B a sphere) in one BVH, one primary ray a pixel (or packets of 16 rays from 4 x 4
// tiles with EMBREE_PACKETS=1), tiles of 16 x 16 pixels shared by every core, first hit only,
// headlight shading. It knows nothing of the data's order.
//
//   embree_spheres POSITIONS.f32 RADIUS EX EY EZ TX TY TZ FOV SIZE FRAMES DEGREES [OUT.ppm]
//
// POSITIONS.f32: float32 x, y, z a sphere. The camera at E looks at T (up +z), each frame turned
// DEGREES about the z axis through T (1 for side_by_side.sh's orbit). Prints the BVH's build
// time, every frame's and the median of frames 1.. (frame 0 warms the caches), and the peak RSS.

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

struct Vec {
    float x, y, z;
};
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec operator*(Vec a, float s) { return {a.x * s, a.y * s, a.z * s}; }
float dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec cross(Vec a, Vec b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Vec unit(Vec a) { return a * (1.0f / std::sqrt(dot(a, a))); }

double msSince(std::chrono::steady_clock::time_point t) { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count(); }

struct Camera {
    Vec eye, right, up, forward;
    float tanHalf;
};

Camera orbitCamera(Vec eye, Vec target, float fovDeg, float degrees) {
    const float a = degrees * 3.14159265f / 180.0f, c = std::cos(a), s = std::sin(a);
    const Vec d = eye - target;
    Camera cam;
    cam.eye = target + Vec{c * d.x - s * d.y, s * d.x + c * d.y, d.z};
    cam.forward = unit(target - cam.eye);
    cam.right = unit(cross(cam.forward, Vec{0, 0, 1}));
    cam.up = cross(cam.right, cam.forward);
    cam.tanHalf = std::tan(fovDeg * 3.14159265f / 360.0f);
    return cam;
}

Vec rayDir(const Camera& c, int size, int x, int y) {
    const float u = ((static_cast<float>(x) + 0.5f) / static_cast<float>(size) * 2.0f - 1.0f) * c.tanHalf;
    const float v = ((static_cast<float>(y) + 0.5f) / static_cast<float>(size) * 2.0f - 1.0f) * c.tanHalf;
    return unit(c.forward + c.right * u + c.up * v);
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 13) {
        std::fprintf(stderr, "usage: embree_spheres POSITIONS.f32 RADIUS EX EY EZ TX TY TZ FOV SIZE FRAMES DEGREES [OUT.ppm]\n");
        return 2;
    }
    std::ifstream in(argv[1], std::ios::binary | std::ios::ate);
    const std::size_t bytes = static_cast<std::size_t>(in.tellg());
    std::vector<float> xyz(bytes / sizeof(float));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(xyz.data()), static_cast<std::streamsize>(xyz.size() * sizeof(float)));
    const std::size_t n = xyz.size() / 3;
    const float radius = std::stof(argv[2]);
    const Vec eye{std::stof(argv[3]), std::stof(argv[4]), std::stof(argv[5])}, target{std::stof(argv[6]), std::stof(argv[7]), std::stof(argv[8])};
    const float fov = std::stof(argv[9]);
    const int size = std::stoi(argv[10]), frames = std::stoi(argv[11]);
    const float degrees = std::stof(argv[12]);
    const bool packets = std::getenv("EMBREE_PACKETS") && std::string(std::getenv("EMBREE_PACKETS")) == "1";

    const auto t0 = std::chrono::steady_clock::now();
    RTCDevice device = rtcNewDevice(nullptr);
    RTCScene scene = rtcNewScene(device);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* spheres = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), n));
    for (std::size_t i = 0; i < n; ++i) {
        spheres[4 * i] = xyz[3 * i];
        spheres[4 * i + 1] = xyz[3 * i + 1];
        spheres[4 * i + 2] = xyz[3 * i + 2];
        spheres[4 * i + 3] = radius;
    }
    std::vector<float>().swap(xyz);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    std::printf("spheres %zu, BVH build %.1f ms, %u threads%s\n", n, msSince(t0), threads, packets ? ", packets of 16" : "");

    std::vector<unsigned char> image(static_cast<std::size_t>(size) * static_cast<std::size_t>(size) * 3);
    std::vector<double> times;
    constexpr int kTile = 16;
    const int tilesX = (size + kTile - 1) / kTile, tiles = tilesX * tilesX;
    for (int f = 0; f < frames; ++f) {
        const Camera cam = orbitCamera(eye, target, fov, degrees * static_cast<float>(f));
        const auto start = std::chrono::steady_clock::now();
        std::atomic<int> next{0};
        auto shade = [&](int x, int y, bool hit, float nx, float ny, float nz, Vec d) {
            unsigned char* p = &image[3 * (static_cast<std::size_t>(size - 1 - y) * static_cast<std::size_t>(size) + static_cast<std::size_t>(x))];
            float c = 0.1f;
            if (hit) c = 0.25f + 0.75f * std::max(0.0f, -(nx * d.x + ny * d.y + nz * d.z) / std::sqrt(nx * nx + ny * ny + nz * nz));
            p[0] = p[1] = p[2] = static_cast<unsigned char>(std::min(255.0f, c * 255.0f));
        };
        auto work = [&] {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            for (int t; (t = next.fetch_add(1)) < tiles;) {
                const int x0 = (t % tilesX) * kTile, y0 = (t / tilesX) * kTile;
                if (!packets) {
                    for (int y = y0; y < std::min(size, y0 + kTile); ++y)
                        for (int x = x0; x < std::min(size, x0 + kTile); ++x) {
                            const Vec d = rayDir(cam, size, x, y);
                            RTCRayHit rh{};
                            rh.ray.org_x = cam.eye.x, rh.ray.org_y = cam.eye.y, rh.ray.org_z = cam.eye.z;
                            rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
                            rh.ray.tnear = 0.0f, rh.ray.tfar = INFINITY, rh.ray.mask = ~0u;
                            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                            rtcIntersect1(scene, &context, &rh);
                            shade(x, y, rh.hit.geomID != RTC_INVALID_GEOMETRY_ID, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, d);
                        }
                    continue;
                }
                for (int by = y0; by < std::min(size, y0 + kTile); by += 4)
                    for (int bx = x0; bx < std::min(size, x0 + kTile); bx += 4) {
                        alignas(64) int valid[16];
                        alignas(64) RTCRayHit16 rh{};
                        Vec dirs[16];
                        for (int k = 0; k < 16; ++k) {
                            const int x = bx + k % 4, y = by + k / 4;
                            valid[k] = x < size && y < size ? -1 : 0;
                            dirs[k] = rayDir(cam, size, std::min(x, size - 1), std::min(y, size - 1));
                            rh.ray.org_x[k] = cam.eye.x, rh.ray.org_y[k] = cam.eye.y, rh.ray.org_z[k] = cam.eye.z;
                            rh.ray.dir_x[k] = dirs[k].x, rh.ray.dir_y[k] = dirs[k].y, rh.ray.dir_z[k] = dirs[k].z;
                            rh.ray.tnear[k] = 0.0f, rh.ray.tfar[k] = INFINITY, rh.ray.mask[k] = ~0u;
                            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                        }
                        rtcIntersect16(valid, scene, &context, &rh);
                        for (int k = 0; k < 16; ++k)
                            if (valid[k])
                                shade(bx + k % 4, by + k / 4, rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID, rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k], dirs[k]);
                    }
            }
        };
        std::vector<std::thread> pool;
        for (unsigned k = 1; k < threads; ++k) pool.emplace_back(work);
        work();
        for (std::thread& t : pool) t.join();
        times.push_back(msSince(start));
        std::printf("frame %d %.1f ms\n", f, times.back());
    }
    std::vector<double> later(times.begin() + (times.size() > 1 ? 1 : 0), times.end());
    std::sort(later.begin(), later.end());
    // The peak of this address space (VmHWM), not getrusage's, which keeps a parent's from before exec.
    double peakMb = 0;
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmHWM:", 0) == 0) peakMb = std::stod(line.substr(6)) / 1024.0;
    std::printf("RESULT embree%s median of frames %d..%d: %.1f ms; peak resident %.0f MB\n", packets ? ", packets of 16," : "", times.size() > 1 ? 1 : 0,
                frames - 1, later.empty() ? 0.0 : later[later.size() / 2], peakMb);
    if (argc > 13) {
        std::ofstream out(argv[13], std::ios::binary);
        out << "P6\n" << size << " " << size << "\n255\n";
        out.write(reinterpret_cast<const char*>(image.data()), static_cast<std::streamsize>(image.size()));
    }
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    return 0;
}
