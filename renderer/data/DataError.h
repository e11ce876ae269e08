#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace glyphcast::data {

// Why a data source could not be opened or read. `where` names the file and the place in it
// ("line 12" or "byte 4096") so the user can look; `reason` says what was wrong.
class DataError : public std::runtime_error {
public:
    DataError(std::string source, std::string where, std::string reason)
        : std::runtime_error(compose(source, where, reason)), source_(std::move(source)),
          where_(std::move(where)), reason_(std::move(reason)) {}

    const std::string& source() const { return source_; }
    const std::string& where() const { return where_; }
    const std::string& reason() const { return reason_; }

    static std::string line(std::uint64_t n) { return "line " + std::to_string(n); }
    static std::string byte(std::uint64_t offset) { return "byte " + std::to_string(offset); }

private:
    static std::string compose(const std::string& s, const std::string& w, const std::string& r) {
        return w.empty() ? s + ": " + r : s + ": " + w + ": " + r;
    }
    std::string source_, where_, reason_;
};

} // namespace glyphcast::data