// libFuzzer target for the client-message parser and the frame-header decoder: neither may
// crash, hang or throw on any input. Build with clang:
//   CC=clang CXX=clang++ cmake -B build-sanitize -G Ninja -DGLYPHCAST_SANITIZE=ON && cmake --build build-sanitize --target fuzz-client-message
//   build-sanitize/tests/fuzz-client-message -max_len=70000 -runs=1000000
#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    (void)glyphcast::protocol::parseClientMessage(text);
    (void)glyphcast::protocol::decodeFrameHeader(std::span<const std::uint8_t>(data, size));
    return 0;
}
