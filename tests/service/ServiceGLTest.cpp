// The render service's GL parts on their own, on llvmpipe: movie jobs (frames on disk, limits,
// a restart), without the network. The timestep cache has its own (TimestepCacheTest.cpp).

#include "protocol/CameraPath.h"
#include "renderer/gl/EglContext.h"
#include "renderer/gl/Scene.h"
#include "server/encode/ImageFile.h"
#include "server/encode/MovieWriter.h"
#include "server/service/Jobs.h"
#include "server/service/RenderService.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

namespace glyphcast {
namespace {

using namespace std::chrono_literals;

// A render service and its jobs over one folder; a second JobManager on the folder is a restart.
class JobsGL : public ::testing::Test {
protected:
    void SetUp() override {
        service::ServiceConfig sc;
        sc.datasets = {{"crack", "synthetic:crack?n=3000"}};
        sc.stillDelay = 50ms;
        renderService = std::make_unique<service::RenderService>(sc);
    }
    void TearDown() override { renderService->stop(); }

    service::JobConfig config(std::size_t maxFrames = 100) const {
        service::JobConfig jc;
        jc.directory = dir.path() / "jobs";
        jc.maxFrames = maxFrames;
        return jc;
    }
    service::JobRequest orbit(std::size_t frames) const {
        service::JobRequest r;
        r.still.width = 48;
        r.still.height = 32;
        protocol::CameraPath path;
        path.shape = protocol::OrbitPath{};
        auto samples = protocol::samplePath(path, frames, renderService->datasets()[0].bounds, 1.5);
        r.frames = std::get<std::vector<protocol::CameraSample>>(samples);
        return r;
    }
    static service::JobStatus waitUntilEnded(const service::JobManager& jobs, const std::string& id) {
        for (int i = 0; i < 1200; ++i) {
            const auto st = jobs.status(id);
            if (st && st->state != service::JobState::Queued && st->state != service::JobState::Running) return *st;
            std::this_thread::sleep_for(50ms);
        }
        ADD_FAILURE() << "job " << id << " did not end in 60 s";
        return {};
    }

