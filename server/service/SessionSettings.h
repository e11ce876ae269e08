#pragma once

// What a session wants shown, and how a settings message changes it (checked against the data
// sets the server holds). GL-free.

#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace glyphcast::service {

// What a session wants shown, resolved and validated (names checked against the data).
struct SessionSettings {
    std::size_t dataset = 0;
    std::uint64_t timestep = 0;
    protocol::CullingMode culling = protocol::CullingMode::Both;
    protocol::CellTestMethod cellTest = protocol::CellTestMethod::Hzb;
    std::string colourBy;
    protocol::ColourMap colourMap = protocol::ColourMap::Viridis;
    protocol::ColourRange colourRange;  // automatic unless set; a change of column makes it so again
    int interactiveQuality = 80;
    double interactiveScale = 1.0;
    protocol::ImageFormat stillFormat = protocol::ImageFormat::Png;
    int stillQuality = 95;
    bool playing = false;  // playback: the server loads ahead in playDirection
    int playDirection = 1;
    bool loop = true;
    std::vector<std::uint32_t> highlight;  // picked particles' ids, shown highlighted
    std::vector<std::string> hiddenTypes;  // type names not drawn
    protocol::Clip clip;                   // world coordinates
    protocol::AoMode ambientOcclusion = protocol::AoMode::Off;
    protocol::TypeLook look;
    bool outline = false;  // the simulation cell's edges
    // How interactive frames are coded: JPEG, or H.264 where the client decodes it and this
    // build encodes it (Settings::codecs); and the stream's budget in kbit/s (0: none).
    protocol::Codec interactiveCodec = protocol::Codec::Jpeg;
    int maxKbps = 0;
    bool operator==(const SessionSettings&) const = default;
};

// What this build codes interactive frames in, most wanted first: "h264" where libavcodec
// with libx264 is built in, then "jpeg" (Welcome::codecs adds "png", for stills).
std::vector<std::string> interactiveCodecs();
// The first of `wanted` (a client's list) that this build codes; JPEG when none is.
protocol::Codec chooseInteractiveCodec(const std::vector<std::string>& wanted);

// `current` changed by the fields `message` holds: a new data set starts at its timestep 0
// with type colours and nothing highlighted; an unknown data set, a timestep past the set's last or a column it does
// not have is refused with its Error, and nothing changes.
std::variant<SessionSettings, protocol::Error> applySettings(const SessionSettings& current, const protocol::Settings& message,
                                                             const std::vector<protocol::DatasetInfo>& datasets);

} // namespace glyphcast::service