// The network layer's Beast-free parts on their own: request text, access checks, static files.

#include "server/net/Access.h"
#include "server/net/HttpText.h"
#include "server/net/StaticFiles.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <fstream>

namespace {

using namespace glyphcast;

TEST(HttpText, TargetsQueriesAndCookies) {
    EXPECT_EQ(net::targetPath("/api/stats?token=x"), "/api/stats");
    EXPECT_EQ(net::queryParam("/?a=1&token=a%20b+c", "token"), "a b c");
    EXPECT_EQ(net::queryParam("/?flag&x=1", "flag"), "");
    EXPECT_FALSE(net::queryParam("/?tokens=1", "token"));
    EXPECT_EQ(net::cookie("a=1; glyphcast_token_8080=abc; b=2", "glyphcast_token_8080"), "abc");
    EXPECT_FALSE(net::cookie("a=1", "b"));
    EXPECT_EQ(net::percentDecode("%2e%2E/x+y"), "../x+y") << "'+' is a space only in queries";
    EXPECT_EQ(net::hostName("HTTP://[::1]:8080"), "::1");
    EXPECT_EQ(net::hostName("LocalHost:80"), "localhost");
    EXPECT_TRUE(net::sameToken("abc", "abc"));
    EXPECT_FALSE(net::sameToken("abc", "abd"));
    EXPECT_FALSE(net::sameToken("abc", "abcd"));
    EXPECT_EQ(net::errorJson(protocol::ErrorCode::NotFound, "no \"x\""), R"({"error":{"code":"not_found","message":"no \"x\""}})");
}

TEST(Access, LoopbackServesLoopbackNamesAndAllowedOriginsOnly) {
    net::Access loopback("secret-token-1234", {"https://viz.example.org"}, "127.0.0.1");
    loopback.setCookieName("glyphcast_token_1");
    EXPECT_TRUE(loopback.hostAllowed("localhost:8080"));
    EXPECT_TRUE(loopback.hostAllowed("127.0.0.1:8080"));
    EXPECT_TRUE(loopback.hostAllowed("viz.example.org"));
    EXPECT_FALSE(loopback.hostAllowed("evil.example:8080")) << "DNS rebinding";
    EXPECT_TRUE(net::Access(std::nullopt, {}, "0.0.0.0").hostAllowed("evil.example")) << "on a network interface the token guards it";
    EXPECT_TRUE(loopback.originAllowed("", "localhost:8080"));
    EXPECT_TRUE(loopback.originAllowed("http://localhost:8080", "localhost:8080"));
    EXPECT_TRUE(loopback.originAllowed("https://viz.example.org", "localhost:8080"));
    EXPECT_FALSE(loopback.originAllowed("http://evil.example", "localhost:8080"));
    EXPECT_EQ(loopback.presentedToken("Bearer t1", "/?token=t2", "glyphcast_token_1=t3"), "t1");
    EXPECT_EQ(loopback.presentedToken("", "/?token=t2", "glyphcast_token_1=t3"), "t2");
    EXPECT_EQ(loopback.presentedToken("", "/", "glyphcast_token_1=t3"), "t3");
    EXPECT_FALSE(loopback.presentedToken("Basic x", "/", "other=t3"));
    EXPECT_TRUE(loopback.tokenValid(std::string("secret-token-1234")));
    EXPECT_FALSE(loopback.tokenValid(std::string("secret-token-1235")));
    EXPECT_FALSE(loopback.tokenValid(std::nullopt));
    EXPECT_TRUE(net::Access(std::nullopt, {}, "127.0.0.1").tokenValid(std::nullopt)) << "--token none";
}

TEST(StaticFiles, ServesTheRootsFilesAndNothingBeyond) {
    glyphcast::test::TempDir dir;
    const std::filesystem::path root = std::filesystem::canonical(dir.path());
    std::filesystem::create_directories(root / "web");
    std::ofstream(root / "web" / "index.html") << "<p>hi</p>";
    std::ofstream(root / "web" / ".secret") << "no";
    std::ofstream(root / "outside.txt") << "no";
    const std::filesystem::path web = root / "web";
    const net::Reply index = net::staticFile(web, "/");
    EXPECT_EQ(index.status, 200);
    EXPECT_EQ(index.body, "<p>hi</p>");
    EXPECT_EQ(index.contentType, "text/html; charset=utf-8");
    EXPECT_TRUE(index.fileBody);
    for (const char* bad : {"/../outside.txt", "/%2e%2e/outside.txt", "/.secret", "/missing.js"}) EXPECT_EQ(net::staticFile(web, bad).status, 404) << bad;
    EXPECT_EQ(net::staticFile(web, "/a\\b").status, 400);
    std::filesystem::create_symlink(root / "outside.txt", web / "link.txt");
    EXPECT_EQ(net::staticFile(web, "/link.txt").status, 404) << "a symlink out of the root";
}

} // namespace
