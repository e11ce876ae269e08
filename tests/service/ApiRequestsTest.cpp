// The HTTP API's request bodies on their own: what each field becomes, and each refusal with
// its code and reason (the server tests see the same through HTTP).

#include "server/service/ApiRequests.h"
#include "tests/support/ApiDatasets.h"

#include <gtest/gtest.h>

namespace glyphcast {
namespace {

using protocol::ErrorCode;

protocol::Error refusal(const std::variant<service::StillRequest, protocol::Error>& r) {
    EXPECT_TRUE(std::holds_alternative<protocol::Error>(r));
    return std::holds_alternative<protocol::Error>(r) ? std::get<protocol::Error>(r) : protocol::Error{};
}

TEST(ApiRequests, ARenderRequestTakesEachFieldOnce) {
    const protocol::Limits limits;
    auto r = service::parseRenderRequest(R"({"dataset":"run","timestep":3,"width":320,"height":200,"format":"jpeg","quality":70,
        "culling":"cell","cellTest":"queries","colourBy":"c_pe","colourMap":"coolwarm","colourRange":[-4,-2.5],"hiddenTypes":["type 2"],
        "clip":{"slab":{"axis":"y","range":[1,2.5]},"cap":true},"ambientOcclusion":true,"look":{"radiusScale":0.5,"radii":"covalent"},"camera":{"eye":[1,2,30],"target":[1,2,3],"fov":40}})", test::apiDatasets(), limits);
    ASSERT_TRUE(std::holds_alternative<service::StillRequest>(r)) << std::get<protocol::Error>(r).message;
    const auto& s = std::get<service::StillRequest>(r);
    EXPECT_EQ(s.dataset, 1u);
    EXPECT_EQ(s.timestep, 3u);
    EXPECT_EQ(s.width, 320);
    EXPECT_EQ(s.height, 200);
    EXPECT_EQ(s.format, protocol::ImageFormat::Jpeg);
    EXPECT_EQ(s.quality, 70);
    EXPECT_EQ(s.culling, protocol::CullingMode::Cell);
    EXPECT_EQ(s.cellTest, protocol::CellTestMethod::OcclusionQueries);
    EXPECT_EQ(s.colourBy, "c_pe");
    EXPECT_EQ(s.colourMap, protocol::ColourMap::Coolwarm);
    EXPECT_EQ(s.colourRange, (protocol::ColourRange{false, -4, -2.5}));
    EXPECT_EQ(s.hiddenTypes, (std::vector<std::string>{"type 2"}));
    EXPECT_EQ(s.clip.slab, (protocol::ClipSlab{1, 1.0, 2.5}));
    EXPECT_TRUE(s.clip.cap);
    EXPECT_TRUE(s.ambientOcclusion);
    EXPECT_EQ(s.look.radiusScale, 0.5);
    EXPECT_EQ(s.look.radii, protocol::RadiusSet::Covalent);
    EXPECT_TRUE(std::get<service::StillRequest>(service::parseRenderRequest(R"({"colourRange":null})", test::apiDatasets(), limits)).colourRange.automatic);
    EXPECT_EQ(s.camera.eye, glm::dvec3(1, 2, 30));
    EXPECT_EQ(s.camera.fovYDegrees, 40.0);

