// Picking and colouring through the render service, without the network, on llvmpipe: a click
// names the particle the file names (its id, else its place), where it is and what the scene
// holds for it; the background is a miss; a pick before anything is shown is refused with its
// reason. A column, a map and a range change what the frame's stats tell the legend, and only
// the column is read.

#include "protocol/Messages.h"
#include "server/service/RenderService.h"

#include "tests/support/ServiceViewer.h"
#include "tests/support/TestSupport.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <string>

namespace glyphcast {
namespace {

using namespace std::chrono_literals;
namespace json = boost::json;
using test::Viewer;

// Five big atoms on a line in x (x = 4, 12, .., 36; y = z = 20), their ids out of order, a
// colour column; timestep `step` moves them all +step/100 in y.
const std::uint32_t kIds[5] = {101, 55, 7, 300, 42};
std::string atoms(int step, bool ids) {
    std::string text = "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n5\nITEM: BOX BOUNDS pp pp pp\n0 40\n0 40\n0 40\n";
    text += ids ? "ITEM: ATOMS id type x y z radius c_pe\n" : "ITEM: ATOMS type x y z radius c_pe\n";
    for (int a = 0; a < 5; ++a)
        text += (ids ? std::to_string(kIds[a]) + " " : std::string()) + std::to_string(a % 2 + 1) + " " + std::to_string(4 + 8 * a) + " " +
                std::to_string(20 + step / 100) + " 20 3.0 " + std::to_string(-1.5 * a) + "\n";
    return text;
}

// Looking down -z at the middle of the line from 60 away, 40 degrees high, 2:1.
protocol::Camera front(double y = 20) {
    protocol::Camera c;
    c.eye = {20, y, 80};
    c.target = {20, y, 20};
    c.fovYDegrees = 40;
    return c;
}

// Where x = `x` (on the line through the target) falls across a 2:1 image of front().
double across(double x) { return 0.5 + (x - 20) / (2 * 2 * 60 * std::tan(20 * 3.14159265358979 / 180)); }

protocol::Pick pickAt(double x, double y, std::uint64_t seq) { return protocol::Pick{x, y, seq}; }

class PickGL : public ::testing::Test {
protected:
    std::unique_ptr<service::RenderService> serve(const std::string& spec) {
        service::ServiceConfig sc;
        sc.datasets = {{"line", spec}};
        sc.stillDelay = 20ms;
        return std::make_unique<service::RenderService>(sc);
    }
    test::TempDir dir;
};

TEST_F(PickGL, AClickNamesTheFilesParticleWhereItIsAndItsColumns) {
    const std::string path = dir.write("line.lammpstrj", atoms(0, true) + atoms(500, true));
    auto service = serve(path);
    Viewer v(*service);
    v.apply(pickAt(0.5, 0.5, 1));
    const std::optional<json::object> early = v.next("error");
    ASSERT_TRUE(early);
    EXPECT_EQ(early->at("code").as_string(), "unavailable");
    EXPECT_EQ(early->at("message").as_string(), "pick 1: nothing shown yet");
    v.apply(protocol::Viewport{200, 100, 1.0});
    v.show(front());
    ASSERT_TRUE(v.next("stats"));
    for (int a = 0; a < 5; ++a) {
        SCOPED_TRACE("atom " + std::to_string(a));
        v.apply(pickAt(across(4 + 8 * a), 0.5, 10 + a));
        const std::optional<json::object> r = v.next("pick");
        ASSERT_TRUE(r);
        EXPECT_EQ(r->at("seq").to_number<int>(), 10 + a);
        ASSERT_TRUE(r->at("hit").as_bool());
        EXPECT_EQ(r->at("dataset").as_string(), "line");
        EXPECT_EQ(r->at("timestep").to_number<int>(), 0);
        EXPECT_EQ(r->at("id").to_number<std::uint32_t>(), kIds[a]) << "the file's id, not the grid's order";
        EXPECT_EQ(r->at("idKind").as_string(), "id");
        EXPECT_EQ(r->at("typeName").as_string(), "type " + std::to_string(a % 2 + 1));
        const json::array& p = r->at("position").as_array();
        EXPECT_NEAR(p[0].to_number<double>(), 4 + 8 * a, 1e-5);
        EXPECT_NEAR(p[1].to_number<double>(), 20, 1e-5);
        EXPECT_NEAR(r->at("radius").to_number<double>(), 3.0, 1e-6);
    }
    v.apply(pickAt(0.5, 0.04, 20));
    const std::optional<json::object> miss = v.next("pick");
    ASSERT_TRUE(miss);
    EXPECT_FALSE(miss->at("hit").as_bool()) << "the background";
    EXPECT_FALSE(miss->contains("id"));

    // Another timestep, coloured by c_pe: the atoms moved +5 in y, the ids follow them.
    protocol::Settings next;
    next.timestep = 1;
    next.colourBy = "c_pe";
    next.highlight = std::vector<std::uint32_t>{300};
    v.apply(next);
    v.show(front(25));
    for (;;) {
        const std::optional<json::object> st = v.next("stats");
        ASSERT_TRUE(st);
        if (st->at("timestep").to_number<int>() == 1) break;
    }
    v.apply(pickAt(across(28), 0.5, 30));
    const std::optional<json::object> moved = v.next("pick");
    ASSERT_TRUE(moved && moved->at("hit").as_bool());
    EXPECT_EQ(moved->at("timestep").to_number<int>(), 1);
    EXPECT_EQ(moved->at("id").to_number<std::uint32_t>(), 300u);
    EXPECT_NEAR(moved->at("position").as_array()[1].to_number<double>(), 25, 1e-5);
    EXPECT_NEAR(moved->at("values").as_object().at("c_pe").to_number<double>(), -4.5, 1e-6) << "the colour column, for the atom picked";
}

// A session's clip: what it cuts away is neither drawn nor picked, and the stats count it.
TEST_F(PickGL, AClipRemovesWhatItCutsFromTheFrameAndThePicks) {
    auto service = serve(dir.write("line.lammpstrj", atoms(0, true)));
    Viewer v(*service);
    v.apply(protocol::Viewport{200, 100, 1.0});
    protocol::Settings clip;
    clip.clip = protocol::Clip{};
    clip.clip->slab = protocol::ClipSlab{0, 0.0, 16.0};  // keeps the atoms at x = 4 and 12
    v.apply(clip);
    v.show(front());
    for (;;) {
        const std::optional<json::object> st = v.next("stats");
        ASSERT_TRUE(st);
        if (st->at("clipped").to_number<int>() == 3) break;
    }
    v.apply(pickAt(across(12), 0.5, 1));
    const std::optional<json::object> kept = v.next("pick");
    ASSERT_TRUE(kept && kept->at("hit").as_bool());
    EXPECT_EQ(kept->at("id").to_number<std::uint32_t>(), kIds[1]);
    v.apply(pickAt(across(28), 0.5, 2));
    const std::optional<json::object> cut = v.next("pick");
    ASSERT_TRUE(cut);
    EXPECT_FALSE(cut->at("hit").as_bool()) << "the atom at x = 28 is clipped away";
}

// The next stats whose colouring `pred` accepts (frames for older settings may come first).
json::object statsWhere(Viewer& v, const std::function<bool(const json::value&)>& pred) {
    for (int i = 0; i < 50; ++i) {
        const std::optional<json::object> st = v.next("stats");
        if (!st) break;
        if (pred(st->at("colour"))) return *st;
    }
    ADD_FAILURE() << "no frame with that colouring";
    return {};
}

TEST_F(PickGL, AColumnAMapAndARangeReachTheLegendAndOnlyTheColumnIsRead) {
    auto service = serve(dir.write("line.lammpstrj", atoms(0, true)));
    Viewer v(*service);
    v.apply(protocol::Viewport{200, 100, 1.0});
    v.show(front());
    statsWhere(v, [](const json::value& c) { return c.is_null(); });
    const std::uint64_t loads = service->stats().cacheLoads;
    protocol::Settings colour;
    colour.colourBy = "c_pe";
    v.apply(colour);
    json::object st = statsWhere(v, [](const json::value& c) { return c.is_object(); });
    const json::object& legend = st.at("colour").as_object();
    EXPECT_EQ(legend.at("column").as_string(), "c_pe");
    EXPECT_EQ(legend.at("map").as_string(), "viridis");
    EXPECT_EQ(legend.at("range").as_array()[0].to_number<double>(), -6.0) << "the timestep's own range";
    EXPECT_EQ(legend.at("range").as_array()[1].to_number<double>(), 0.0);
    EXPECT_EQ(service->stats().cacheLoads, loads + 1) << "the column alone was read";
    protocol::Settings map;
    map.colourMap = protocol::ColourMap::Coolwarm;
    map.colourRange = protocol::ColourRange{false, -3, -1};
    v.apply(map);
    st = statsWhere(v, [](const json::value& c) { return c.is_object() && c.at("map").as_string() == "coolwarm"; });
    EXPECT_EQ(st.at("colour").at("range").as_array()[0].to_number<double>(), -3.0);
    EXPECT_EQ(st.at("colour").at("range").as_array()[1].to_number<double>(), -1.0);
    EXPECT_EQ(service->stats().cacheLoads, loads + 1) << "a map and a range are shading only";
    colour.colourBy = "";
    v.apply(colour);
    statsWhere(v, [](const json::value& c) { return c.is_null(); });
}

TEST_F(PickGL, WithoutIdsAPickNamesThePlaceInTheFile) {
    auto service = serve(dir.write("places.lammpstrj", atoms(0, false)));
    Viewer v(*service);
    v.apply(protocol::Viewport{200, 100, 1.0});
    v.show(front());
    ASSERT_TRUE(v.next("stats"));
    v.apply(pickAt(across(20), 0.5, 1));
    const std::optional<json::object> r = v.next("pick");
    ASSERT_TRUE(r && r->at("hit").as_bool());
    EXPECT_EQ(r->at("id").to_number<int>(), 2) << "the third atom of the timestep";
    EXPECT_EQ(r->at("idKind").as_string(), "index");
}

} // namespace
} // namespace glyphcast
