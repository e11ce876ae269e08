// tools::CommandLine, the parser every tool uses: the forms it takes and the errors it gives.

#include "server/tools/CommandLine.h"
#include "server/tools/ServerBanner.h"

#include <gtest/gtest.h>

namespace {

using glyphcast::tools::CommandLine;

// A death test's regular expression that matches `text` literally.
std::string literal(const std::string& text) {
    std::string out;
    for (char c : text) {
        if (std::string("\\^$.|?*+()[]{}").find(c) != std::string::npos) out += '\\';
        out += c;
    }
    return out;
}

CommandLine exampleTool() {
    CommandLine cl("example", "usage: example [options]\n\nDoes nothing, carefully.", "Notes after the options.");
    cl.add()("data", CommandLine::value("SPEC"), "a data set (repeatable)")("port", CommandLine::value("N"), "a port")(
        "rate", CommandLine::value("HZ"), "a rate")("ramp", CommandLine::flag(), "a switch");
    return cl;
}

TEST(CommandLine, TakesBothValueFormsKeepsTheLastAndEveryRepeat) {
    CommandLine cl = exampleTool();
    cl.parse({"--data", "a", "--port=80", "--data=b", "--port", "81", "--ramp"});
    EXPECT_EQ(cl.all("data"), (std::vector<std::string>{"a", "b"}));
    EXPECT_EQ(cl.get("data"), "b");
    EXPECT_EQ(cl.integer("port", 0, 65535, 8080), 81) << "the last value wins, as wrappers that pass defaults first rely on";
    EXPECT_TRUE(cl.has("ramp"));
    EXPECT_FALSE(cl.has("rate"));
    EXPECT_EQ(cl.number("rate", 0, 1000, 60), 60) << "an absent option gives the fallback";
    EXPECT_EQ(cl.get("rate", "none"), "none");
}

TEST(CommandLine, ChoicesGoThroughTheirParserOrFailWithTheirMessage) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    auto parseMode = [](const std::string& v) -> std::optional<int> {
        if (v == "on") return 1;
        if (v == "off") return 0;
        return std::nullopt;
    };
    CommandLine cl = exampleTool();
    cl.add()("mode", CommandLine::value("on|off"), "a choice");
    cl.parse({"--mode", "off"});
    EXPECT_EQ(cl.choice("mode", parseMode, 7, "--mode must be on or off"), 0);
    EXPECT_EQ(cl.choice("rate", parseMode, 7, "unused"), 7) << "absent: the fallback";
    CommandLine bad = exampleTool();
    bad.add()("mode", CommandLine::value("on|off"), "a choice");
    bad.parse({"--mode", "maybe"});
    EXPECT_EXIT(bad.choice("mode", parseMode, 7, "--mode must be on or off"), testing::ExitedWithCode(2), literal("example: --mode must be on or off"));
}

TEST(CommandLine, HelpListsTheSynopsisEveryOptionAndTheNotes) {
    const std::string help = exampleTool().help();
    EXPECT_EQ(help.rfind("usage: example [options]\n\nDoes nothing, carefully.\n", 0), 0u) << help;
    for (const char* line : {"--data SPEC", "--port N", "--ramp", "-h [ --help ]", "Notes after the options."})
        EXPECT_NE(help.find(line), std::string::npos) << line << "\n" << help;
}

// The death tests run in a fresh process ("threadsafe"): a forked child of this one, whose
// libraries (OpenImageIO's) started threads, can hang in exit().
TEST(CommandLine, MalformedCommandLinesExitWithTheirReason) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    struct Case {
        std::vector<std::string> args;
        const char* error;
    };
    for (const Case& c : {Case{{"--bogus"}, "example: unknown option --bogus"}, Case{{"--dat", "x"}, "unknown option --dat"},
                          Case{{"--port"}, "example: --port needs a value"}, Case{{"stray"}, "unexpected argument stray"},
                          Case{{"--ramp=yes"}, "example: option '--ramp' does not take any arguments"}}) {
        EXPECT_EXIT(exampleTool().parse(c.args), testing::ExitedWithCode(2), literal(c.error)) << c.args.front();
        EXPECT_EXIT(exampleTool().parse(c.args), testing::ExitedWithCode(2), literal("(see example --help)"));
    }
}

TEST(CommandLine, NumbersOutsideTheirRangeAreRefusedByName) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    CommandLine cl = exampleTool();
    cl.parse({"--port", "70000", "--rate", "fast"});
    EXPECT_EXIT(cl.integer("port", 0, 65535, 8080), testing::ExitedWithCode(2), literal("--port needs an integer in 0..65535"));
    int w = 1, h = 1;
    CommandLine sized = exampleTool();
    sized.add()("size", CommandLine::value("WxH"), "a size");
    sized.parse({"--size", "640x480"});
    sized.size("size", 8192, w, h);
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 480);
    for (const char* bad : {"640", "640x", "x480", "0x480", "640x480x2", "9000x10", "640 x480"}) {
        CommandLine b = exampleTool();
        b.add()("size", CommandLine::value("WxH"), "a size");
        b.parse({"--size", bad});
        EXPECT_EXIT(b.size("size", 8192, w, h), testing::ExitedWithCode(2), literal("--size needs WxH with 1..8192 pixels each")) << bad;
    }
    EXPECT_EXIT(cl.number("rate", 0, 1000, 60), testing::ExitedWithCode(2), literal("--rate needs a number in [0, 1000]"));
}

// The server's banner (journald and Slurm keep it): a token from a file is never printed.
TEST(ServerBanner, PrintsOnlyATokenTheServerMade) {
    const std::string made = glyphcast::tools::openBanner("127.0.0.1", 8080, "auto", std::string("a1b2c3d4e5f60718293a4b5c"));
    EXPECT_NE(made.find("http://127.0.0.1:8080/?token=a1b2c3d4e5f60718293a4b5c"), std::string::npos) << made;
    const std::string fromFile = glyphcast::tools::openBanner("127.0.0.1", 8080, "@/home/u/.glyphcast/token", std::string("secret-from-the-file"));
    EXPECT_EQ(fromFile.find("secret-from-the-file"), std::string::npos) << fromFile;
    EXPECT_NE(fromFile.find("/home/u/.glyphcast/token"), std::string::npos) << fromFile;
    EXPECT_NE(glyphcast::tools::openBanner("::1", 9000, "none", std::nullopt).find("http://[::1]:9000/"), std::string::npos);
}

} // namespace
