#pragma once

// This process's peak resident memory, in bytes: the kernel's high-water mark of the current
// address space (VmHWM in /proc/self/status). Not getrusage's ru_maxrss, which also keeps the
// peak of the process before its exec: a tool started by a large process (a Python benchmark
// holding its data) would report its parent's memory.

#include <sys/resource.h>

#include <cstdio>
#include <cstring>

namespace glyphcast::tools {

inline double peakResidentBytes() {
    if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
        char line[256];
        double kb = -1;
        while (std::fgets(line, sizeof line, f))
            if (std::strncmp(line, "VmHWM:", 6) == 0) kb = std::strtod(line + 6, nullptr);
        std::fclose(f);
        if (kb >= 0) return kb * 1024.0;
    }
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) * 1024.0;
}

} // namespace glyphcast::tools
