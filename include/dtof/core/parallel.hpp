#pragma once
// Work shared out to threads by rows (or bands of rows, or any numbered
// items). Each item is done by one thread from start to end, so a result that
// depends only on its item is the same for any thread count.
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace dtof::detail {

/// The threads to use for a request: the request, or one per core for 0 (at least 1).
inline int thread_count(int requested) {
    if (requested > 0) return requested;
    return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

/// Calls body(y) for every row, rows handed out one at a time to `threads`
/// threads (the caller's included); `progress` (may be empty) is called on
/// the calling thread. The first exception thrown by a body is rethrown.
template <class Body>
void parallel_rows(int rows, int threads, const std::function<void(double)>& progress,
                   Body&& body) {
    std::atomic<int> next{0}, done{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&](bool caller) {
        try {
            for (int y = next++; y < rows; y = next++) {
                body(y);
                const int d = ++done;
                if (caller && progress) progress(static_cast<double>(d) / rows);
            }
        } catch (...) {
            std::lock_guard lock(failure_mutex);
            if (!failure) failure = std::current_exception();
            next = rows;
        }
    };
    {
        std::vector<std::jthread> pool;
        for (int t = 1; t < std::min(threads, rows); ++t)
            pool.emplace_back([&] { work(false); });
        work(true);
    }
    if (failure) std::rethrow_exception(failure);
}

} // namespace dtof::detail
