#pragma once
// A fresh folder under the system temp directory, removed afterwards.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <system_error>

namespace dtof::drivers::test {

struct temp_folder {
    std::filesystem::path path;
    temp_folder() {
        static std::atomic<int> n{0};
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        path = std::filesystem::temp_directory_path() /
               ("dtof-drivers-test-" + std::to_string(stamp) + "-" + std::to_string(n++));
        std::filesystem::create_directories(path);
    }
    ~temp_folder() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    temp_folder(const temp_folder&) = delete;
    temp_folder& operator=(const temp_folder&) = delete;
    /// Entries directly inside the folder.
    int entries() const {
        int k = 0;
        for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(path))
            ++k;
        return k;
    }
};

} // namespace dtof::drivers::test
