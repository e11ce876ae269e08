#pragma once

#include "protocol/Errors.h"
#include "protocol/RenderOptions.h"

#include "protocol/Camera.h"
#include "protocol/Clip.h"
#include "protocol/TypeLook.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace glyphcast::protocol {

// The WebSocket protocol between the page (or any client) and glyphcast-server, as values.
// Client messages are JSON text, parsed and validated here from untrusted input: a parse gives
// a message or an Error, never throws, never allocates beyond the message's own size.
// docs/PROTOCOL.md is the reference; keep the two in step.

inline constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;
inline constexpr int kMaxImageSide = 8192;  // per axis, in pixels, after the device pixel ratio

struct Limits {
    int maxWidth = 4096;
    int maxHeight = 4096;
};

struct Hello {
    std::string token;                // may be empty when the socket is authenticated already
    std::vector<std::string> codecs;  // what the client decodes, most wanted first: as Settings::codecs
    std::string client;               // free text, for logs
};

struct CameraUpdate {
    Camera camera;
    std::uint64_t seq = 0;  // echoed in the frame that shows this camera
};

struct Viewport {
    int width = 0;              // device pixels wanted (CSS pixels x devicePixelRatio)
    int height = 0;
    double devicePixelRatio = 1.0;
};

// The span a column's colour map covers: the timestep's own (automatic), or a fixed one.
struct ColourRange {
    bool automatic = true;
    double lo = 0, hi = 1;  // when not automatic: finite, lo <= hi
    bool operator==(const ColourRange&) const = default;
};

// A partial update: only the fields present change.
struct Settings {
    std::optional<std::string> dataset;
    std::optional<std::uint64_t> timestep;
    std::optional<CullingMode> culling;
    std::optional<CellTestMethod> cellTest;
    std::optional<std::string> colourBy;  // "" = type colours
    std::optional<ColourMap> colourMap;
    std::optional<ColourRange> colourRange;
    std::optional<int> interactiveQuality;       // JPEG 1..100
    std::optional<double> interactiveScale;      // resolution scale while moving, 0.1..1
    std::optional<ImageFormat> stillFormat;
    std::optional<int> stillQuality;             // JPEG 1..100, for stillFormat jpeg
    // Playback, so the server loads ahead of the page: whether it plays, which way (+1 or -1)
    // and whether it wraps around at the end. The page still sends each timestep it shows.
    std::optional<bool> playing;
    std::optional<int> playDirection;
    std::optional<bool> loop;
    // Particles shown highlighted, by the ids picks report (PickResult::id): at most
    // kMaxHighlights; empty clears. They stay highlighted across timesteps where the ids do.
    std::optional<std::vector<std::uint32_t>> highlight;
    // Types not drawn, by name (DatasetInfo::types); empty shows every type.
    std::optional<std::vector<std::string>> hiddenTypes;
    // The view's clip (protocol/Clip.h): a slab and a free plane, whole or cut open; null none.
    std::optional<Clip> clip;
    std::optional<AoMode> ambientOcclusion;  // off | stills | always
    // How the types are drawn (protocol/TypeLook.h): radius scale, radii, per-type styles; null plain.
    std::optional<TypeLook> look;
    std::optional<bool> outline;  // the simulation cell's edges drawn
    // What the client decodes, most wanted first ("h264", "jpeg"): interactive frames come in
    // the first the server encodes (Welcome::codecs), JPEG when none; unknown names are passed over.
    std::optional<std::vector<std::string>> codecs;
    // The stream's budget in kbit/s (0: none): video through its rate control, JPEG through
    // its quality and scale.
    std::optional<int> maxKbps;
};
inline constexpr std::uint64_t kMaxKbps = 1000000;
inline constexpr std::size_t kMaxHighlights = 2;

// Which particle is under a point of the view: x and y are fractions of the image's width and
// height, from its top left, each in [0, 1] (1 falls in the last pixel). Answered by a
// PickResult with the same seq.
struct Pick {
    double x = 0, y = 0;
    std::uint64_t seq = 0;
};

struct Ack {
    std::uint64_t frame = 0;
};

// A video decoder lost its place (an error, a frame it never got): the next frame is a key frame.
struct KeyFrameRequest {};

struct Ping {
    double time = 0.0;  // echoed in the pong
};

using ClientMessage = std::variant<Hello, CameraUpdate, Viewport, Settings, Ack, Ping, Pick, KeyFrameRequest>;
using ParseResult = std::variant<ClientMessage, Error>;

ParseResult parseClientMessage(std::string_view text, const Limits& limits = {});

