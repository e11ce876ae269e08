#include "renderer/data/FileSeries.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <sys/stat.h>

namespace glyphcast::data::series {
namespace fs = std::filesystem;
namespace {

struct Member {
    std::string path;
    std::string part;  // what '*' stands for
    std::size_t firstFrame = 0, frames = 0;
    std::uint64_t size = 0;
    std::int64_t mtimeNs = 0;
    std::vector<FrameLabel> labels;
};

// Numbers first, by value (then by spelling: 007 after 7), then the rest by name.
bool before(const std::string& a, const std::string& b) {
    auto number = [](const std::string& s) -> std::optional<std::uint64_t> {
        if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
        return std::stoull(s);
    };
    const auto na = number(a), nb = number(b);
    if (na && nb) return *na != *nb ? *na < *nb : a < b;
    if (na || nb) return na.has_value();
    return a < b;
}

bool statFile(const std::string& path, std::uint64_t& size, std::int64_t& mtimeNs) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
    size = static_cast<std::uint64_t>(st.st_size);
    mtimeNs = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
    return true;
}

class SeriesSource final : public ParticleSource {
public:
    SeriesSource(std::string pattern, OpenFile openFile) : pattern_(std::move(pattern)), openFile_(std::move(openFile)) {
        const fs::path p(pattern_);
        folder_ = p.has_parent_path() ? p.parent_path() : fs::path(".");
        const std::string name = p.filename().string();
        const std::size_t star = name.find('*');
        prefix_ = name.substr(0, star);
        suffix_ = name.substr(star + 1);
        std::error_code ec;
        if (!fs::is_directory(folder_, ec)) throw DataError(pattern_, "", "no such folder " + folder_.string());
        addNew();
        if (members_.empty()) {
            if (waiting_) throw *waiting_;
            throw DataError(pattern_, "", "no file matches the pattern");
        }
    }

    std::string name() const override { return pattern_; }
    std::string format() const override { return format_; }
    std::size_t frameCount() const override { return members_.empty() ? 0 : members_.back().firstFrame + members_.back().frames; }
    std::vector<std::string> attributeNames() const override { return attributes_; }
    bool followable() const override { return true; }

    FrameLabel frameLabel(std::size_t frame) const override {
        const Member* m = memberOf(frame);
        return m ? m->labels[frame - m->firstFrame] : FrameLabel{};
    }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        const Member* m = memberOf(frame);
        if (!m) throw DataError(pattern_, "", "timestep index " + std::to_string(frame) + " does not exist (the series has " + std::to_string(frameCount()) + ")");
        std::uint64_t size = 0;
        std::int64_t mtime = 0;
        if (!statFile(m->path, size, mtime)) throw DataError(m->path, "", "the file is gone since the series was read");
        if (size != m->size || mtime != m->mtimeNs)
            throw DataError(m->path, "", "the file changed since the series was read (" + std::to_string(m->size) + " bytes then, " + std::to_string(size) + " now)");
        std::unique_ptr<ParticleSource> source = openFile_(m->path);
        if (source->frameCount() < m->frames) throw DataError(m->path, "", "the file holds fewer timesteps than when the series was read");
        return source->loadFrame(frame - m->firstFrame, options);
    }

    std::size_t refresh() override {
        const std::size_t before = frameCount();
        // A file already read that is gone or shorter lost its timesteps.
        for (const Member& m : members_) {
            std::uint64_t size = 0;
            std::int64_t mtime = 0;
            if (!statFile(m.path, size, mtime)) throw DataError(m.path, "", "the file is gone: its timesteps are lost");
            if (size < m.size) throw DataError(m.path, "", "the file was cut or rewritten (" + std::to_string(m.size) + " bytes then, " + std::to_string(size) + " now)");
        }
        addNew();
        return frameCount() - before;
    }

private:
    const Member* memberOf(std::size_t frame) const {
        auto it = std::upper_bound(members_.begin(), members_.end(), frame, [](std::size_t f, const Member& m) { return f < m.firstFrame; });
        if (it == members_.begin()) return nullptr;
        --it;
        return frame < it->firstFrame + it->frames ? &*it : nullptr;
    }

    // The matching files after the last one read, in order, up to the first that cannot be
    // read: the newest of them may be being written (it waits); an older one is an error.
    void addNew() {
        std::vector<std::pair<std::string, std::string>> found;  // (part, path)
        std::error_code ec;
        for (const fs::directory_entry& e : fs::directory_iterator(folder_, ec)) {
            const std::string n = e.path().filename().string();
            if (n.size() < prefix_.size() + suffix_.size() || n.compare(0, prefix_.size(), prefix_) != 0 ||
                n.compare(n.size() - suffix_.size(), suffix_.size(), suffix_) != 0)
                continue;
            std::string part = n.substr(prefix_.size(), n.size() - prefix_.size() - suffix_.size());
            if (part.empty() || (!members_.empty() && !before(members_.back().part, part))) continue;
            found.emplace_back(std::move(part), e.path().string());
        }
        if (ec) throw DataError(pattern_, "", "cannot list " + folder_.string() + ": " + ec.message());
        std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return before(a.first, b.first); });
        waiting_.reset();
        for (std::size_t i = 0; i < found.size(); ++i) {
            Member m;
            m.part = found[i].first;
            m.path = found[i].second;
            std::unique_ptr<ParticleSource> source;
            try {
                if (!statFile(m.path, m.size, m.mtimeNs)) throw DataError(m.path, "", "not a regular file");
                source = openFile_(m.path);
                if (source->frameCount() == 0) throw DataError(m.path, "", "holds no timestep");
            } catch (const DataError& e) {
                if (i + 1 == found.size()) {
                    waiting_ = e;  // the newest: perhaps still being written
                    return;
                }
                throw;
            }
            if (members_.empty()) {
                format_ = source->format();
                attributes_ = source->attributeNames();
            } else if (source->format() != format_) {
                throw DataError(m.path, "", "is " + source->format() + ", the series' first file " + format_);
            }
            m.frames = source->frameCount();
            m.firstFrame = frameCount();
            std::uint64_t number = 0;
            const bool numbered = !m.part.empty() && m.part.size() <= 19 && std::all_of(m.part.begin(), m.part.end(), [](char c) { return c >= '0' && c <= '9'; });
            if (numbered) number = std::stoull(m.part);
            for (std::size_t f = 0; f < m.frames; ++f) {
                FrameLabel label = source->frameLabel(f);
                if (!label.step && numbered && m.frames == 1) label.step = number;
                m.labels.push_back(label);
            }
            members_.push_back(std::move(m));
        }
    }

    std::string pattern_;
    OpenFile openFile_;
    fs::path folder_;
    std::string prefix_, suffix_, format_;
    std::vector<std::string> attributes_;
    std::vector<Member> members_;
    std::optional<DataError> waiting_;  // why the newest file is not read yet
};

} // namespace

bool isPattern(std::string_view location) {
    const std::size_t slash = location.find_last_of('/');
    const std::string_view file = slash == std::string_view::npos ? location : location.substr(slash + 1);
    const std::size_t star = file.find('*');
    return star != std::string_view::npos && file.find('*', star + 1) == std::string_view::npos &&
           (slash == std::string_view::npos || location.substr(0, slash).find('*') == std::string_view::npos);
}

std::unique_ptr<ParticleSource> open(const std::string& pattern, OpenFile openFile) {
    return std::make_unique<SeriesSource>(pattern, std::move(openFile));
}

} // namespace glyphcast::data::series
