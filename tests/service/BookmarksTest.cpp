// Bookmarks kept by the server: added, replaced by name, listed oldest first, deleted, bounded,
// written to their file and read back by the next store; a damaged file is set aside.

#include "server/service/Bookmarks.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <fstream>

namespace glyphcast {
namespace {

TEST(Bookmarks, AddReplaceDeleteAndReadBack) {
    test::TempDir dir;
    const auto file = dir.path() / "state" / "bookmarks.json";
    {
        service::BookmarkStore store(file);
        EXPECT_FALSE(store.put("crack", "front", R"({"camera":{"eye":[0,0,9],"target":[0,0,0]}})"));
        EXPECT_FALSE(store.put("crack", "tip", R"({"timestep":3})"));
        EXPECT_FALSE(store.put("plume", "front", R"({"timestep":1})"));
        EXPECT_FALSE(store.put("crack", "front", R"({"timestep":7})")) << "the same name replaces";
        const auto marks = store.list("crack");
        ASSERT_EQ(marks.size(), 2u);
        EXPECT_EQ(marks[0].name, "front");
        EXPECT_EQ(marks[0].view, R"({"timestep":7})");
        EXPECT_TRUE(store.remove("crack", "tip"));
        EXPECT_FALSE(store.remove("crack", "tip"));
        EXPECT_FALSE(store.remove("nothing", "tip"));
    }
    service::BookmarkStore again(file);
    ASSERT_EQ(again.list("crack").size(), 1u);
    EXPECT_EQ(again.list("crack")[0].view, R"({"timestep":7})");
    EXPECT_EQ(again.list("plume").size(), 1u);
    EXPECT_GT(again.list("plume")[0].savedUnixMs, 0);
}

TEST(Bookmarks, LimitsAndBadInputAreRefusedWithTheirReason) {
    service::BookmarkStore store;  // in memory
    for (std::size_t k = 0; k < service::BookmarkStore::kMaxPerDataset; ++k) ASSERT_FALSE(store.put("d", "b" + std::to_string(k), "{}"));
    const auto full = store.put("d", "one more", "{}");
    ASSERT_TRUE(full);
    EXPECT_NE(full->message.find("at most 64 bookmarks"), std::string::npos);
    EXPECT_FALSE(store.put("d", "b3", R"({"x":1})")) << "replacing is no new one";
    EXPECT_NE(store.put("e", "", "{}")->message.find("name"), std::string::npos);
    EXPECT_NE(store.put("e", std::string(65, 'x'), "{}")->message.find("name"), std::string::npos);
    EXPECT_NE(store.put("e", "a", "[1]")->message.find("JSON object or string"), std::string::npos);
    EXPECT_FALSE(store.put("e", "link", R"("t=3&eye=0.1,0.2,25.430733937858854")")) << "a string is kept as it is";
    EXPECT_EQ(store.list("e")[0].view, R"("t=3&eye=0.1,0.2,25.430733937858854")");
    EXPECT_NE(store.put("e", "a", "{")->message.find("JSON object"), std::string::npos);
    EXPECT_NE(store.put("e", "a", "{\"v\":\"" + std::string(20000, 'x') + "\"}")->message.find("16384"), std::string::npos);
}

TEST(Bookmarks, ADamagedFileIsSetAsideAndTheStoreStartsEmpty) {
    test::TempDir dir;
    const auto file = dir.path() / "bookmarks.json";
    std::ofstream(file) << R"({"datasets": {"crack": [{"name": "front"}]}})";
    std::string said;
    service::BookmarkStore store(file, [&](const std::string& line) { said = line; });
    EXPECT_TRUE(store.list("crack").empty());
    EXPECT_TRUE(std::filesystem::exists(file.string() + ".bad"));
    EXPECT_NE(said.find("unreadable"), std::string::npos);
    EXPECT_FALSE(store.put("crack", "front", "{}"));
    EXPECT_EQ(service::BookmarkStore(file).list("crack").size(), 1u);
}

} // namespace
} // namespace glyphcast
