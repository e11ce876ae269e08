#include "server/tools/RenderPath.h"

#include "server/tools/FrameStatsReport.h"
#include "server/tools/Median.h"

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace glyphcast::tools {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// The scene of each timestep the path asks for: the loaded one, or one other at a time.
class TimestepScenes {
public:
    TimestepScenes(data::ParticleSource& source, const data::LoadOptions& options, std::size_t loadedStep, gl::Scene& loaded, const PathRender& job)
        : source_(source), options_(options), loadedStep_(loadedStep), loaded_(loaded), job_(job) {
        options_.progress = nullptr;
    }

    // nullptr (and a message printed) when the timestep does not load.
    gl::Scene* get(std::uint64_t step) {
        if (step == loadedStep_) return &loaded_;
        if (other_ && otherStep_ == step) return other_.get();
        const auto t0 = Clock::now();
        auto loaded = data::loadFrame(source_, static_cast<std::size_t>(step), options_);
        if (auto* err = std::get_if<data::DataError>(&loaded)) {
            std::fprintf(stderr, "glyphcast-render: %s\n", err->what());
            return nullptr;
        }
        data::ParticleSet set = std::move(std::get<data::ParticleSet>(loaded));
        const glm::ivec3 grid = job_.grid.resolve(set.centreBounds());
        other_.reset();
        other_ = std::make_unique<gl::Scene>(std::move(set), grid, job_.positions, 0, true, loaded_.residency());
        otherStep_ = step;
        loadMs_ += msSince(t0);
        return other_.get();
    }
    double loadMs() const { return loadMs_; }

private:
    data::ParticleSource& source_;
    data::LoadOptions options_;
    std::size_t loadedStep_;
    gl::Scene& loaded_;
    const PathRender& job_;
    std::unique_ptr<gl::Scene> other_;
    std::uint64_t otherStep_ = 0;
    double loadMs_ = 0;
};

// The path's cameras, or nullopt (a message printed) when it cannot be sampled or asks for a
// timestep the source does not have.
std::optional<std::vector<protocol::CameraSample>> sampleCameras(const PathRender& job, const protocol::CameraPath& path, const data::ParticleSource& source, const protocol::Box3& bounds) {
    const std::size_t n = job.frames ? job.frames : protocol::pathFrameCount(path, job.fps);
    auto sampled = protocol::samplePath(path, n, bounds, static_cast<double>(job.width) / job.height);
    if (auto* e = std::get_if<std::string>(&sampled)) {
        std::fprintf(stderr, "glyphcast-render: --path %s: %s\n", job.pathFile.c_str(), e->c_str());
        return std::nullopt;
    }
    auto& samples = std::get<std::vector<protocol::CameraSample>>(sampled);
    for (const protocol::CameraSample& c : samples)
        if (c.timestep >= source.frameCount()) {
            std::fprintf(stderr, "glyphcast-render: --path %s asks for timestep %llu; %s has %zu\n", job.pathFile.c_str(),
                         static_cast<unsigned long long>(c.timestep), source.name().c_str(), source.frameCount());
            return std::nullopt;
        }
    return std::move(samples);
}

bool writeStatsJson(const std::string& file, const std::vector<gl::FrameStats>& frames) {
    std::ofstream out(file);
    out << "[\n";
    for (std::size_t k = 0; k < frames.size(); ++k) {
        out << "  ";
        writeFrameStatsJson(out, frames[k]);
        out << (k + 1 < frames.size() ? ",\n" : "\n");
    }
    out << "]\n";
    return static_cast<bool>(out);
}

// The medians of frames 2 on (the first has no owners from a frame before).
void printFrameMedians(const std::vector<gl::FrameStats>& frames) {
    std::vector<double> frameMs, drawn;
    for (std::size_t k = std::min<std::size_t>(1, frames.size() - 1); k < frames.size(); ++k) {
        frameMs.push_back(frames[k].wallMs);
        drawn.push_back(static_cast<double>(frames[k].glyphsDrawn()));
    }
    std::printf("frames    median of frames %zu-%zu: frame %.1f ms, %.0f glyphs drawn\n", std::min<std::size_t>(2, frames.size()), frames.size(),
                median(frameMs), median(drawn));
}

} // namespace

