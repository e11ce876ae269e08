#pragma once

// Transparent huge pages for the whole process's large allocations, the driver's included.
//
// On these VMs (and on Debian's default THP setting, enabled=always but defrag=madvise) only
// memory that asks for huge pages gets them when it is first touched, and a 4 KiB page fault
// costs about 13 us. LargeAllocator asks for the set's own arrays; but llvmpipe zeroes every
// buffer it makes, and its 600 MB of GPU copy for 10^8 particles took 1.7 s to make, where with
// huge pages it takes 0.26 s (docs/BENCHMARKS.md). glibc 2.35 and later have malloc ask for them
// everywhere with the tunable glibc.malloc.hugetlb=1, which is read only when a process starts:
// so the program starts itself again, once, with it set. GLYPHCAST_NO_THP=1 leaves it out.

#include <cstdlib>
#include <cstring>
#include <string>

#include <unistd.h>

namespace glyphcast::tools {

inline void useHugePagesForMalloc(char** argv) {
    if (std::getenv("GLYPHCAST_NO_THP")) return;
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;  // set (by us, or by the user)
    const std::string value = tunables && *tunables ? std::string(tunables) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
    if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
    ::execv("/proc/self/exe", argv);  // only returns on failure: go on with small pages
}

} // namespace glyphcast::tools