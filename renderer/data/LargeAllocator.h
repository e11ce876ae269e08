#pragma once

// An allocator for the big per-particle arrays. Allocations of 4 MiB and more are aligned to
// 2 MiB and madvise(MADV_HUGEPAGE)d: with Debian's THP setting (enabled=always,
// defrag=madvise) only madvised memory gets huge pages at fault time, and on our VMs a 4 KiB
// page fault costs ~13 us. Filling a fresh 36 MB array took 120 ms with small pages, 4 ms with
// huge ones (docs/BENCHMARKS.md). Smaller allocations use plain malloc.

#include <cstddef>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include <sys/mman.h>

namespace glyphcast::data {

template <class T>
struct LargeAllocator {
    using value_type = T;
    static constexpr std::size_t kHugePage = std::size_t{2} << 20;
    static constexpr std::size_t kThreshold = std::size_t{4} << 20;

    LargeAllocator() noexcept = default;
    template <class U>
    LargeAllocator(const LargeAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) {
        if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_alloc();
        const std::size_t bytes = n * sizeof(T);
        void* p = nullptr;
        if (bytes >= kThreshold) {
            const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
            p = std::aligned_alloc(kHugePage, rounded);
            if (p) ::madvise(p, rounded, MADV_HUGEPAGE);
        } else {
            p = std::malloc(bytes == 0 ? 1 : bytes);
        }
        if (!p) throw std::bad_alloc();
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t) noexcept { std::free(p); }

    // resize(n) and ParticleArray<T>(n) leave new elements of trivial types uninitialised, not
    // zero: a fresh array's pages are touched only where it is written (CellGrid::build writes
    // 16-bit offsets cell by cell while it returns the float positions' pages).
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        if constexpr (sizeof...(Args) == 0 && std::is_trivially_default_constructible_v<U>) ::new (static_cast<void*>(p)) U;
        else ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }

    template <class U>
    bool operator==(const LargeAllocator<U>&) const noexcept { return true; }
};

// A per-particle array.
template <class T>
using ParticleArray = std::vector<T, LargeAllocator<T>>;

} // namespace glyphcast::data