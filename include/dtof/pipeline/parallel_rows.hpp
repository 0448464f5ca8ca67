#pragma once
// Rows (or any numbered pieces of work) shared out to threads.
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace dtof::detail {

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
