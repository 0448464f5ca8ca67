#pragma once
// A small pool of std::jthread workers for row-parallel pixel kernels. A frame
// is cut into one contiguous band of rows per thread (the caller's thread
// takes the first); rows are independent, so the output bits do not depend on
// the number of threads. Off by default: pass a pool in pixel_options::pool.
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <stop_token>
#include <thread>
#include <utility>
#include <vector>

#include "../core/error.hpp"

namespace dtof::kernels {

class row_pool {
  public:
    /// `threads` bands per run, including the calling thread (>= 1).
    explicit row_pool(unsigned threads = std::thread::hardware_concurrency()) {
        if (threads == 0) threads = 1;
        for (unsigned i = 1; i < threads; ++i)
            workers_.emplace_back([this, i](std::stop_token stop) { work(stop, i); });
    }
    row_pool(const row_pool&) = delete;
    row_pool& operator=(const row_pool&) = delete;
    ~row_pool() {
        for (auto& w : workers_)
            w.request_stop();
        {
            std::lock_guard lock(mutex_);
            ++generation_;
        }
        wake_.notify_all();
    }

    unsigned size() const { return static_cast<unsigned>(workers_.size()) + 1; }

    /// Calls body(y0, y1) on disjoint bands covering [0, rows) and returns when all are done.
    /// body must not throw (kernels check everything before they start).
    void run(int rows, const std::function<void(int, int)>& body) {
        if (rows <= 0) return;
        const unsigned bands =
            size() < static_cast<unsigned>(rows) ? size() : static_cast<unsigned>(rows);
        if (bands <= 1) {
            body(0, rows);
            return;
        }
        std::unique_lock call(run_mutex_); // one frame at a time
        {
            std::lock_guard lock(mutex_);
            body_ = &body;
            rows_ = rows;
            bands_ = bands;
            pending_ = bands - 1;
            ++generation_;
        }
        wake_.notify_all();
        const auto [y0, y1] = band(0, rows, bands);
        body(y0, y1);
        std::unique_lock lock(mutex_);
        done_.wait(lock, [this] { return pending_ == 0; });
        body_ = nullptr;
    }

  private:
    static std::pair<int, int> band(unsigned i, int rows, unsigned bands) {
        const long long r = rows;
        return {static_cast<int>(r * i / bands), static_cast<int>(r * (i + 1) / bands)};
    }

    void work(std::stop_token stop, unsigned index) {
        unsigned long long seen = 0;
        for (;;) {
            const std::function<void(int, int)>* body = nullptr;
            int rows = 0;
            unsigned bands = 0;
            {
                std::unique_lock lock(mutex_);
                wake_.wait(lock, [&] { return stop.stop_requested() || generation_ != seen; });
                if (stop.stop_requested()) return;
                seen = generation_;
                body = body_;
                rows = rows_;
                bands = bands_;
            }
            if (body == nullptr || index >= bands) continue;
            const auto [y0, y1] = band(index, rows, bands);
            (*body)(y0, y1);
            {
                std::lock_guard lock(mutex_);
                --pending_;
            }
            done_.notify_one();
        }
    }

    std::mutex run_mutex_;
    std::mutex mutex_;
    std::condition_variable wake_, done_;
    const std::function<void(int, int)>* body_ = nullptr;
    int rows_ = 0;
    unsigned bands_ = 0;
    unsigned pending_ = 0;
    unsigned long long generation_ = 0;
    std::vector<std::jthread> workers_;
};

} // namespace dtof::kernels
