// Client messages come from untrusted sockets: each kind parses, and every bad field is
// rejected with its code and a message that names the field.

#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <string>

namespace glyphcast::protocol {
namespace {

template <class T>
T parsed(const std::string& text) {
    ParseResult r = parseClientMessage(text);
    if (auto* e = std::get_if<Error>(&r)) ADD_FAILURE() << text << ": " << e->message;
    else if (!std::holds_alternative<T>(std::get<ClientMessage>(r))) ADD_FAILURE() << text << ": another message kind";
    else return std::get<T>(std::get<ClientMessage>(r));
    return T{};
}

// The error a message gets; fails the test when it parses.
Error rejected(const std::string& text, const Limits& limits = {}) {
    ParseResult r = parseClientMessage(text, limits);
    if (auto* e = std::get_if<Error>(&r)) return *e;
    ADD_FAILURE() << text << " was accepted";
    return {};
}

TEST(Messages, EachKindParses) {
    const Hello h = parsed<Hello>(R"({"type":"hello","token":"abc","codecs":["jpeg","png"],"client":"test"})");
    EXPECT_EQ(h.token, "abc");
    EXPECT_EQ(h.codecs.size(), 2u);
    const CameraUpdate c = parsed<CameraUpdate>(R"({"type":"camera","seq":7,"eye":[0,0,5],"target":[0,0,0],"up":[0,1,0],"fov":40})");
    EXPECT_EQ(c.seq, 7u);
    EXPECT_EQ(c.camera.eye.z, 5.0);
    EXPECT_EQ(c.camera.fovYDegrees, 40.0);
    const Viewport v = parsed<Viewport>(R"({"type":"viewport","width":800,"height":600,"dpr":2})");
    EXPECT_EQ(v.width, 800);
    EXPECT_EQ(v.devicePixelRatio, 2.0);
    const Settings s = parsed<Settings>(
        R"({"type":"settings","dataset":"crack","timestep":3,"culling":"vertex","cellTest":"queries","colourBy":"c_pe",)"
        R"("interactiveQuality":70,"interactiveScale":0.5,"stillFormat":"jpeg","stillQuality":95})");
    EXPECT_EQ(*s.dataset, "crack");
    EXPECT_EQ(*s.timestep, 3u);
    EXPECT_EQ(*s.culling, CullingMode::Vertex);
    EXPECT_EQ(*s.stillFormat, ImageFormat::Jpeg);
    EXPECT_EQ(*s.interactiveScale, 0.5);
    const Settings play = parsed<Settings>(R"({"type":"settings","timestep":4,"playing":true,"playDirection":-1,"loop":false})");
    EXPECT_TRUE(*play.playing);
    EXPECT_EQ(*play.playDirection, -1);
    EXPECT_FALSE(*play.loop);
    const Settings partial = parsed<Settings>(R"({"type":"settings","culling":"none"})");
    EXPECT_FALSE(partial.dataset);
    EXPECT_EQ(parsed<Ack>(R"({"type":"ack","frame":12})").frame, 12u);
    EXPECT_EQ(parsed<Ping>(R"({"type":"ping","t":1234.5})").time, 1234.5);
    const Pick pick = parsed<Pick>(R"({"type":"pick","x":0.25,"y":1,"seq":9})");
    EXPECT_EQ(pick.x, 0.25);
    EXPECT_EQ(pick.y, 1.0);
    EXPECT_EQ(pick.seq, 9u);
    EXPECT_EQ(*parsed<Settings>(R"({"type":"settings","highlight":[12,4000000000]})").highlight, (std::vector<std::uint32_t>{12, 4000000000u}));
    EXPECT_TRUE(parsed<Settings>(R"({"type":"settings","highlight":[]})").highlight->empty()) << "clears";
    const Settings colour = parsed<Settings>(R"({"type":"settings","colourBy":"c_pe","colourMap":"categorical","colourRange":[-2,5.5]})");
    EXPECT_EQ(*colour.colourMap, ColourMap::Categorical);
    EXPECT_EQ(*colour.colourRange, (ColourRange{false, -2, 5.5}));
    EXPECT_TRUE(parsed<Settings>(R"({"type":"settings","colorRange":null})").colourRange->automatic) << "null: the timestep's own";
    rejected(R"({"type":"settings","colourMap":"jet"})");
    EXPECT_NE(rejected(R"({"type":"settings","colourRange":[3,1]})").message.find("lo <= hi"), std::string::npos);
    rejected(R"({"type":"settings","colourRange":[1,2,3]})");
    rejected(R"({"type":"settings","colourRange":[1e39,2]})");
    rejected(R"({"type":"settings","colourRange":"auto"})");
    EXPECT_EQ(*parsed<Settings>(R"({"type":"settings","hiddenTypes":["O","type 2"]})").hiddenTypes, (std::vector<std::string>{"O", "type 2"}));
    EXPECT_NE(rejected(R"({"type":"settings","hiddenTypes":"O"})").message.find("at most 256 type names"), std::string::npos);
    rejected(R"({"type":"settings","hiddenTypes":[1]})");
    const Settings clipped = parsed<Settings>(R"({"type":"settings","clip":{"plane":{"normal":[3,0,4],"offset":-2},"cap":false}})");
    ASSERT_TRUE(clipped.clip && clipped.clip->plane);
    EXPECT_EQ(clipped.clip->plane->normal, glm::dvec3(0.6, 0, 0.8));
    EXPECT_FALSE(parsed<Settings>(R"({"type":"settings","clip":null})").clip->active()) << "null clears the clip";
    EXPECT_NE(rejected(R"({"type":"settings","clip":{"slab":{"axis":"x","range":[1,0]}}})").message.find("lo <= hi"), std::string::npos);
    EXPECT_EQ(parsed<Settings>(R"({"type":"settings","ambientOcclusion":"stills"})").ambientOcclusion, AoMode::Stills);
    rejected(R"({"type":"settings","ambientOcclusion":true})");
    const Settings styled = parsed<Settings>(R"({"type":"settings","look":{"styles":[{"name":"O","colour":"#FF0000"}]}})");
    ASSERT_TRUE(styled.look && styled.look->styles.size() == 1);
    EXPECT_EQ(styled.look->styles[0].colour, (std::array<std::uint8_t, 3>{255, 0, 0}));
    EXPECT_NE(rejected(R"({"type":"settings","look":{"styles":[{"name":"O","colour":"#F00"}]}})").message.find("#rrggbb"), std::string::npos);
    rejected(R"({"type":"settings","hiddenTypes":[")" + std::string(65, 'x') + R"("]})");
}

TEST(Messages, BadPicksAndHighlightsAreRejected) {
    EXPECT_NE(rejected(R"({"type":"pick","x":0.5,"y":0.5})").message.find("needs \"x\", \"y\" and \"seq\""), std::string::npos);
    EXPECT_NE(rejected(R"({"type":"pick","x":1.5,"y":0.5,"seq":1})").message.find("\"x\" must be a finite number in [0, 1]"), std::string::npos);
    EXPECT_NE(rejected(R"({"type":"pick","x":0.5,"y":-0.1,"seq":1})").message.find("\"y\""), std::string::npos);
    rejected(R"({"type":"pick","x":"0.5","y":0.5,"seq":1})");
    rejected(R"({"type":"pick","x":NaN,"y":0.5,"seq":1})");
    EXPECT_NE(rejected(R"({"type":"pick","x":0.5,"y":0.5,"seq":1,"z":0})").message.find("unknown field \"z\" in a pick message"), std::string::npos);
    EXPECT_NE(rejected(R"({"type":"settings","highlight":[1,2,3]})").message.find("at most 2 particle ids"), std::string::npos);
    rejected(R"({"type":"settings","highlight":7})");
    rejected(R"({"type":"settings","highlight":[-1]})");
    rejected(R"({"type":"settings","highlight":[4294967295]})");
    rejected(R"({"type":"settings","highlight":[1.5]})");
}

TEST(Messages, MalformedTextIsBadJson) {
    EXPECT_EQ(rejected("{\"type\":").code, ErrorCode::BadJson);
    EXPECT_EQ(rejected("[1,2,3]").code, ErrorCode::BadJson);
    EXPECT_EQ(rejected("").code, ErrorCode::BadJson);
    EXPECT_EQ(rejected(std::string(20, '[') + std::string(20, ']')).code, ErrorCode::BadJson);  // too deep
}

TEST(Messages, UnknownTypesAndFieldsAreNamed) {
    const Error t = rejected(R"({"type":"launch"})");
    EXPECT_EQ(t.code, ErrorCode::UnknownType);
    EXPECT_NE(t.message.find("launch"), std::string::npos);
    EXPECT_EQ(rejected(R"({"seq":1})").code, ErrorCode::BadMessage);
    const Error f = rejected(R"({"type":"viewport","width":10,"height":10,"colour":1})");
    EXPECT_EQ(f.code, ErrorCode::BadMessage);
    EXPECT_NE(f.message.find("colour"), std::string::npos);
    EXPECT_NE(rejected(R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"zoom":2})").message.find("zoom"), std::string::npos);
}

TEST(Messages, BadCamerasAreRejected) {
    const char* cases[] = {
        R"({"type":"camera","seq":1,"eye":[0,0,1e999],"target":[0,0,0]})",            // Inf
        R"({"type":"camera","seq":1,"eye":[1,1,1],"target":[1,1,1]})",                // eye == target
        R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"up":[0,0,0]})",   // zero up
        R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"up":[0,0,1]})",   // up parallel to view
        R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"fov":0})",
        R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"fov":180})",
        R"({"type":"camera","seq":1,"eye":[0,0],"target":[0,0,0]})",
        R"({"type":"camera","seq":1,"eye":[0,0,"5"],"target":[0,0,0]})",
        R"({"type":"camera","eye":[0,0,5],"target":[0,0,0]})",                        // no seq
        R"({"type":"camera","seq":-1,"eye":[0,0,5],"target":[0,0,0]})",
    };
    for (const char* c : cases) {
        const Error e = rejected(c);
        EXPECT_EQ(e.code, ErrorCode::BadMessage) << c;
        EXPECT_FALSE(e.message.empty()) << c;
    }
}