    auto d = service::parseRenderRequest("{}", test::apiDatasets(), limits);
    ASSERT_TRUE(std::holds_alternative<service::StillRequest>(d));
    EXPECT_EQ(std::get<service::StillRequest>(d).format, protocol::ImageFormat::Png) << "defaults: the first data set, front view, PNG";
    EXPECT_EQ(std::get<service::StillRequest>(d).dataset, 0u);
}

TEST(ApiRequests, RefusalsCarryTheirCodeAndSayWhy) {
    const protocol::Limits limits;
    struct Case {
        const char* body;
        ErrorCode code;
        const char* says;
    } cases[] = {
        {"[1]", ErrorCode::BadRequest, "must be a JSON object"},
        {"{", ErrorCode::BadRequest, "not valid JSON"},
        {R"({"dataset":"nope"})", ErrorCode::UnknownDataset, "no data set named \"nope\""},
        {R"({"format":"gif"})", ErrorCode::BadRequest, "\"format\" must be png, jpg or exr"},
        {R"({"width":100000})", ErrorCode::BadRequest, "\"width\" must be an integer in 1..4096"},
        {R"({"camera":[1,2,3]})", ErrorCode::BadRequest, "\"camera\": camera must be a JSON object"},
        {R"({"camera":{"eye":[0,0,1]}})", ErrorCode::BadRequest, "camera needs \"target\""},
        {R"({"camera":{"eye":[0,0,1],"target":[0,0,0]},"view":"iso"})", ErrorCode::BadRequest, "not both"},
        {R"({"dataset":"run","timestep":4})", ErrorCode::BadRequest, "timestep 4 of \"run\", which has 4"},
        {R"({"colourBy":"vx"})", ErrorCode::BadRequest, "no column \"vx\""},
        {R"({"shading":"toon"})", ErrorCode::BadRequest, "unknown field \"shading\""},
        {R"({"hiddenTypes":[3]})", ErrorCode::BadRequest, "type names of at most 64 characters"},
        {R"({"look":{"radiusScale":1000}})", ErrorCode::BadRequest, "\"look.radiusScale\" must be a number in 0.01..100"},
        {R"({"ambientOcclusion":"yes"})", ErrorCode::BadRequest, "\"ambientOcclusion\" must be true or false"},
        {R"({"clip":{"plane":{"normal":[0,0,0],"offset":1}}})", ErrorCode::BadRequest, "\"clip.plane.normal\" must be 3 finite numbers, not all 0"},
        {R"({"colourMap":"jet"})", ErrorCode::BadRequest, "\"colourMap\" must be viridis, coolwarm or categorical"},
        {R"({"colourRange":[2,1]})", ErrorCode::BadRequest, "lo <= hi"},
        {R"({"colourRange":[1]})", ErrorCode::BadRequest, "\"colourRange\" must be null"},
        {R"({"colourRange":[0,1e39]})", ErrorCode::BadRequest, "finite numbers"},
    };
    for (const Case& c : cases) {
        const protocol::Error e = refusal(service::parseRenderRequest(c.body, test::apiDatasets(), limits));
        EXPECT_EQ(e.code, c.code) << c.body;
        EXPECT_NE(e.message.find(c.says), std::string::npos) << c.body << " -> " << e.message;
    }
    EXPECT_EQ(protocol::httpStatus(refusal(service::parseRenderRequest(R"({"dataset":"nope"})", test::apiDatasets(), limits)).code), 404);
}

TEST(ApiRequests, AJobSamplesItsPathIntoFrames) {
    const protocol::Limits limits;
    auto j = service::parseJobRequest(R"({"dataset":"crack","width":64,"height":48,"frames":5,"path":{"orbit":{"degrees":90,"duration":2}}})", test::apiDatasets(),
                                      limits, 100);
    ASSERT_TRUE(std::holds_alternative<service::JobRequest>(j)) << std::get<protocol::Error>(j).message;
    const auto& job = std::get<service::JobRequest>(j);
    EXPECT_EQ(job.frames.size(), 5u);
    EXPECT_EQ(job.still.width, 64);
    EXPECT_NE(job.frames.front().camera.eye, job.frames.back().camera.eye) << "the orbit moves";
    EXPECT_FALSE(job.movie);
    EXPECT_DOUBLE_EQ(job.fps, 2.0) << "5 frames over 2 s of path";
    auto movie = service::parseJobRequest(R"({"fps":12,"movie":"mp4","path":{"orbit":{"duration":1}}})", test::apiDatasets(), limits, 100);
    ASSERT_TRUE(std::holds_alternative<service::JobRequest>(movie));
    EXPECT_TRUE(std::get<service::JobRequest>(movie).movie);
    EXPECT_DOUBLE_EQ(std::get<service::JobRequest>(movie).fps, 12.0);
    for (const char* bad : {R"({"movie":"avi","path":{"orbit":{}}})", R"({"movie":"mp4","format":"exr","path":{"orbit":{}}})"}) {
        auto refused = service::parseJobRequest(bad, test::apiDatasets(), limits, 100);
        ASSERT_TRUE(std::holds_alternative<protocol::Error>(refused)) << bad;
        EXPECT_NE(std::get<protocol::Error>(refused).message.find("movie"), std::string::npos) << std::get<protocol::Error>(refused).message;
    }

    auto none = service::parseJobRequest(R"({"frames":5})", test::apiDatasets(), limits, 100);
    ASSERT_TRUE(std::holds_alternative<protocol::Error>(none));
    EXPECT_EQ(std::get<protocol::Error>(none).message, "a job needs a \"path\"");
    auto many = service::parseJobRequest(R"({"frames":500,"path":{"orbit":{}}})", test::apiDatasets(), limits, 100);
    ASSERT_TRUE(std::holds_alternative<protocol::Error>(many));
    EXPECT_NE(std::get<protocol::Error>(many).message.find("1..100"), std::string::npos);
    auto badPath = service::parseJobRequest(R"({"frames":5,"path":{"orbit":{},"fly":{}}})", test::apiDatasets(), limits, 100);
    ASSERT_TRUE(std::holds_alternative<protocol::Error>(badPath));
    EXPECT_NE(std::get<protocol::Error>(badPath).message.find("\"path\": "), std::string::npos);
}

} // namespace
} // namespace glyphcast
