#pragma once

// Small, allocation-free helpers for the text loaders: a line cursor that counts lines and
// number parsing through std::from_chars (locale-independent, no exceptions).

#include "renderer/data/DataError.h"

#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace glyphcast::data::text {

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

inline std::string_view trim(std::string_view s) {
    while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
    while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
    return s;
}

// Splits on blanks into `out` (cleared first); returns the count.
inline std::size_t split(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    const char* p = line.data();
    const char* end = p + line.size();
    while (p < end) {
        while (p < end && isSpace(*p)) ++p;
        const char* start = p;
        while (p < end && !isSpace(*p)) ++p;
        if (p > start) out.emplace_back(start, static_cast<std::size_t>(p - start));
    }
    return out.size();
}

template <class T>
inline bool parseNumber(std::string_view token, T& value) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    const char* end = token.data() + token.size();
    auto [ptr, ec] = std::from_chars(token.data(), end, value);
    return ec == std::errc() && ptr == end && !token.empty();
}

// Like parseNumber, but NaN and Inf spelled out ("nan", "inf", "-inf") and numbers beyond
// float range ("1e999" becomes Inf, "1e-999" zero) also parse, so the loader can count and
// skip such particles instead of failing the whole file.
template <class Real>
inline bool parseReal(std::string_view token, Real& value) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    if (token.empty()) return false;
    const char* end = token.data() + token.size();
    auto [ptr, ec] = std::from_chars(token.data(), end, value);
    if (ptr != end) return false;
    if (ec == std::errc()) return true;
    if (ec != std::errc::result_out_of_range) return false;
    // Out of range: strtod (on a bounded copy) gives +-HUGE_VAL or 0 with the right sign.
    if (token.size() > 64) return false;
    char buffer[65];
    std::memcpy(buffer, token.data(), token.size());
    buffer[token.size()] = '\0';
    value = static_cast<Real>(std::strtod(buffer, nullptr));
    return true;
}

// Walks lines of a mapped text; line numbers start at 1.
class LineCursor {
public:
    // firstLine 0: the lines' numbers are not known (one rank's share of a timestep starts where
    // no line was counted): errors name the byte where the line begins instead.
    LineCursor(std::string_view text, std::string source, std::size_t offset = 0, std::uint64_t firstLine = 1)
        : text_(text), pos_(offset), lineStart_(offset), line_(firstLine - 1), numbered_(firstLine > 0), source_(std::move(source)) {}

    bool atEnd() const { return pos_ >= text_.size(); }
    std::size_t offset() const { return pos_; }
    std::uint64_t lineNumber() const { return line_; }  // number of the line last returned
    const std::string& source() const { return source_; }

    // The next line without its terminator (and without a trailing '\r').
    std::string_view next() {
        lineStart_ = pos_;
        const char* begin = text_.data() + pos_;
        const std::size_t remaining = text_.size() - pos_;
        const void* nl = std::memchr(begin, '\n', remaining);
        std::size_t length = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : remaining;
        pos_ += nl ? length + 1 : length;
        ++line_;
        if (length > 0 && begin[length - 1] == '\r') --length;
        return {begin, length};
    }

    // Like next(), but a missing line is an error that names `what` was expected.
    std::string_view expect(std::string_view what) {
        if (atEnd()) fail("file ends where " + std::string(what) + " was expected", line_ + 1);
        return next();
    }

    // Skips `count` lines; false when the text ends first.
    bool skip(std::uint64_t count) {
        for (std::uint64_t i = 0; i < count; ++i) {
            if (atEnd()) return false;
            lineStart_ = pos_;
            const void* nl = std::memchr(text_.data() + pos_, '\n', text_.size() - pos_);
            pos_ = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - text_.data()) + 1 : text_.size();
            ++line_;
        }
        return true;
    }

    [[noreturn]] void fail(const std::string& reason) const { fail(reason, line_); }
    [[noreturn]] void fail(const std::string& reason, std::uint64_t line) const {
        throw DataError(source_, numbered_ ? DataError::line(line) : DataError::byte(line > line_ ? pos_ : lineStart_), reason);
    }

private:
    std::string_view text_;
    std::size_t pos_, lineStart_;
    std::uint64_t line_;
    bool numbered_;
    std::string source_;
};

