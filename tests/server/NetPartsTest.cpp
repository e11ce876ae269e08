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

TEST(Access, LoopbackServesLiteralLoopbackHostsAndAllowedOriginsOnly) {
    net::Access loopback("secret-token-1234", {"https://viz.example.org"}, "127.0.0.1");
    EXPECT_TRUE(loopback.hostAllowed("localhost:8080"));
    EXPECT_TRUE(loopback.hostAllowed("127.0.0.1:8080"));
    EXPECT_TRUE(loopback.hostAllowed("127.3.4.5"));
    EXPECT_TRUE(loopback.hostAllowed("[::1]:8080"));
    EXPECT_TRUE(loopback.hostAllowed("viz.example.org"));
    EXPECT_FALSE(loopback.hostAllowed("evil.example:8080")) << "DNS rebinding";
    EXPECT_FALSE(loopback.hostAllowed("127.evil.example:8080")) << "a name that starts with 127. is somebody's DNS";
    EXPECT_FALSE(loopback.hostAllowed("127.0.0.1.evil.example"));
    EXPECT_FALSE(loopback.hostAllowed("localhost.evil.example"));
    EXPECT_FALSE(loopback.hostAllowed(""));
    for (const char* bind : {"::1", "[::1]", "localhost", "127.0.0.2"})
        EXPECT_FALSE(net::Access(std::nullopt, {}, bind).hostAllowed("evil.example")) << "bound to " << bind << " the Host check is on";
    EXPECT_TRUE(net::Access(std::nullopt, {}, "0.0.0.0").hostAllowed("evil.example")) << "on a network interface the token guards it";
    EXPECT_TRUE(loopback.originAllowed("", "localhost:8080"));
    EXPECT_TRUE(loopback.originAllowed("http://localhost:8080", "localhost:8080"));
    EXPECT_TRUE(loopback.originAllowed("https://viz.example.org", "localhost:8080"));
    EXPECT_FALSE(loopback.originAllowed("http://evil.example", "localhost:8080"));
}

TEST(Access, TheTokenOrASessionCookieThatIsNotTheTokenAndLapses) {
    using Credential = net::Access::Credential;
    net::Access access("secret-token-1234", {}, "127.0.0.1");
    access.setCookieName("glyphcast_8080");
    const auto t0 = net::Access::Clock::now();
    EXPECT_EQ(access.check("Bearer secret-token-1234", "/", ""), Credential::Valid);
    EXPECT_EQ(access.check("Bearer secret-token-1235", "/", ""), Credential::Wrong);
    EXPECT_EQ(access.check("", "/?token=secret-token-1234", ""), Credential::Valid);
    EXPECT_EQ(access.check("", "/?token=nope", ""), Credential::Wrong);
    EXPECT_EQ(access.check("", "/", ""), Credential::Absent);
    EXPECT_EQ(access.check("", "/", "glyphcast_8080=secret-token-1234"), Credential::Absent) << "the raw token is no cookie";

    const std::string setCookie = access.openSession(t0);
    ASSERT_TRUE(setCookie.starts_with("glyphcast_8080="));
    EXPECT_NE(setCookie.find("HttpOnly; SameSite=Strict; Path=/; Max-Age=43200"), std::string::npos) << setCookie;
    const std::string value = setCookie.substr(15, setCookie.find(';') - 15);
    EXPECT_EQ(value.size(), 64u);
    EXPECT_EQ(value.find("secret-token-1234"), std::string::npos);
    EXPECT_NE(access.openSession(t0), setCookie) << "each page gets its own";
    EXPECT_EQ(access.check("", "/", "a=b; glyphcast_8080=" + value, t0 + std::chrono::hours(11)), Credential::Valid);
    EXPECT_EQ(access.check("", "/", "glyphcast_8080=" + value, t0 + std::chrono::hours(13)), Credential::Absent) << "sessions lapse";
    EXPECT_EQ(access.check("", "/", "glyphcast_8080=" + std::string(64, '0'), t0), Credential::Absent);
    EXPECT_TRUE(access.tokenValid(std::string("secret-token-1234")));
    EXPECT_FALSE(access.tokenValid(std::nullopt));
    EXPECT_EQ(net::Access(std::nullopt, {}, "127.0.0.1").check("", "/", ""), Credential::Valid) << "--token none";
}

TEST(HttpText, RedirectsStayOnThisSite) {
    EXPECT_EQ(net::localRedirect("/"), "/");
    EXPECT_EQ(net::localRedirect("/index.html"), "/index.html");
    EXPECT_EQ(net::localRedirect("//evil.example/"), "/evil.example/");
    EXPECT_EQ(net::localRedirect("/\\evil.example/"), "/evil.example/");
    EXPECT_EQ(net::localRedirect("///"), "/");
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