// ---- server to client, JSON text ----

struct DatasetInfo {
    std::string name;
    std::string source;          // the spec it was loaded from
    std::uint64_t particles = 0;
    std::uint64_t timesteps = 1;
    // The simulation's step number and time of each timestep, where the files give them for
    // every one (else empty).
    std::vector<std::uint64_t> steps;
    std::vector<double> times;
    bool following = false;      // its files may grow: new timesteps appear
    std::string error;           // non-empty: its files lost what was read (what it shows still serves)
    Box3 bounds;                 // of the first timestep's spheres (radius included)
    std::vector<std::string> colourBy;  // scalar columns available
    // The first timestep's particle types: name and RGB colour (what "colour by type" shows).
    struct Type {
        std::string name;
        std::array<std::uint8_t, 3> colour{};
    };
    std::vector<Type> types;
};
inline constexpr std::size_t kMaxTypes = 256;

// Why a data set cannot show `timestep` / colour by `column` ("" asks for type colours), or
// nullopt when it can: the one wording of these checks for messages, the API and jobs.
std::optional<std::string> timestepError(const DatasetInfo& info, std::uint64_t timestep);
std::optional<std::string> colourByError(const DatasetInfo& info, const std::string& column);

struct Welcome {
    std::uint64_t session = 0;
    std::vector<DatasetInfo> datasets;
    std::string dataset;          // the one this session shows
    std::vector<std::string> codecs;
    Limits limits;
    std::string renderer;         // what draws the frames, in words: the engine and its device
    std::string engine;           // "cpu" (the CPU ray caster) or "gl" (RendererKind)
};

// The "stats" text message that follows each frame (docs/PROTOCOL.md): what the page shows.
// Not the renderer's FrameStats (its counters, of which this carries a few).
struct StatsMessage {
    std::uint64_t frame = 0;
    double renderMs = 0, encodeMs = 0;
    std::uint64_t bytes = 0;
    std::uint64_t particles = 0, glyphsDrawn = 0;
    double cellsVisiblePercent = 0;
    std::uint64_t spheresTested = 0;  // the CPU renderer's frames: what its rays tested (0: a GL frame, which counts glyphs)
    std::uint64_t clipped = 0;  // particles the view's clip removed (most in whole cells, never read)
    CullingMode culling = CullingMode::Both;
    std::string dataset;         // what the frame shows: the data set and its timestep, which
    std::uint64_t timestep = 0;  // lag the settings asked for while that timestep loads
    // Its colouring, for the legend: the column (empty: type colours), the map and the range it
    // spans (the timestep's own when automatic).
    std::string column;
    ColourMap colourMap = ColourMap::Viridis;
    double colourLo = 0, colourHi = 0;
    // The stream's budget for this frame in kbit/s (0: none): the viewer's maxKbps, or half
    // its link's rate where that is lower; and the link's rate as measured (0: not limiting).
    int budgetKbps = 0;
    double linkKbps = 0;
};

// Where the timestep a session asked for stands when it cannot be shown yet:
// {"type":"timestep","dataset":...,"timestep":N,"state":"loading"|"failed","message":...}.
// Once it is shown, the frame's stats say so.
struct TimestepState {
    std::string dataset;
    std::uint64_t timestep = 0;
    bool failed = false;
    std::string message;  // failed: why
};

// The answer to a Pick: the particle drawn at that pixel of the session's view (its camera and
// full size, the timestep it shows), or hit false over the background.
struct PickResult {
    std::uint64_t seq = 0;
    bool hit = false;
    std::string dataset;
    std::uint64_t timestep = 0;
    std::uint32_t id = 0;       // the file's id (idIsFileId), else its 0-based place in the timestep
    bool idIsFileId = false;
    std::string typeName;       // its type or element
    std::array<double, 3> position{};  // world coordinates of its centre
    double radius = 0;
    std::vector<std::pair<std::string, double>> values;  // the columns the scene holds for it (NaN: null)
};

std::string toJson(const Welcome& welcome);
std::string toJson(const PickResult& pick);
std::string toJson(const StatsMessage& stats);
std::string toJson(const Error& error);
std::string pongJson(double time);
std::string toJson(const TimestepState& state);
std::string toJson(const DatasetInfo& dataset);
std::string toJson(const std::vector<DatasetInfo>& datasets);  // {"datasets":[...]}
// {"type":"datasets","datasets":[...]}: sent to every session when a data set gained
// timesteps or broke.
std::string datasetsUpdateJson(const std::vector<DatasetInfo>& datasets);

} // namespace glyphcast::protocol