// LineCursor's calls over a text that arrives in pieces (a compressed file decompressed as it
// is read), for one pass front to back: it holds only the piece in hand, so an index of a text
// larger than memory takes a buffer of about 1 MiB. A view next() returns lasts until the next
// call. `fill` writes up to `capacity` bytes and returns how many, 0 at the end of the text; it
// throws DataError on corrupt input. `complete` says, once fill has returned 0, whether the
// text ended where its writer ended it: when it did not (a compressed file cut short, or still
// being written), an unterminated last line is no line (its number may be cut in half), as the
// plain-text loaders index only whole lines.
class StreamCursor {
public:
    using Fill = std::function<std::size_t(char* out, std::size_t capacity)>;
    using Complete = std::function<bool()>;
    static constexpr std::size_t kMaxLine = 1u << 20;

    // The text's first byte is byte `offset` of the whole, on line `firstLine`.
    StreamCursor(Fill fill, std::string source, Complete complete = [] { return true; }, std::uint64_t offset = 0, std::uint64_t firstLine = 1)
        : fill_(std::move(fill)), complete_(std::move(complete)), base_(offset), line_(firstLine - 1), source_(std::move(source)) {
        buffer_.resize(kMaxLine);
    }

    // No line left: none with a newline, nor (at the end of a complete text) one without.
    bool atEnd() {
        lineInHand();
        return pos_ == length_;
    }
    std::uint64_t offset() const { return base_ + pos_; }
    std::uint64_t lineNumber() const { return line_; }
    const std::string& source() const { return source_; }

    std::string_view next() {
        if (const char* nl = lineInHand()) return take(static_cast<std::size_t>(nl - (buffer_.data() + pos_)), 1);
        return take(length_ - pos_, 0);  // the last line of a complete text, without a newline (or none)
    }

    std::string_view expect(std::string_view what) {
        if (atEnd()) fail("file ends where " + std::string(what) + " was expected", line_ + 1);
        return next();
    }

    bool skip(std::uint64_t count) {
        for (std::uint64_t i = 0; i < count; ++i) {
            if (atEnd()) return false;
            next();
        }
        return true;
    }

    [[noreturn]] void fail(const std::string& reason) const { fail(reason, line_); }
    [[noreturn]] void fail(const std::string& reason, std::uint64_t line) const { throw DataError(source_, DataError::line(line), reason); }

private:
    // The newline ending the line at pos_, reading more until there is one or the text ends;
    // null at the end (an unterminated rest of an incomplete text is then dropped).
    const char* lineInHand() {
        std::size_t scanned = 0;  // bytes after pos_ known to hold no newline
        for (;;) {
            if (const void* nl = std::memchr(buffer_.data() + pos_ + scanned, '\n', length_ - pos_ - scanned)) return static_cast<const char*>(nl);
            scanned = length_ - pos_;
            if (!more()) {
                if (!complete_()) length_ = pos_;
                return nullptr;
            }
        }
    }
    std::string_view take(std::size_t length, std::size_t terminator) {
        const char* begin = buffer_.data() + pos_;
        pos_ += length + terminator;
        ++line_;
        if (length > 0 && begin[length - 1] == '\r') --length;
        return {begin, length};
    }
    // Moves the unread bytes to the front and reads more behind them; false at the end.
    bool more() {
        if (ended_) return false;
        if (pos_ > 0) {
            std::memmove(buffer_.data(), buffer_.data() + pos_, length_ - pos_);
            base_ += pos_;
            length_ -= pos_;
            pos_ = 0;
        }
        if (length_ == buffer_.size()) fail("a line longer than " + std::to_string(kMaxLine >> 20) + " MiB", line_ + 1);
        const std::size_t got = fill_(buffer_.data() + length_, buffer_.size() - length_);
        length_ += got;
        ended_ = got == 0;
        return got > 0;
    }

    Fill fill_;
    Complete complete_;
    std::uint64_t base_ = 0, line_ = 0;
    std::string buffer_;
    std::size_t pos_ = 0, length_ = 0;
    bool ended_ = false;
    std::string source_;
};

// Reports progress every ~1% of a large input.
class ProgressTicker {
public:
    template <class Fn>
    ProgressTicker(const Fn& fn, std::uint64_t total, std::uint64_t threshold) : total_(total) {
        if (fn && total >= threshold) fn_ = fn;
        step_ = total / 100 + 1;
    }
    void update(std::uint64_t done) {
        if (fn_ && done >= next_) {
            fn_(done, total_);
            next_ = done + step_;
        }
    }
    void finish() {
        if (fn_) fn_(total_, total_);
    }

private:
    std::function<void(std::uint64_t, std::uint64_t)> fn_;
    std::uint64_t total_ = 0, step_ = 1, next_ = 0;
};

} // namespace glyphcast::data::text