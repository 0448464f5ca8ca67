#pragma once
// Writes a folder completely or not at all. The contents are written into a
// sibling staging folder (same parent, so the final rename does not cross file
// systems), every file and folder in it is flushed to the device (sync_tree),
// and only then is the staging folder renamed to the target. An existing target is replaced only
// after the new folder is complete: on Linux the two are swapped in one atomic step (renameat2
// RENAME_EXCHANGE); elsewhere the old folder is renamed aside, the new one renamed in, and the old
// one removed. On any failure the staging folder is removed and the existing target is left
// untouched.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "error.hpp"
#include "file.hpp"

#if defined(__linux__)
#include <fcntl.h>
#endif

namespace dtof::io {

/// Whether, and what kind of, existing folder may be replaced.
struct replace_policy {
    bool allow = false;          ///< replace an existing target at all
    std::string marker_file;     ///< a non-empty target must contain this file to be replaced
    std::string kind = "output"; ///< what the folder is, for messages ("capture", "result")
};

namespace detail {

inline std::filesystem::path normalised_target(const std::filesystem::path& target) {
    // The name as given (a trailing separator aside) must be a real name: "x/.."
    // would otherwise normalise to the parent of x and replace it.
    const std::filesystem::path given = target.has_filename() ? target : target.parent_path();
    const std::string given_name = given.filename().string();
    std::filesystem::path t = target.lexically_normal();
    if (!t.has_filename()) t = t.parent_path();
    const std::string name = t.filename().string();
    if (t.empty() || given_name.empty() || given_name == "." || given_name == ".." || name == "." ||
        name == "..")
        throw io_error(target.string() + ": not a usable folder name to write into");
    return t;
}

/// Swaps two paths atomically where the system can; false if it cannot here.
inline bool exchange_paths(const std::filesystem::path& a, const std::filesystem::path& b) {
#if defined(__linux__) && defined(RENAME_EXCHANGE)
    if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return true;
    if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) return false;
    throw io_error(b.string() + ": cannot swap in the new folder: " + errno_text(errno));
#else
    (void)a;
    (void)b;
    return false;
#endif
}

/// Calls `work(i)` for every i in [0, n) on up to `threads` threads, the
/// caller's among them; `work` must not throw. If a thread cannot be
/// started, the threads that run share all the work.
template <class Work>
void run_concurrently(std::size_t n, std::size_t threads, const Work& work) {
    std::atomic<std::size_t> next{0};
    auto loop = [&] {
        for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1))
            work(i);
    };
    std::vector<std::thread> helpers;
    try {
        for (std::size_t t = 1; t < std::min(threads, n); ++t)
            helpers.emplace_back(loop);
    } catch (...) {
        // no more threads: the ones started and this one share the work
    }
    loop();
    for (auto& t : helpers)
        t.join();
}

/// The regular files and the folders under `root` (not following links),
/// folders in pre-order.
inline void list_tree(const std::filesystem::path& root, std::vector<std::filesystem::path>& files,
                      std::vector<std::filesystem::path>& folders, std::error_code& ec) {
    namespace fs = std::filesystem;
    for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
        const auto st = it->symlink_status(ec);
        if (ec) break;
        if (fs::is_regular_file(st))
            files.push_back(it->path());
        else if (fs::is_directory(st))
            folders.push_back(it->path());
    }
}

/// At most this many fsyncs or unlinks wait on the device at once.
inline constexpr std::size_t max_concurrent_io = 8;

/// Flushes everything under `root` to the device: the data of every regular
/// file, then every folder's entries (the deepest first, `root` last).
///
/// Flushing only the folders would not do: a folder's fsync makes its names
/// durable, not the files' data, so after a power cut a renamed-in folder
/// could hold empty or partly written files (delayed allocation on ext4 and
/// XFS writes the data long after the rename is in the journal), replacing a
/// good folder. So every file is fsynced, but not one after the other: each
/// fsync waits for a journal commit or a device cache flush of its own (some
/// 4 ms each on a virtual disk), while concurrent fsyncs share them (the
/// journal commits once for all waiting, the block layer merges the
/// flushes). For a result folder, ten files, that is about one commit and
/// one flush instead of ten. Each file's error is still its own. The files
/// are reopened for this: fsync flushes a file, not a descriptor, and a
/// write error since the writer closed its descriptor is still reported.
/// (syncfs would flush as well in one call, but flushes every other dirty
/// file of the file system too, such as a capture being recorded.)
inline void sync_tree(const std::filesystem::path& root) {
#if DTOF_IO_POSIX
    namespace fs = std::filesystem;
    std::vector<fs::path> files, folders;
    std::error_code ec;
    list_tree(root, files, folders, ec);
    if (ec) throw io_error(root.string() + ": cannot list the folder to flush it: " + ec.message());
    std::vector<std::string> errors(files.size());
    run_concurrently(files.size(), max_concurrent_io, [&](std::size_t i) {
        const int fd = ::open(files[i].c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) {
            errors[i] = files[i].string() + ": cannot open to flush it: " + errno_text(errno);
            return;
        }
        if (::fsync(fd) != 0)
            errors[i] = files[i].string() + ": fsync failed: " + errno_text(errno);
        ::close(fd);
    });
    for (const auto& e : errors)
        if (!e.empty()) throw io_error(e);
    for (auto it = folders.rbegin(); it != folders.rend();
         ++it) // pre-order reversed: children first
        sync_folder(*it);
    sync_folder(root);
#else
    (void)root;
#endif
}

