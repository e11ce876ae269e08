#pragma once

// The CPU renderer's one way to spread work over cores: items taken as they come.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace glyphcast::cpu {

// Calls body(i, thread) for every i in [0, n) on up to `threads` threads (the calling one among
// them), each taking the next item when it is done with one; `thread` in [0, threads) names
// the thread, for state of its own. Returns the threads it used.
template <class Body>
unsigned parallelFor(std::size_t n, unsigned threads, const Body& body) {
    threads = static_cast<unsigned>(std::clamp<std::size_t>(n, 1, std::max(threads, 1u)));
    std::atomic<std::size_t> next{0};
    auto work = [&](unsigned thread) {
        for (std::size_t i; (i = next.fetch_add(1, std::memory_order_relaxed)) < n;) body(i, thread);
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (std::thread& t : pool) t.join();
    return threads;
}

} // namespace glyphcast::cpu
