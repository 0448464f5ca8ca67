#pragma once
// Whole-file reads and durable writes. "Durable" means the bytes are on the
// device (fsync) before the function returns, which the atomic folder writer
// relies on: a folder renamed into place must never hold a half-written file
// after a power cut.
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <random>
#include <string>
#include <string_view>
#include <system_error>

#include "error.hpp"

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>
#define DTOF_IO_POSIX 1
#else
#define DTOF_IO_POSIX 0
#endif

namespace dtof::io {

namespace detail {

inline std::string quoted(const std::filesystem::path& p) {
    return "'" + p.string() + "'";
}

inline std::string errno_text(int e) {
    return std::generic_category().message(e);
}

} // namespace detail

/// Reads a whole file. Throws io_error naming the file when it is missing or unreadable.
inline std::string read_file(const std::filesystem::path& path) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) throw io_error(path.string() + ": file not found");
    if (std::filesystem::is_directory(st))
        throw io_error(path.string() + ": is a folder, expected a file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw io_error(path.string() + ": cannot open for reading");
    std::string bytes;
    in.seekg(0, std::ios::end);
    const auto size = in.tellg();
    if (size < 0) throw io_error(path.string() + ": cannot determine the file size");
    bytes.resize(static_cast<std::size_t>(size));
    in.seekg(0, std::ios::beg);
    if (!bytes.empty() && !in.read(bytes.data(), static_cast<std::streamsize>(bytes.size())))
        throw io_error(path.string() + ": read failed");
    return bytes;
}

namespace detail {

/// What write_file does once the bytes are written.
enum class flush { none, start, wait };

} // namespace detail

/// Writes the concatenation of `chunks` to `path` (created or truncated). With
/// `durable`, the data is flushed to the device before returning.
inline void write_file(const std::filesystem::path& path,
                       std::initializer_list<std::string_view> chunks, bool durable = false);

namespace detail {

#if DTOF_IO_POSIX
/// Writes `count` buffers in order with writev, retrying after short writes
/// and interruptions; `fail(what)` throws.
template <class Fail>
void write_all(int fd, ::iovec* parts, std::size_t count, const Fail& fail) {
    while (count > 0) {
        const ::ssize_t n = ::writev(fd, parts, static_cast<int>(count));
        if (n < 0) {
            if (errno == EINTR) continue;
            fail("write failed");
        }
        auto done = static_cast<std::size_t>(n);
        while (count > 0 && done >= parts->iov_len) {
            done -= parts->iov_len;
            ++parts;
            --count;
        }
        if (count > 0) {
            parts->iov_base = static_cast<char*>(parts->iov_base) + done;
            parts->iov_len -= done;
        }
    }
}
#endif

/// write_file with a choice of flush: `start` asks the system to begin
/// writing the data to the device without waiting for it (sync_file_range on
/// Linux; elsewhere nothing), for a file of a folder that is flushed whole
/// later (sync_tree): the device then takes this file while the caller
/// prepares the next.
inline void write_file_flushed(const std::filesystem::path& path,
                               std::initializer_list<std::string_view> chunks, flush mode) {
    [[maybe_unused]] const bool durable = mode == flush::wait;
#if DTOF_IO_POSIX
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw io_error(path.string() + ": cannot open for writing: " + errno_text(errno));
    auto fail = [&](const char* what) {
        const int e = errno;
        ::close(fd);
        throw io_error(path.string() + ": " + what + ": " + errno_text(e));
    };
    // One system call for all the chunks (a header and its data) where the
    // system takes them at once; a short write continues where it stopped.
    ::iovec parts[8];
    std::size_t count = 0;
    for (std::string_view chunk : chunks) {
        if (chunk.empty()) continue;
        if (count == std::size(parts)) {
            write_all(fd, parts, count, fail);
            count = 0;
        }
        parts[count++] = {const_cast<char*>(chunk.data()), chunk.size()};
    }
    write_all(fd, parts, count, fail);
    if (durable && ::fsync(fd) != 0) fail("fsync failed");
#if defined(__linux__)
    if (mode == flush::start) (void)::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE); // a hint
#endif
    if (::close(fd) != 0) throw io_error(path.string() + ": close failed: " + errno_text(errno));
#else
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw io_error(path.string() + ": cannot open for writing");
    for (std::string_view chunk : chunks)
        out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    out.flush();
    if (!out) throw io_error(path.string() + ": write failed");
#endif
}

} // namespace detail

inline void write_file(const std::filesystem::path& path,
                       std::initializer_list<std::string_view> chunks, bool durable) {
    detail::write_file_flushed(path, chunks, durable ? detail::flush::wait : detail::flush::none);
}

/// Flushes a folder's entries (names created or renamed in it) to the device.
/// Best effort: file systems that cannot sync a folder are not an error.
inline void sync_folder(const std::filesystem::path& folder) {
#if DTOF_IO_POSIX
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    (void)::fsync(fd);
    ::close(fd);
#else
    (void)folder;
#endif
}

namespace detail {

/// A name no other writer (thread or process) picks at the same moment.
inline std::string unique_suffix() {
    static std::atomic<unsigned long> counter{0};
    thread_local std::mt19937_64 rng{
        std::random_device{}() ^
        static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count())};
    char buf[64];
#if DTOF_IO_POSIX
    const long pid = static_cast<long>(::getpid());
#else
    const long pid = 0;
#endif
    std::snprintf(buf, sizeof buf, "%ld-%lu-%08llx", pid, counter.fetch_add(1),
                  static_cast<unsigned long long>(rng() & 0xffffffffULL));
    return buf;
}

} // namespace detail

/// Writes a file so that readers see either the old contents or the new, never
/// a mixture: the bytes go to a sibling temporary file that is renamed over `path`.
inline void write_file_atomically(const std::filesystem::path& path,
                                  std::initializer_list<std::string_view> chunks) {
    const auto tmp =
        path.parent_path() / ("." + path.filename().string() + ".tmp-" + detail::unique_suffix());
    try {
        write_file(tmp, chunks, true);
    } catch (...) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw;
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw io_error(path.string() + ": cannot move the new file into place: " + ec.message());
    }
}

} // namespace dtof::io
