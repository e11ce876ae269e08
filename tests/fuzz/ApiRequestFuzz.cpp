// libFuzzer target for the HTTP API's bodies (POST /api/render, POST /api/jobs): any body is
// a request or a protocol::Error with its reason, never a crash or a throw.
#include "server/service/ApiRequests.h"
#include "tests/support/ApiDatasets.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace glyphcast;
    static const std::vector<protocol::DatasetInfo> datasets = test::apiDatasets();
    const std::string_view body(reinterpret_cast<const char*>(data), size);
    (void)service::parseRenderRequest(body, datasets, protocol::Limits{});
    (void)service::parseJobRequest(body, datasets, protocol::Limits{}, 200);
    return 0;
}
