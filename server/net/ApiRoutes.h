#pragma once

// The HTTP API's answers that need no streaming and no waiting: /api/datasets, /api/stats and
// /api/jobs[/ID[/frames/K]] (docs/PROTOCOL.md). No Beast: the network layer authenticates the
// request first and sends the Reply.

#include "server/net/Reply.h"
#include "server/service/Bookmarks.h"
#include "server/service/Jobs.h"
#include "server/service/RenderService.h"

#include <chrono>
#include <optional>
#include <string_view>

namespace glyphcast::net {

Reply datasetsReply(const service::RenderService& service);
// `started`: when the server started (its uptime).
Reply statsReply(const service::RenderService& service, std::chrono::steady_clock::time_point started);
// `jobs` may be null (a server without --jobs-dir: 404). `path` starts with /api/jobs.
Reply jobsReply(service::JobManager* jobs, const service::RenderService& service, Method method, std::string_view path, const std::string& body);
// /api/bookmarks[?dataset=NAME[&name=NAME]]: GET the data set's list, POST {"dataset", "name",
// "view"} to add or replace one, DELETE one by its query (docs/PROTOCOL.md, "Bookmarks").
Reply bookmarksReply(service::BookmarkStore& store, const service::RenderService& service, Method method, std::string_view target, const std::string& body);
// POST /api/jobs in its two steps: the refusal that needs no parsing (a full queue: 503 with
// Retry-After), and the parse, path sampling and submission, which can take a while for a
// long path (the network layer runs it off its threads).
std::optional<Reply> jobRefusedEarly(const service::JobManager& jobs);
Reply submitJob(service::JobManager& jobs, const service::RenderService& service, const std::string& body);

} // namespace glyphcast::net