TEST(Messages, SizesAndRangesAreBounded) {
    Limits limits;
    limits.maxWidth = 2048;
    limits.maxHeight = 1024;
    EXPECT_NE(rejected(R"({"type":"viewport","width":4096,"height":100})", limits).message.find("width"), std::string::npos);
    EXPECT_NE(rejected(R"({"type":"viewport","width":100,"height":1025})", limits).message.find("height"), std::string::npos);
    rejected(R"({"type":"viewport","width":0,"height":100})");
    rejected(R"({"type":"viewport","width":10.5,"height":100})");
    rejected(R"({"type":"viewport","width":100,"height":100,"dpr":0})");
    rejected(R"({"type":"viewport","width":100})");
    rejected(R"({"type":"settings","culling":"some"})");
    rejected(R"({"type":"settings","interactiveQuality":0})");
    rejected(R"({"type":"settings","interactiveQuality":101})");
    rejected(R"({"type":"settings","interactiveScale":2})");
    rejected(R"({"type":"settings","stillFormat":"gif"})");
    rejected(R"({"type":"settings","dataset":""})");
    EXPECT_NE(rejected(R"({"type":"settings","playDirection":2})").message.find("1 or -1"), std::string::npos);
    EXPECT_NE(rejected(R"({"type":"settings","playing":1})").message.find("true or false"), std::string::npos);
    rejected(R"({"type":"settings","loop":"yes"})");
    rejected(R"({"type":"settings","dataset":")" + std::string(200, 'x') + R"("})");
    rejected(R"({"type":"hello","token":")" + std::string(300, 't') + R"("})");
    rejected(R"({"type":"ack"})");
    const std::string huge = R"({"type":"ping","pad":")" + std::string(kMaxClientMessageBytes, ' ') + R"("})";
    EXPECT_EQ(rejected(huge).code, ErrorCode::TooLarge);
}