std::optional<std::string> framePattern(const std::string& pattern, std::size_t k) {
    std::string out;
    int conversions = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            out.push_back(pattern[i]);
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            out.push_back('%');
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        const bool zero = j < pattern.size() && pattern[j] == '0';
        if (zero) ++j;
        int width = 0;
        while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) && width < 100) width = width * 10 + (pattern[j++] - '0');
        if (j >= pattern.size() || pattern[j] != 'd' || width > 20) return std::nullopt;
        std::string number = std::to_string(k);
        if (static_cast<int>(number.size()) < width) number.insert(0, static_cast<std::size_t>(width) - number.size(), zero ? '0' : ' ');
        out += number;
        ++conversions;
        i = j;
    }
    if (conversions != 1) return std::nullopt;
    return out;
}

int renderPath(const PathRender& job, const protocol::CameraPath& path, data::ParticleSource& source, const data::LoadOptions& options, std::size_t loadedStep, gl::Scene& scene,
               gl::FrameRenderer& renderer, const protocol::Box3& bounds) {
    const auto samples = sampleCameras(job, path, source, bounds);
    if (!samples) return 1;
    const bool exr = encode::imageFormatForPath(job.outPattern) == protocol::ImageFormat::Exr;
    // Movie frames: zlib level 1, as the server's stills and jobs (about twice as fast as 6 for
    // ~10% more bytes).
    encode::ImageWriteOptions frameOptions = job.writeOptions;
    frameOptions.pngCompression = 1;
    TimestepScenes scenes(source, options, loadedStep, scene, job);
    std::vector<double> renderMs, writeMs;
    std::vector<gl::FrameStats> frameStats;
    const auto start = Clock::now();
    for (std::size_t k = 0; k < samples->size(); ++k) {
        const protocol::CameraSample& c = (*samples)[k];
        gl::Scene* current = scenes.get(c.timestep);
        if (!current) return 1;
        auto t0 = Clock::now();
        frameStats.push_back(renderer.render(*current, c.camera, job.width, job.height, job.settings));
        const view::Image image = renderer.read(exr);
        renderMs.push_back(msSince(t0));
        std::printf("frame %-4zu %s\n", k, frameStatsLine(frameStats.back()).c_str());
        t0 = Clock::now();
        const std::string file = *framePattern(job.outPattern, k);
        const std::filesystem::path parent = std::filesystem::path(file).parent_path();
        if (!parent.empty()) std::filesystem::create_directories(parent);
        encode::writeImageFile(file, image, frameOptions);
        writeMs.push_back(msSince(t0));
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf("path      %s: %zu frames over %.3g s of path time, %dx%d\n", job.pathFile.c_str(), samples->size(), path.duration() - path.startTime(),
                job.width, job.height);
    std::printf("time      %.2f s, %.2f frames/s; per frame (median) render and readback %.1f ms, write %.1f ms; loading timesteps %.0f ms\n",
                seconds, static_cast<double>(samples->size()) / seconds, median(renderMs), median(writeMs), scenes.loadMs());
    printFrameMedians(frameStats);
    std::printf("wrote     %s ... %s\n", framePattern(job.outPattern, 0)->c_str(), framePattern(job.outPattern, samples->size() - 1)->c_str());
    if (!job.statsJson.empty()) {
        if (!writeStatsJson(job.statsJson, frameStats)) {
            std::fprintf(stderr, "glyphcast-render: cannot write %s\n", job.statsJson.c_str());
            return 1;
        }
        std::printf("wrote     %s\n", job.statsJson.c_str());
    }
    return 0;
}

} // namespace glyphcast::tools