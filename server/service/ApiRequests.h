#pragma once

#include "protocol/Messages.h"
#include "server/service/Jobs.h"
#include "server/service/RenderService.h"

#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace glyphcast::service {

// Bodies of the HTTP API (docs/PROTOCOL.md, "HTTP"), parsed from untrusted JSON against the
// data sets the server holds. A refusal carries the HTTP status (400, 404) and the message.

// POST /api/render: {"dataset", "camera" | "view", "width", "height", "format", "quality",
// "culling", "cellTest", "timestep", "colourBy", "colourMap", "colourRange", "hiddenTypes", "clip", "ambientOcclusion", "look", "outline"}; all optional.
std::variant<StillRequest, protocol::Error> parseRenderRequest(std::string_view body, const std::vector<protocol::DatasetInfo>& datasets,
                                                          const protocol::Limits& limits);

// POST /api/jobs: the same fields less camera/view/timestep, plus "path" (required) and
// "frames" or "fps" (default 24 fps over the path's duration).
std::variant<JobRequest, protocol::Error> parseJobRequest(std::string_view body, const std::vector<protocol::DatasetInfo>& datasets,
                                                     const protocol::Limits& limits, std::size_t maxFrames);


} // namespace glyphcast::service