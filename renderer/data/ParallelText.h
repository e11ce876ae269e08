#pragma once

// Text loaders parse on every core: a block of lines (a LAMMPS timestep's atoms) is cut into
// runs of whole lines of about equal bytes, each parsed on its own thread into its own slice of
// the output arrays.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::data {
struct LoadShare;
}

namespace glyphcast::data::text {

// Lines [firstIndex, firstIndex + lines) of a block, bytes [offset, end), the first numbered
// firstLine in the file.
struct LineRange {
    std::size_t offset = 0, end = 0;
    std::uint64_t firstIndex = 0, firstLine = 1, lines = 0;
};

// The `lines` lines at bytes [offset, end) of `text` (the last may lack its newline), the first
// numbered `firstLine` (0: not numbered, nor are the runs), cut into at most `parts` runs on line boundaries; newlines are counted
// on `parts` threads. Runs cover every line, in order.
std::vector<LineRange> splitLines(std::string_view text, std::size_t offset, std::size_t end, std::uint64_t firstLine, std::uint64_t lines, unsigned parts);

// Share `index` of `count` of the lines at bytes [offset, end) of `text` (one rank's part of a
// timestep, LoadOptions::share): from the first line that begins at or after
// offset + (end - offset) * index / count to where the next share begins, its lines counted.
// Only the bytes of the share and of the lines its cuts fall in are read. firstIndex and
// firstLine are 0: where the share begins among the timestep's lines is not known here.
LineRange shareOfLines(std::string_view text, std::size_t offset, std::size_t end, unsigned index, unsigned count);

// The lines of `whole` (offset, end, firstLine, lines) a load reads: all of them, or where a
// share is asked for (an MPI rank's, data::LoadOptions::share) that share (shareOfLines).
LineRange linesToRead(std::string_view text, const LineRange& whole, const std::optional<LoadShare>& share);

// How many threads parse `bytes` of text: `asked` (0: the machine's hardware threads, at most
// 16), fewer for small inputs (one per 2 MB) so a small file starts no threads.
unsigned parseThreads(unsigned asked, std::uint64_t bytes);

// Runs f(0) .. f(parts - 1) (none for 0), part 0 on the calling thread and each other on its
// own; when parts throw, the lowest part's exception is rethrown once all have ended.
void runParts(unsigned parts, const std::function<void(unsigned)>& f);

// Names numbered in order of first appearance, at most 256 (a type id is a byte): the element or
// species names one run of lines meets (its run-local type ids), and the runs' names merged.
class NameIndex {
public:
    // The name's number, a new one for a name not seen before; false when 256 are taken.
    bool number(std::string_view name, std::uint8_t& id) {
        if (auto it = index_.find(name); it != index_.end()) {
            id = it->second;
            return true;
        }
        if (names_.size() == 256) return false;
        id = static_cast<std::uint8_t>(names_.size());
        index_.emplace(std::string(name), id);
        names_.emplace_back(name);
        return true;
    }
    const std::vector<std::string>& names() const { return names_; }

private:
    std::map<std::string, std::uint8_t, std::less<>> index_;
    std::vector<std::string> names_;
};

} // namespace glyphcast::data::text
