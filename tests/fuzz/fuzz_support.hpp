#pragma once
// Shared by the fuzz targets: a scratch folder per process and a file writer
// that does not sync (the targets write an input per execution).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

namespace dtof_fuzz {

/// A folder of this process (in /dev/shm, else the temporary directory),
/// made on first use and removed at exit.
inline const std::filesystem::path& scratch() {
    struct folder {
        std::filesystem::path path;
        folder() {
            // In memory where the system has it: a file is written per execution.
            std::error_code ec;
            const std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec)
                                                   ? std::filesystem::path("/dev/shm")
                                                   : std::filesystem::temp_directory_path();
            std::string tmpl = (base / "dtof-fuzz-XXXXXX").string();
            if (!mkdtemp(tmpl.data())) std::abort();
            path = tmpl;
        }
        ~folder() {
            std::error_code ec;
            std::filesystem::remove_all(path, ec);
        }
    };
    static const folder dir;
    return dir.path;
}

inline void put(const std::filesystem::path& p, std::string_view bytes) {
    std::FILE* f = std::fopen(p.c_str(), "wb");
    if (!f) std::abort();
    if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size())
        std::abort();
    std::fclose(f);
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

/// Reads the input a byte at a time; past the end every read is 0.
class byte_reader {
  public:
    byte_reader(const std::uint8_t* data, std::size_t size) : d_(data, size) {}
    std::uint8_t u8() { return i_ < d_.size() ? d_[i_++] : 0; }
    std::span<const std::uint8_t> take(std::size_t n) {
        n = std::min(n, d_.size() - i_);
        const auto s = d_.subspan(i_, n);
        i_ += n;
        return s;
    }
    bool done() const { return i_ >= d_.size(); }

  private:
    std::span<const std::uint8_t> d_;
    std::size_t i_ = 0;
};

} // namespace dtof_fuzz
