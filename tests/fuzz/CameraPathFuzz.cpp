// libFuzzer target for camera JSON and camera paths (glyphcast-render --camera/--path, the
// API's jobs): parsing may refuse, never crash; a parsed path samples into finite, valid cameras.
#include "protocol/CameraJson.h"
#include "protocol/CameraPath.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace glyphcast::protocol;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    (void)parseCameraJson(text);
    auto parsed = parseCameraPath(text);
    if (auto* path = std::get_if<CameraPath>(&parsed)) {
        const Box3 bounds{{-10, -5, -2}, {10, 5, 2}};
        auto samples = samplePath(*path, 1 + size % 40, bounds, 1.5);
        if (auto* cameras = std::get_if<std::vector<CameraSample>>(&samples))
            for (const CameraSample& s : *cameras)
                if (validateCamera(s.camera)) std::abort();  // a sampled camera must render
        (void)pathFrameCount(*path, 24.0);
    }
    return 0;
}
