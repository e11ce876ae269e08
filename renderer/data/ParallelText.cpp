#include "renderer/data/ParallelText.h"

#include "renderer/data/ParticleSource.h"

#include <algorithm>
#include <cstring>
#include <exception>
#include <thread>

namespace glyphcast::data::text {

unsigned parseThreads(unsigned asked, std::uint64_t bytes) {
    unsigned threads = asked ? asked : std::min(16u, std::max(1u, std::thread::hardware_concurrency()));
    const std::uint64_t bySize = bytes / (2u << 20) + 1;
    return static_cast<unsigned>(std::max<std::uint64_t>(1, std::min<std::uint64_t>(threads, bySize)));
}

void runParts(unsigned parts, const std::function<void(unsigned)>& f) {
    if (parts == 0) return;  // nothing to run (a frame of no atoms has no runs)
    std::vector<std::exception_ptr> errors(parts);
    std::vector<std::thread> threads;
    for (unsigned p = 1; p < parts; ++p)
        threads.emplace_back([&, p] {
            try {
                f(p);
            } catch (...) {
                errors[p] = std::current_exception();
            }
        });
    try {
        f(0);
    } catch (...) {
        errors[0] = std::current_exception();
    }
    for (std::thread& t : threads) t.join();
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
}

LineRange shareOfLines(std::string_view text, std::size_t offset, std::size_t end, unsigned index, unsigned count) {
    count = std::max(count, 1u);
    index = std::min(index, count);
    auto cut = [&](unsigned k) -> std::size_t {
        if (k == 0) return offset;
        if (k >= count) return end;
        const std::size_t len = end - offset;
        const std::size_t at = offset + len / count * k + len % count * k / count;  // len * k / count, without overflow
        if (at == offset || text[at - 1] == '\n') return at;
        const void* nl = std::memchr(text.data() + at, '\n', end - at);
        return nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - text.data()) + 1 : end;
    };
    LineRange r;
    r.offset = cut(index);
    r.end = std::max(r.offset, cut(index + 1));
    r.firstLine = 0;
    if (r.end > r.offset) {
        // A line begins at the share's first byte and after every newline but one that ends it.
        r.lines = 1;
        const char* p = text.data() + r.offset;
        const char* stop = text.data() + r.end - 1;
        while (p < stop) {
            const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(stop - p));
            if (!nl) break;
            ++r.lines;
            p = static_cast<const char*>(nl) + 1;
        }
    }
    return r;
}

LineRange linesToRead(std::string_view text, const LineRange& whole, const std::optional<LoadShare>& share) {
    return share ? shareOfLines(text, whole.offset, whole.end, share->index, share->count) : whole;
}

std::vector<LineRange> splitLines(std::string_view text, std::size_t offset, std::size_t end, std::uint64_t firstLine, std::uint64_t lines, unsigned parts) {
    parts = static_cast<unsigned>(std::max<std::uint64_t>(1, std::min<std::uint64_t>(parts, lines)));
    // Cut points: every bytes/parts, moved on past the next newline.
    std::vector<std::size_t> cuts{offset};
    for (unsigned p = 1; p < parts; ++p) {
        std::size_t at = offset + (end - offset) * p / parts;
        at = std::max(at, cuts.back());
        const void* nl = at < end ? std::memchr(text.data() + at, '\n', end - at) : nullptr;
        if (!nl) break;
        const std::size_t next = static_cast<std::size_t>(static_cast<const char*>(nl) - text.data()) + 1;
        if (next >= end) break;
        if (next > cuts.back()) cuts.push_back(next);
    }
    cuts.push_back(end);
    const std::size_t runs = cuts.size() - 1;
    std::vector<std::uint64_t> newlines(runs, 0);
    runParts(static_cast<unsigned>(runs), [&](unsigned r) {
        const char* p = text.data() + cuts[r];
        const char* stop = text.data() + cuts[r + 1];
        std::uint64_t n = 0;
        while (p < stop) {
            const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(stop - p));
            if (!nl) break;
            ++n;
            p = static_cast<const char*>(nl) + 1;
        }
        newlines[r] = n;
    });
    std::vector<LineRange> out;
    std::uint64_t index = 0;
    for (std::size_t r = 0; r < runs && index < lines; ++r) {
        LineRange range;
        range.offset = cuts[r];
        range.end = cuts[r + 1];
        range.firstIndex = index;
        range.firstLine = firstLine ? firstLine + index : 0;
        // The last run takes what is left (its last line may have no newline).
        range.lines = r + 1 == runs ? lines - index : std::min(newlines[r], lines - index);
        index += range.lines;
        if (range.lines) out.push_back(range);
    }
    return out;
}

} // namespace glyphcast::data::text
