#include "server/service/SessionSettings.h"

#include "server/encode/VideoEncoder.h"

#include <algorithm>

namespace glyphcast::service {

std::vector<std::string> interactiveCodecs() {
    if (encode::videoAvailable()) return {"h264", "jpeg"};
    return {"jpeg"};
}

protocol::Codec chooseInteractiveCodec(const std::vector<std::string>& wanted) {
    const std::vector<std::string> ours = interactiveCodecs();
    for (const std::string& name : wanted) {
        if (std::find(ours.begin(), ours.end(), name) == ours.end()) continue;
        return name == "h264" ? protocol::Codec::H264 : protocol::Codec::Jpeg;
    }
    return protocol::Codec::Jpeg;
}

std::variant<SessionSettings, protocol::Error> applySettings(const SessionSettings& current, const protocol::Settings& st,
                                                             const std::vector<protocol::DatasetInfo>& datasets) {
    using protocol::Error;
    using protocol::ErrorCode;
    SessionSettings next = current;
    if (st.dataset) {
        const auto d = std::find_if(datasets.begin(), datasets.end(), [&](const auto& info) { return info.name == *st.dataset; });
        if (d == datasets.end()) return Error{ErrorCode::UnknownDataset, "no data set named \"" + *st.dataset + "\""};
        next.dataset = static_cast<std::size_t>(d - datasets.begin());
        if (next.dataset != current.dataset) {
            next.timestep = 0;
            next.colourBy.clear();
            next.colourRange = {};
            next.highlight.clear();
            next.hiddenTypes.clear();
            next.clip = {};  // another data set's coordinates
            next.look = {};  // and types
        }
    }
    const protocol::DatasetInfo& info = datasets.at(next.dataset);
    if (st.timestep) {
        if (auto e = protocol::timestepError(info, *st.timestep)) return Error{ErrorCode::BadMessage, *e};
        next.timestep = *st.timestep;
    }
    if (st.colourBy) {
        if (auto e = protocol::colourByError(info, *st.colourBy)) return Error{ErrorCode::BadMessage, *e};
        if (*st.colourBy != next.colourBy) next.colourRange = {};  // another column's numbers
        next.colourBy = *st.colourBy;
    }
    if (st.colourMap) next.colourMap = *st.colourMap;
    if (st.colourRange) next.colourRange = *st.colourRange;
    if (st.culling) next.culling = *st.culling;
    if (st.cellTest) next.cellTest = *st.cellTest;
    if (st.interactiveQuality) next.interactiveQuality = *st.interactiveQuality;
    if (st.interactiveScale) next.interactiveScale = *st.interactiveScale;
    if (st.stillFormat) next.stillFormat = *st.stillFormat;
    if (st.stillQuality) next.stillQuality = *st.stillQuality;
    if (st.playing) next.playing = *st.playing;
    if (st.playDirection) next.playDirection = *st.playDirection;
    if (st.loop) next.loop = *st.loop;
    if (st.highlight) next.highlight = *st.highlight;
    if (st.hiddenTypes) next.hiddenTypes = *st.hiddenTypes;  // names a timestep lacks hide nothing
    if (st.clip) next.clip = *st.clip;
    if (st.ambientOcclusion) next.ambientOcclusion = *st.ambientOcclusion;
    if (st.outline) next.outline = *st.outline;
    if (st.look) next.look = *st.look;  // styles of names the data lacks style nothing
    if (st.codecs) next.interactiveCodec = chooseInteractiveCodec(*st.codecs);
    if (st.maxKbps) next.maxKbps = *st.maxKbps;
    return next;
}

} // namespace glyphcast::service