    test::TempDir dir;
    std::unique_ptr<service::RenderService> renderService;
};

TEST_F(JobsGL, FramesAreWrittenInOrderAndARestartStillServesThem) {
    std::string id;
    {
        service::JobManager jobs(*renderService, config());
        auto submitted = jobs.submit(orbit(3));
        ASSERT_TRUE(std::holds_alternative<std::string>(submitted)) << std::get<protocol::Error>(submitted).message;
        id = std::get<std::string>(submitted);
        const service::JobStatus st = waitUntilEnded(jobs, id);
        EXPECT_EQ(st.state, service::JobState::Done) << st.error;
        EXPECT_EQ(st.framesDone, 3u);
        const auto files = jobs.frameFiles(id);
        ASSERT_TRUE(files && files->size() == 3u);
        EXPECT_EQ((*files)[0].name, id + "/00000.png");
        const view::Image last = encode::readImageFile((*files)[2].path.string());
        EXPECT_EQ(last.width, 48);
        EXPECT_EQ(last.height, 32);
    }
    service::JobManager restarted(*renderService, config());
    const auto st = restarted.status(id);
    ASSERT_TRUE(st);
    EXPECT_EQ(st->state, service::JobState::Done);
    EXPECT_TRUE(restarted.frame(id, 2));
    EXPECT_FALSE(restarted.frame(id, 3));
    EXPECT_EQ(restarted.remove(id), service::JobManager::Removal::Deleted);
    EXPECT_FALSE(restarted.status(id));
}

// A movie job: its frames, and an MP4 of them that decodes to as many frames, served again
// after a restart.
TEST_F(JobsGL, AMovieJobWritesAnMp4OfItsFrames) {
    if (!encode::movieWriterAvailable()) GTEST_SKIP() << "built without MP4";
    std::string id;
    {
        service::JobManager jobs(*renderService, config());
        service::JobRequest r = orbit(5);
        r.movie = true;
        r.fps = 10;
        auto submitted = jobs.submit(r);
        ASSERT_TRUE(std::holds_alternative<std::string>(submitted)) << std::get<protocol::Error>(submitted).message;
        id = std::get<std::string>(submitted);
        const service::JobStatus st = waitUntilEnded(jobs, id);
        ASSERT_EQ(st.state, service::JobState::Done) << st.error;
        EXPECT_TRUE(st.movie && st.movieReady);
        EXPECT_GT(st.movieBytes, 0u);
        const auto movie = jobs.movie(id);
        ASSERT_TRUE(movie);
        const encode::DecodedMovie back = encode::decodeMovie(*movie);
        EXPECT_EQ(back.frames, 5u) << "the job's frame count";
        EXPECT_EQ(back.width, 48);
        EXPECT_EQ(back.height, 32);
        EXPECT_NE(service::toJson(st).find(R"("movie":{"format":"mp4","fps":1E1,"ready":true)"), std::string::npos) << service::toJson(st);
    }
    service::JobManager restarted(*renderService, config());
    EXPECT_TRUE(restarted.movie(id)) << "a restart serves the movie again";
    service::JobRequest plain = orbit(2);
    auto noMovie = restarted.submit(plain);
    ASSERT_TRUE(std::holds_alternative<std::string>(noMovie));
    EXPECT_FALSE(restarted.movie(std::get<std::string>(noMovie)));
}

TEST_F(JobsGL, RefusalsCarryTheirCodesAndAStoppedJobReadsBackAsFailed) {
    std::string id;
    {
        service::JobManager jobs(*renderService, config(50));
        auto tooLong = jobs.submit(orbit(51));
        ASSERT_TRUE(std::holds_alternative<protocol::Error>(tooLong));
        EXPECT_EQ(std::get<protocol::Error>(tooLong).code, protocol::ErrorCode::BadRequest);
        service::JobRequest elsewhere = orbit(2);
        elsewhere.still.dataset = 5;
        auto unknown = jobs.submit(elsewhere);
        ASSERT_TRUE(std::holds_alternative<protocol::Error>(unknown));
        EXPECT_EQ(std::get<protocol::Error>(unknown).code, protocol::ErrorCode::UnknownDataset);
        EXPECT_EQ(jobs.remove("0123456789abcdef"), service::JobManager::Removal::Unknown);

        auto submitted = jobs.submit(orbit(50));
        ASSERT_TRUE(std::holds_alternative<std::string>(submitted));
        id = std::get<std::string>(submitted);
    }  // the server stops with the job queued or running
    service::JobManager restarted(*renderService, config(50));
    const auto st = restarted.status(id);
    ASSERT_TRUE(st);
    EXPECT_TRUE(st->state == service::JobState::Failed || st->state == service::JobState::Done) << service::jobStateName(st->state);
    if (st->state == service::JobState::Failed) {
        EXPECT_FALSE(st->error.empty());
    }
}

TEST_F(JobsGL, EndedJobsOfEveryKindAreABoundedHistoryOnDiskToo) {
    service::JobConfig jc = config(50);
    jc.maxEnded = 3;
    jc.maxActive = 20;
    service::JobManager jobs(*renderService, jc);
    std::vector<std::string> ids;
    for (int k = 0; k < 8; ++k) {  // submitted and cancelled at once: empty, cancelled jobs
        auto submitted = jobs.submit(orbit(40));
        ASSERT_TRUE(std::holds_alternative<std::string>(submitted));
        ids.push_back(std::get<std::string>(submitted));
        EXPECT_NE(jobs.remove(ids.back()), service::JobManager::Removal::Unknown);
    }
    auto anyActive = [&] {
        for (const service::JobStatus& st : jobs.list())
            if (st.state == service::JobState::Queued || st.state == service::JobState::Running) return true;
        return false;
    };
    for (int i = 0; i < 1200 && anyActive(); ++i) std::this_thread::sleep_for(50ms);  // the first may be mid-frame
    ASSERT_FALSE(anyActive());
    EXPECT_LE(jobs.list().size(), 3u) << "cancelled and empty jobs are evicted like finished ones";
    EXPECT_FALSE(jobs.status(ids.front())) << "the oldest went first";
    EXPECT_TRUE(jobs.status(ids.back()));
    // Their folders go too (the worker deletes them off the lock).
    std::size_t folders = 8;
    for (int i = 0; i < 100 && folders > 3; ++i) {
        folders = 0;
        for (const auto& e : std::filesystem::directory_iterator(jc.directory)) folders += e.is_directory() ? 1 : 0;
        if (folders > 3) std::this_thread::sleep_for(50ms);
    }
    EXPECT_LE(folders, 3u);
}

} // namespace
} // namespace glyphcast
