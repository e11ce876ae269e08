#pragma once

// Named views kept by the server, per data set (docs/PROTOCOL.md, "Bookmarks"): what the page
// saves to come back to, and the keyframes of a movie. Bounded in number and size; written
// whole to one JSON file (through a temporary, renamed) on every change, read back at start.
// Thread-safe.

#include "protocol/Errors.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::service {

struct Bookmark {
    std::string name;
    // JSON text: an object, or a string (the page keeps its link fragment here: a string keeps
    // its numbers exactly, where Boost.JSON 1.81 parses a number only to about 15 digits).
    std::string view;
    std::int64_t savedUnixMs = 0;
};

class BookmarkStore {
public:
    static constexpr std::size_t kMaxPerDataset = 64;
    static constexpr std::size_t kMaxNameBytes = 64;
    static constexpr std::size_t kMaxViewBytes = 16384;

    // `file` empty: kept in memory only. An unreadable file is set aside (renamed .bad) and the
    // store starts empty; `log` says so.
    explicit BookmarkStore(std::filesystem::path file = {}, std::function<void(const std::string&)> log = {});

    std::vector<Bookmark> list(const std::string& dataset) const;  // oldest first
    // Adds or replaces (the same name) a bookmark; refused with its reason past the limits or
    // for a view that is not a JSON object or string. Persisted before it returns.
    std::optional<protocol::Error> put(const std::string& dataset, const std::string& name, const std::string& viewJson);
    bool remove(const std::string& dataset, const std::string& name);

private:
    void save() const;  // under mutex_

    std::filesystem::path file_;
    std::function<void(const std::string&)> log_;
    mutable std::mutex mutex_;
    std::map<std::string, std::vector<Bookmark>> byDataset_;
};

} // namespace glyphcast::service