TEST(Messages, ServerMessagesAreJson) {
    Error e{ErrorCode::UnknownDataset, "no data set \"x\""};
    EXPECT_EQ(toJson(e), R"({"type":"error","code":"unknown_dataset","message":"no data set \"x\""})");
    DatasetInfo d;
    d.name = "crack";
    d.particles = 10;
    d.bounds = Box3{{0, 0, 0}, {1, 2, 3}};
    Welcome w;
    w.session = 3;
    w.datasets = {d};
    w.dataset = "crack";
    w.codecs = {"jpeg", "png"};
    const std::string text = toJson(w);
    EXPECT_NE(text.find(R"("type":"welcome")"), std::string::npos);
    EXPECT_NE(text.find(R"("hi":[1E0,2E0,3E0])"), std::string::npos) << text;
    EXPECT_EQ(text.find(R"("steps":)"), std::string::npos) << "no steps, no key";
    d.types = {{"Cu", {255, 128, 0}}};
    EXPECT_NE(toJson(d).find(R"("types":[{"name":"Cu","colour":"#ff8000"}])"), std::string::npos) << toJson(d);
    d.timesteps = 2;
    d.steps = {0, 500};
    d.following = true;
    d.error = "cut";
    const std::string update = datasetsUpdateJson({d});
    EXPECT_NE(update.find(R"("type":"datasets")"), std::string::npos) << update;
    EXPECT_NE(update.find(R"("steps":[0,500])"), std::string::npos) << update;
    EXPECT_NE(update.find(R"("following":true)"), std::string::npos) << update;
    EXPECT_NE(update.find(R"("error":"cut")"), std::string::npos) << update;
    PickResult miss;
    miss.seq = 4;
    miss.dataset = "crack";
    EXPECT_EQ(toJson(miss), R"({"type":"pick","seq":4,"hit":false,"dataset":"crack","timestep":0})");
    PickResult hit = miss;
    hit.hit = true;
    hit.id = 17;
    hit.idIsFileId = true;
    hit.typeName = "Cu";
    hit.position = {1.5, -2, 1e7};
    hit.radius = 1.25;
    hit.values = {{"c_pe", -3.5}, {"vx", std::nan("")}};
    EXPECT_EQ(toJson(hit), R"({"type":"pick","seq":4,"hit":true,"dataset":"crack","timestep":0,"id":17,"idKind":"id","typeName":"Cu",)"
                           R"("position":[1.5E0,-2E0,1E7],"radius":1.25E0,"values":{"c_pe":-3.5E0,"vx":null}})");
    StatsMessage stats;
    stats.column = "c_pe";
    stats.colourMap = ColourMap::Coolwarm;
    stats.colourLo = -3;
    stats.colourHi = 1.5;
    EXPECT_NE(toJson(stats).find(R"("colour":{"column":"c_pe","map":"coolwarm","range":[-3E0,1.5E0]})"), std::string::npos) << toJson(stats);
    EXPECT_NE(toJson(StatsMessage{}).find(R"("colour":null)"), std::string::npos) << "type colours";
    stats.spheresTested = 629366;  // a CPU renderer's frame
    EXPECT_NE(toJson(stats).find(R"("spheresTested":629366)"), std::string::npos) << toJson(stats);
    TimestepState t{"crack", 7, true, "lost"};
    EXPECT_EQ(toJson(t), R"({"type":"timestep","dataset":"crack","timestep":7,"state":"failed","message":"lost"})");
}

TEST(FrameHeaderTest, RoundTripsAndRejectsDamage) {
    FrameHeader h;
    h.frameId = 0x0102030405060708ull;
    h.cameraSeq = 99;
    h.width = 640;
    h.height = 480;
    h.codec = Codec::Png;
    h.kind = FrameKind::Still;
    h.renderMs = 12.5f;
    h.encodeMs = 3.25f;
    h.payloadBytes = 5;
    const auto bytes = encodeFrameHeader(h);
    std::vector<std::uint8_t> message(bytes.begin(), bytes.end());
    message.insert(message.end(), {1, 2, 3, 4, 5});
    EXPECT_EQ(message[0], 'G');
    EXPECT_EQ(message[3], '1');
    std::string error;
    const auto back = decodeFrameHeader(message, &error);
    ASSERT_TRUE(back) << error;
    EXPECT_EQ(back->frameId, h.frameId);
    EXPECT_EQ(back->cameraSeq, 99u);
    EXPECT_EQ(back->width, 640u);
    EXPECT_EQ(back->codec, Codec::Png);
    EXPECT_EQ(back->kind, FrameKind::Still);
    EXPECT_EQ(back->renderMs, 12.5f);

    auto damaged = message;
    damaged[0] = 'X';
    EXPECT_FALSE(decodeFrameHeader(damaged, &error));
    EXPECT_NE(error.find("magic"), std::string::npos);
    damaged = message;
    damaged.pop_back();
    EXPECT_FALSE(decodeFrameHeader(damaged, &error));
    damaged = message;
    damaged[32] = 9;
    EXPECT_FALSE(decodeFrameHeader(damaged, &error));
    EXPECT_FALSE(decodeFrameHeader(std::span<const std::uint8_t>(message.data(), 10), &error));
    damaged = message;
    damaged[4] = 1;  // version 1: no flags, no video
    EXPECT_FALSE(decodeFrameHeader(damaged, &error));
    EXPECT_NE(error.find("version"), std::string::npos);
    damaged = message;
    damaged[34] = 1;
    EXPECT_FALSE(decodeFrameHeader(damaged, &error)) << "a key frame of a PNG";
    damaged[32] = 3;
    ASSERT_TRUE(decodeFrameHeader(damaged, &error)) << error;
    EXPECT_TRUE(decodeFrameHeader(damaged)->keyFrame);
    EXPECT_EQ(decodeFrameHeader(damaged)->codec, Codec::H264);
    damaged[34] = 16;
    EXPECT_FALSE(decodeFrameHeader(damaged, &error)) << "flags this version does not know";
    EXPECT_NE(error.find("flags"), std::string::npos);
    damaged = message;
    damaged[4] = 2;  // version 2: no approximation flags
    EXPECT_FALSE(decodeFrameHeader(damaged, &error));
    // The approximation flags, each alone and together.
    for (int bits = 0; bits < 8; ++bits) {
        FrameHeader a = h;
        a.reducedScale = bits & 1;
        a.splats = bits & 2;
        a.quantized = bits & 4;
        const auto encoded = encodeFrameHeader(a);
        std::vector<std::uint8_t> m(encoded.begin(), encoded.end());
        m.insert(m.end(), {1, 2, 3, 4, 5});
        EXPECT_EQ(m[34], bits << 1);
        const auto got = decodeFrameHeader(m, &error);
        ASSERT_TRUE(got) << error;
        EXPECT_EQ(got->reducedScale, a.reducedScale);
        EXPECT_EQ(got->splats, a.splats);
        EXPECT_EQ(got->quantized, a.quantized);
        EXPECT_FALSE(got->keyFrame);
    }
}

// One wording for what a data set cannot show, and one spelling of each render option.
TEST(RenderOptions, NamesRoundTripAndDataChecksSayWhy) {
    for (CullingMode m : {CullingMode::None, CullingMode::Cell, CullingMode::Vertex, CullingMode::Both})
        EXPECT_EQ(parseCullingMode(cullingModeName(m)), m);
    for (CellTestMethod m : {CellTestMethod::Hzb, CellTestMethod::OcclusionQueries}) EXPECT_EQ(parseCellTestMethod(cellTestMethodName(m)), m);
    EXPECT_FALSE(parseCullingMode("Both")) << "spellings are exact";
    EXPECT_FALSE(parseCellTestMethod("occlusion"));
    for (ImageFormat f : {ImageFormat::Png, ImageFormat::Jpeg, ImageFormat::Exr}) EXPECT_EQ(parseImageFormat(imageExtension(f)), f);
    EXPECT_EQ(parseImageFormat("jpeg"), ImageFormat::Jpeg);
    EXPECT_FALSE(parseImageFormat("tiff"));
    EXPECT_EQ(imageContentType(ImageFormat::Exr), "image/x-exr");
    DatasetInfo info;
    info.name = "run";
    info.timesteps = 3;
    info.colourBy = {"c_pe"};
    EXPECT_FALSE(timestepError(info, 2));
    EXPECT_EQ(timestepError(info, 3), "timestep 3 of \"run\", which has 3");
    EXPECT_FALSE(colourByError(info, ""));
    EXPECT_FALSE(colourByError(info, "c_pe"));
    EXPECT_EQ(colourByError(info, "vx"), "\"run\" has no column \"vx\" to colour by");
}

TEST(Errors, EveryCodeHasItsOwnSpellingAndTheStatusTheApiSends) {
    std::set<std::string_view> names;
    for (int c = 0; c <= static_cast<int>(ErrorCode::QueueFull); ++c) {
        const auto code = static_cast<ErrorCode>(c);
        EXPECT_TRUE(names.insert(errorCodeName(code)).second) << errorCodeName(code);
        EXPECT_GE(httpStatus(code), 400);
    }
    EXPECT_EQ(errorCodeName(ErrorCode::BadRequest), "bad_request");
    EXPECT_EQ(errorCodeName(ErrorCode::BadMessage), "bad_message") << "the socket's spelling stays its own";
    EXPECT_EQ(httpStatus(ErrorCode::UnknownDataset), 404);
    EXPECT_EQ(httpStatus(ErrorCode::QueueFull), 503);
    EXPECT_EQ(httpStatus(ErrorCode::NotFinished), 409);
    EXPECT_EQ(httpStatus(ErrorCode::TooLarge), 413);
}

} // namespace
} // namespace glyphcast::protocol