/// Removes a folder and everything in it, ignoring errors. The files are
/// unlinked concurrently: on some file systems each unlink of a freshly
/// written file waits on the device (some 4 ms each on a virtual disk).
inline void remove_quietly(const std::filesystem::path& p) {
    std::error_code ec;
    std::vector<std::filesystem::path> files, folders;
    if (std::filesystem::is_directory(std::filesystem::symlink_status(p, ec))) {
        list_tree(p, files, folders, ec);
        run_concurrently(files.size(), max_concurrent_io, [&](std::size_t i) {
            std::error_code ignored;
            std::filesystem::remove(files[i], ignored);
        });
    }
    std::filesystem::remove_all(p, ec);
}

/// Whether `t` exists and `policy` allows replacing it; throws io_error when
/// it exists and may not be replaced.
inline bool replaceable(const std::filesystem::path& t, const replace_policy& policy) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto st = fs::symlink_status(t, ec);
    if (ec || !fs::exists(st)) return false;
    if (!fs::is_directory(fs::status(t, ec)))
        throw io_error(t.string() + ": exists and is not a folder; not replacing it");
    if (!policy.allow)
        throw io_error(t.string() + ": already exists (allow overwriting to replace it)");
    const bool empty = fs::is_empty(t, ec);
    if (!empty && !policy.marker_file.empty() && !fs::exists(t / policy.marker_file, ec))
        throw io_error(t.string() + ": refusing to replace it: not a " + policy.kind +
                       " folder (it has no " + policy.marker_file + ")");
    return true;
}

} // namespace detail

/// What the staging folder's files hold once `fill` returns, and so what
/// write_folder_atomically must still flush before the rename.
enum class staged_files {
    /// Written without waiting for the device: the data of every file and
    /// then every folder's entries are flushed (sync_tree).
    unflushed,
    /// Every file was flushed to the device (fsync) before `fill` returned,
    /// and `fill` created no folders: only the staging folder's entries (the
    /// files' names) are flushed. A writer that syncs each file as soon as it
    /// is written, in parallel with making the next, saves the pass over
    /// the whole folder at the end.
    flushed
};

/// Throws io_error, as write_folder_atomically would, when `target` exists
/// and `policy` does not allow replacing it: lets a caller refuse an output
/// before the work that produces it.
inline void check_writable_folder(const std::filesystem::path& target,
                                  const replace_policy& policy = {}) {
    (void)detail::replaceable(detail::normalised_target(target), policy);
}

/// Calls `fill(staging)` to write the folder's files into an empty staging
/// folder, flushes them all to the device (sync_tree: `fill` need not write
/// durably, and is faster if it does not; with staged_files::flushed, `fill`
/// has flushed every file itself and only the staging folder is flushed),
/// then moves it to `target` as described above and flushes the parent
/// folder (the rename). Throws io_error, and leaves `target` as it
/// was, when the target exists and `policy` does not allow replacing it, or
/// when anything fails.
inline void write_folder_atomically(const std::filesystem::path& target,
                                    const std::function<void(const std::filesystem::path&)>& fill,
                                    const replace_policy& policy = {},
                                    staged_files staged = staged_files::unflushed) {
    namespace fs = std::filesystem;
    const fs::path t = detail::normalised_target(target);
    fs::path parent = t.parent_path();
    if (parent.empty()) parent = ".";
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw io_error(parent.string() + ": cannot create the parent folder: " + ec.message());

    auto check_replaceable = [&] { return detail::replaceable(t, policy); };
    check_replaceable();

    const std::string base = "." + t.filename().string();
    fs::path staging;
    for (int attempt = 0;; ++attempt) {
        staging = parent / (base + ".tmp-" + detail::unique_suffix());
        if (fs::create_directory(staging, ec)) break;
        if (attempt > 20)
            throw io_error(parent.string() + ": cannot create a staging folder: " + ec.message());
    }
    try {
        fill(staging);
        if (staged == staged_files::flushed)
            sync_folder(staging);
        else
            detail::sync_tree(staging);
        if (check_replaceable()) {
            if (detail::exchange_paths(staging, t)) {
                sync_folder(parent);
                detail::remove_quietly(staging); // now holds the old folder
                return;
            }
            const fs::path aside = parent / (base + ".old-" + detail::unique_suffix());
            fs::rename(t, aside, ec);
            if (ec)
                throw io_error(t.string() + ": cannot move the old folder aside: " + ec.message());
            fs::rename(staging, t, ec);
            if (ec) {
                std::error_code back;
                fs::rename(aside, t, back);
                throw io_error(t.string() +
                               ": cannot move the new folder into place: " + ec.message());
            }
            sync_folder(parent);
            detail::remove_quietly(aside);
            return;
        }
        fs::rename(staging, t, ec);
        if (ec)
            throw io_error(t.string() + ": cannot move the new folder into place: " + ec.message());
        sync_folder(parent);
    } catch (...) {
        detail::remove_quietly(staging);
        throw;
    }
}

} // namespace dtof::io
