#pragma once
// NumPy .npy files: format 1.0 written byte-for-byte as numpy.save writes it
// (header padded with spaces and a newline to a multiple of 64 bytes), and
// versions 1.0, 2.0 and 3.0 read. Element types: little-endian float32 (<f4),
// float64 (<f8), uint16 (<u2) and uint8 (|u1), C order.
//
// Reading is strict, so that a capture written by another tool fails loudly
// instead of being misread: a wrong magic, an unknown version, a header that
// is not numpy's dict literal, big-endian data, Fortran order (for arrays
// where it changes the byte layout), an unsupported dtype, a dtype or shape
// other than the caller asked for, a file shorter than its shape says, and
// bytes after the data (numpy never writes them; they mean the header's shape
// is wrong) are all errors naming the file.
#include <algorithm>
#include <bit>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "error.hpp"
#include "file.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace dtof::io {

enum class npy_dtype { f4, f8, u2, u1 };

/// The descr string numpy writes for a dtype.
constexpr std::string_view npy_descr(npy_dtype t) {
    switch (t) {
    case npy_dtype::f4:
        return "<f4";
    case npy_dtype::f8:
        return "<f8";
    case npy_dtype::u2:
        return "<u2";
    case npy_dtype::u1:
        return "|u1";
    }
    return "?";
}

constexpr std::string_view npy_type_name(npy_dtype t) {
    switch (t) {
    case npy_dtype::f4:
        return "float32";
    case npy_dtype::f8:
        return "float64";
    case npy_dtype::u2:
        return "uint16";
    case npy_dtype::u1:
        return "uint8";
    }
    return "?";
}

constexpr std::size_t npy_item_size(npy_dtype t) {
    switch (t) {
    case npy_dtype::f4:
        return 4;
    case npy_dtype::f8:
        return 8;
    case npy_dtype::u2:
        return 2;
    case npy_dtype::u1:
        return 1;
    }
    return 0;
}

template <class T>
struct npy_traits {};
template <>
struct npy_traits<float> {
    static constexpr npy_dtype dtype = npy_dtype::f4;
};
template <>
struct npy_traits<double> {
    static constexpr npy_dtype dtype = npy_dtype::f8;
};
template <>
struct npy_traits<std::uint16_t> {
    static constexpr npy_dtype dtype = npy_dtype::u2;
};
template <>
struct npy_traits<std::uint8_t> {
    static constexpr npy_dtype dtype = npy_dtype::u1;
};

/// An element type with a .npy dtype: float, double, std::uint16_t, std::uint8_t.
template <class T>
concept npy_element = requires {
    { npy_traits<T>::dtype } -> std::convertible_to<npy_dtype>;
};

/// Wildcard extent in an expected shape: any length is accepted on that axis.
inline constexpr std::size_t npy_any = std::numeric_limits<std::size_t>::max();

/// A shape as Python writes a tuple: "()", "(3,)", "(2, 3)"; npy_any prints as "*".
inline std::string format_shape(std::span<const std::size_t> shape) {
    std::string s = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) {
        if (i) s += ", ";
        s += shape[i] == npy_any ? std::string("*") : std::to_string(shape[i]);
    }
    if (shape.size() == 1) s += ",";
    return s + ")";
}

/// As format_shape, every extent as its number (a file's shape has no wildcard).
inline std::string format_extents(std::span<const std::size_t> shape) {
    std::string s = "(";
    for (std::size_t i = 0; i < shape.size(); ++i)
        s += (i ? ", " : "") + std::to_string(shape[i]);
    return s + (shape.size() == 1 ? ",)" : ")");
}

struct npy_header {
    int major_version = 1;
    int minor_version = 0;
    npy_dtype dtype = npy_dtype::f4;
    bool fortran_order = false;
    std::vector<std::size_t> shape;
    std::size_t data_offset = 0; ///< bytes before the first element

    std::size_t element_count() const {
        std::size_t n = 1;
        for (auto e : shape)
            n *= e;
        return n;
    }
    std::size_t data_bytes() const { return element_count() * npy_item_size(dtype); }
};

/// A typed array as read from a .npy file, C order.
template <class T>
struct npy_array {
    std::vector<std::size_t> shape;
    std::vector<T> data;
};

namespace detail {

inline constexpr char npy_magic[] = "\x93NUMPY";
inline constexpr std::size_t npy_magic_len = 6;
/// numpy aligns the data to 64 bytes (ARRAY_ALIGN) ...
inline constexpr std::size_t npy_align = 64;
/// ... and leaves room after the header so the first axis can grow to 21 digits.
inline constexpr std::size_t npy_growth_digits = 21;
/// Headers beyond this are not numpy's (numpy itself refuses 10000 bytes).
inline constexpr std::size_t npy_max_header = 1 << 20;

[[noreturn]] inline void npy_fail(const std::string& name, const std::string& what) {
    throw io_error(name + ": " + what);
}

inline std::string shorten(std::string_view s, std::size_t n = 120) {
    std::string out;
    for (char c : s.substr(0, n))
        out += (c == '\n') ? ' ' : c;
    if (s.size() > n) out += "...";
    return out;
}

/// The subset of Python literal syntax numpy's header uses:
/// {'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }
class npy_header_parser {
  public:
    npy_header_parser(std::string_view text, const std::string& name) : s_(text), name_(name) {}

    struct fields {
        std::optional<std::string> descr;
        std::optional<bool> fortran_order;
        std::optional<std::vector<std::size_t>> shape;
    };

    fields parse() {
        fields f;
        skip_ws();
        expect('{', "the header must be a Python dict literal starting with '{'");
        skip_ws();
        while (peek() != '}') {
            const std::string key = parse_string("a quoted key");
            skip_ws();
            expect(':', "expected ':' after key '" + key + "'");
            skip_ws();
            if (key == "descr") {
                if (peek() == '[') fail("structured dtypes are not supported (descr is a list)");
                f.descr = parse_string("a quoted dtype string for 'descr'");
            } else if (key == "fortran_order") {
                f.fortran_order = parse_bool();
            } else if (key == "shape") {
                f.shape = parse_tuple();
            } else {
                fail("unexpected key '" + key +
                     "' (numpy headers hold descr, fortran_order, shape)");
            }
            skip_ws();
            if (peek() == ',') {
                ++i_;
                skip_ws();
            } else if (peek() != '}') {
                fail("expected ',' or '}' after the value of '" + key + "'");
            }
        }
        ++i_;
        skip_ws();
        if (i_ != s_.size()) fail("unexpected text after the closing '}'");
        if (!f.descr) fail("the header has no 'descr' key");
        if (!f.fortran_order) fail("the header has no 'fortran_order' key");
        if (!f.shape) fail("the header has no 'shape' key");
        return f;
    }

  private:
    std::string_view s_;
    const std::string& name_;
    std::size_t i_ = 0;

    [[noreturn]] void fail(const std::string& what) const {
        npy_fail(name_, "header is not a valid .npy dict: " + what + " (at offset " +
                            std::to_string(i_) + " of \"" + shorten(s_) + "\")");
    }
    char peek() const {
        if (i_ >= s_.size()) fail("unexpected end of the header");
        return s_[i_];
    }
    void skip_ws() {
        while (i_ < s_.size() &&
               (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r'))
            ++i_;
    }
    void expect(char c, const std::string& what) {
        if (peek() != c) fail(what);
        ++i_;
    }
    std::string parse_string(const std::string& what) {
        const char q = peek();
        if (q != '\'' && q != '"') fail("expected " + what);
        ++i_;
        std::string out;
        while (peek() != q) {
            if (s_[i_] == '\\') {
                ++i_;
                peek();
            }
            out += s_[i_++];
        }
        ++i_;
        return out;
    }
    bool parse_bool() {
        if (s_.substr(i_, 4) == "True") {
            i_ += 4;
            return true;
        }
        if (s_.substr(i_, 5) == "False") {
            i_ += 5;
            return false;
        }
        fail("expected True or False for 'fortran_order'");
    }
    std::vector<std::size_t> parse_tuple() {
        expect('(', "expected a tuple of integers for 'shape'");
        std::vector<std::size_t> shape;
        bool comma = false;
        skip_ws();
        while (peek() != ')') {
            if (!std::isdigit(static_cast<unsigned char>(peek())))
                fail("expected a non-negative integer in 'shape'");
            std::size_t v = 0;
            while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) {
                const std::size_t d = static_cast<std::size_t>(s_[i_] - '0');
                if (v > (std::numeric_limits<std::size_t>::max() - d) / 10)
                    fail("an extent in 'shape' does not fit in 64 bits");
                v = v * 10 + d;
                ++i_;
            }
            if (i_ < s_.size() && s_[i_] == 'L') ++i_; // Python 2 long literal
            shape.push_back(v);
            skip_ws();
            comma = false;
            if (peek() == ',') {
                comma = true;
                ++i_;
                skip_ws();
            } else if (peek() != ')') {
                fail("expected ',' or ')' in 'shape'");
            }
        }
        ++i_;
        // Python reads "(3)" as the integer 3, not a tuple.
        if (shape.size() == 1 && !comma) fail("'shape' (n) is an integer, not a tuple: write (n,)");
        return shape;
    }
};

inline npy_dtype parse_descr(const std::string& descr, const std::string& name) {
    if (descr == "<f4") return npy_dtype::f4;
    if (descr == "<f8") return npy_dtype::f8;
    if (descr == "<u2") return npy_dtype::u2;
    if (descr == "|u1" || descr == "<u1" || descr == ">u1") return npy_dtype::u1;
    if (!descr.empty() && descr[0] == '>')
        npy_fail(name, "big-endian data ('" + descr +
                           "') is not supported: store it little-endian, e.g. a.astype('<" +
                           descr.substr(1) + "')");
    npy_fail(name, "unsupported dtype '" + descr + "' (supported: '<f4', '<f8', '<u2', '|u1')");
}

inline std::uint32_t read_le(const unsigned char* p, int bytes) {
    std::uint32_t v = 0;
    for (int i = bytes - 1; i >= 0; --i)
        v = (v << 8) | p[i];
    return v;
}

template <class T>
void to_little_endian_inplace(std::span<T> data) {
    if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
        for (T& x : data) {
            unsigned char b[sizeof(T)];
            std::memcpy(b, &x, sizeof(T));
            for (std::size_t i = 0; i < sizeof(T) / 2; ++i)
                std::swap(b[i], b[sizeof(T) - 1 - i]);
            std::memcpy(&x, b, sizeof(T));
        }
    } else {
        (void)data;
    }
}

} // namespace detail

/// Parses the preamble and header at the start of a .npy file. `head` must hold
/// at least the whole header (more is fine); `name` is used in messages.
inline npy_header parse_npy_header(std::string_view head, const std::string& name) {
    using namespace detail;
    if (head.size() < npy_magic_len + 2 || std::memcmp(head.data(), npy_magic, npy_magic_len) != 0)
        npy_fail(name, "bad magic: not a NumPy .npy file (expected the bytes \\x93NUMPY)");
    const auto* u = reinterpret_cast<const unsigned char*>(head.data());
    npy_header h;
    h.major_version = u[6];
    h.minor_version = u[7];
    if (!((h.major_version == 1 || h.major_version == 2 || h.major_version == 3) &&
          h.minor_version == 0))
        npy_fail(name, "unsupported .npy format version " + std::to_string(h.major_version) + "." +
                           std::to_string(h.minor_version) + " (supported: 1.0, 2.0, 3.0)");
    const int len_bytes = h.major_version == 1 ? 2 : 4;
    const std::size_t prefix = npy_magic_len + 2 + static_cast<std::size_t>(len_bytes);
    if (head.size() < prefix) npy_fail(name, "truncated: the file ends inside the .npy preamble");
    const std::size_t hlen = read_le(u + npy_magic_len + 2, len_bytes);
    if (hlen > npy_max_header)
        npy_fail(name, "header length " + std::to_string(hlen) + " bytes is implausible");
    if (head.size() < prefix + hlen)
        npy_fail(name, "truncated: the file ends inside the header (" + std::to_string(hlen) +
                           " header bytes announced)");
    const std::string_view text = head.substr(prefix, hlen);
    const auto f = npy_header_parser(text, name).parse();
    h.dtype = parse_descr(*f.descr, name);
    h.fortran_order = *f.fortran_order;
    h.shape = *f.shape;
    h.data_offset = prefix + hlen;
    // Every extent counts, also beside a zero one: (0, 2**64 - 1) is as
    // implausible as (2**64 - 1, 0), though both hold no element.
    std::size_t n = 1;
    for (auto e : h.shape) {
        if (e != 0 && n > std::numeric_limits<std::size_t>::max() / npy_item_size(h.dtype) / e)
            npy_fail(name, "shape " + format_extents(h.shape) + " is too large");
        if (e != 0) n *= e;
    }
    if (h.fortran_order) {
        // Fortran order only changes the bytes when two axes are longer than 1.
        int long_axes = 0;
        for (auto e : h.shape)
            long_axes += e > 1;
        if (long_axes > 1)
            npy_fail(name, "fortran_order True is not supported: save a C-ordered array "
                           "(np.ascontiguousarray(a))");
    }
    return h;
}

/// Reads and checks only the header of a .npy file (the data size is checked
/// against the file size too).
inline npy_header read_npy_header(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) detail::npy_fail(name, "file not found");
    if (!std::filesystem::is_regular_file(st)) detail::npy_fail(name, "not a regular file");
    const auto file_size = std::filesystem::file_size(path, ec);
    if (ec) detail::npy_fail(name, "cannot determine the file size: " + ec.message());
    std::ifstream in(path, std::ios::binary);
    if (!in) detail::npy_fail(name, "cannot open for reading");
    std::string head(static_cast<std::size_t>(std::min<std::uintmax_t>(file_size, 12)), '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    if (head.size() >= 10 && std::memcmp(head.data(), detail::npy_magic, 6) == 0 && head[6] >= 1 &&
        head[6] <= 3) {
        const int len_bytes = head[6] == 1 ? 2 : 4;
        if (head.size() >= static_cast<std::size_t>(8 + len_bytes)) {
            const std::size_t hlen =
                detail::read_le(reinterpret_cast<const unsigned char*>(head.data()) + 8, len_bytes);
            const std::size_t want = std::min<std::size_t>(
                static_cast<std::size_t>(file_size),
                static_cast<std::size_t>(8 + len_bytes) + std::min(hlen, detail::npy_max_header));
            const std::size_t have = head.size();
            head.resize(want);
            in.read(head.data() + have, static_cast<std::streamsize>(want - have));
        }
    }
    npy_header h = parse_npy_header(head, name);
    const std::size_t need = h.data_bytes();
    const std::uintmax_t have = file_size - h.data_offset;
    if (have < need)
        detail::npy_fail(name, "truncated: shape " + format_shape(h.shape) + " of " +
                                   std::string(npy_descr(h.dtype)) + " needs " +
                                   std::to_string(need) + " data bytes, the file has " +
                                   std::to_string(have));
    if (have > need)
        detail::npy_fail(name, std::to_string(have - need) +
                                   " unexpected bytes after the data (shape " +
                                   format_shape(h.shape) + " needs " + std::to_string(need) + ")");
    return h;
}

namespace detail {

inline void check_shape(const npy_header& h, const std::vector<std::size_t>& expected,
                        const std::string& name) {
    bool ok = h.shape.size() == expected.size();
    for (std::size_t i = 0; ok && i < expected.size(); ++i)
        ok = expected[i] == npy_any || expected[i] == h.shape[i];
    if (!ok)
        npy_fail(name, "shape " + format_shape(h.shape) + " where " + format_shape(expected) +
                           " was expected");
}

/// A vector of `n` value-initialised elements whose storage, where large,
/// the system is asked to back with huge pages (Linux, MADV_HUGEPAGE, before
/// the first touch): a capture's planes are megabytes, and on virtual
/// machines faulting them in 4 KiB pages costs more than reading them (a
/// 640 x 480 float32 capture read in a fresh process: some 110 ms with small
/// pages, 70 ms with huge ones, on a loaded 2-core VM). Only advice: the
/// vector is the same either way.
template <class T>
std::vector<T> sized_vector(std::size_t n) {
    std::vector<T> v;
    v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t huge = std::uintptr_t(1) << 21;
    const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
    const std::uintptr_t lo = (begin + huge - 1) & ~(huge - 1);
    const std::uintptr_t hi = (begin + n * sizeof(T)) & ~(huge - 1);
    if (hi > lo) (void)::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
    v.resize(n);
    return v;
}

template <class T>
std::vector<T> read_npy_data(const std::filesystem::path& path, const npy_header& h) {
    std::vector<T> data = sized_vector<T>(h.element_count());
    std::ifstream in(path, std::ios::binary);
    if (!in) npy_fail(path.string(), "cannot open for reading");
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    if (!data.empty() && !in.read(reinterpret_cast<char*>(data.data()),
                                  static_cast<std::streamsize>(h.data_bytes())))
        npy_fail(path.string(), "read failed (the file changed while being read?)");
    to_little_endian_inplace(std::span<T>(data));
    return data;
}

template <class Dst, class Src>
std::vector<Dst> convert_all(const std::vector<Src>& src) {
    std::vector<Dst> out = sized_vector<Dst>(src.size());
    for (std::size_t i = 0; i < src.size(); ++i)
        out[i] = static_cast<Dst>(src[i]);
    return out;
}

} // namespace detail

/// Reads a .npy file whose dtype must be exactly T's.
template <npy_element T>
npy_array<T> read_npy(const std::filesystem::path& path) {
    const npy_header h = read_npy_header(path);
    constexpr npy_dtype want = npy_traits<T>::dtype;
    if (h.dtype != want)
        detail::npy_fail(path.string(), "dtype mismatch: the file holds '" +
                                            std::string(npy_descr(h.dtype)) + "' (" +
                                            std::string(npy_type_name(h.dtype)) + "), expected '" +
                                            std::string(npy_descr(want)) + "' (" +
                                            std::string(npy_type_name(want)) + ")");
    return {h.shape, detail::read_npy_data<T>(path, h)};
}

/// As read_npy, and the shape must match `expected_shape` (npy_any matches any extent).
template <npy_element T>
npy_array<T> read_npy(const std::filesystem::path& path,
                      const std::vector<std::size_t>& expected_shape) {
    const npy_header h = read_npy_header(path);
    detail::check_shape(h, expected_shape, path.string());
    return read_npy<T>(path);
}

/// Reads any supported dtype and converts to float32 (float64 is rounded).
inline npy_array<float> read_npy_as_float(const std::filesystem::path& path) {
    const npy_header h = read_npy_header(path);
    switch (h.dtype) {
    case npy_dtype::f4:
        return {h.shape, detail::read_npy_data<float>(path, h)};
    case npy_dtype::f8:
        return {h.shape, detail::convert_all<float>(detail::read_npy_data<double>(path, h))};
    case npy_dtype::u2:
        return {h.shape, detail::convert_all<float>(detail::read_npy_data<std::uint16_t>(path, h))};
    case npy_dtype::u1:
        return {h.shape, detail::convert_all<float>(detail::read_npy_data<std::uint8_t>(path, h))};
    }
    detail::npy_fail(path.string(), "unsupported dtype");
}

inline npy_array<float> read_npy_as_float(const std::filesystem::path& path,
                                          const std::vector<std::size_t>& expected_shape) {
    detail::check_shape(read_npy_header(path), expected_shape, path.string());
    return read_npy_as_float(path);
}

/// The preamble and header numpy.save writes for a C-ordered array: version 1.0
/// (2.0 only if the header would not fit), padded to a multiple of 64 bytes.
inline std::string npy_header_bytes(npy_dtype dtype, std::span<const std::size_t> shape) {
    std::string dict = "{'descr': '" + std::string(npy_descr(dtype)) +
                       "', 'fortran_order': False, 'shape': " + format_shape(shape) + ", }";
    if (!shape.empty()) {
        const std::size_t digits = std::to_string(shape[0]).size();
        if (digits < detail::npy_growth_digits)
            dict.append(detail::npy_growth_digits - digits, ' ');
    }
    const std::size_t hlen = dict.size() + 1; // + '\n'
    int version = 1;
    std::size_t len_bytes = 2;
    std::size_t pad =
        detail::npy_align - (detail::npy_magic_len + 2 + len_bytes + hlen) % detail::npy_align;
    if (hlen + pad > 0xffff) {
        version = 2;
        len_bytes = 4;
        pad =
            detail::npy_align - (detail::npy_magic_len + 2 + len_bytes + hlen) % detail::npy_align;
    }
    std::string out(detail::npy_magic, detail::npy_magic_len);
    out += static_cast<char>(version);
    out += '\0';
    const std::size_t total = hlen + pad;
    for (std::size_t i = 0; i < len_bytes; ++i)
        out += static_cast<char>((total >> (8 * i)) & 0xff);
    out += dict;
    out.append(pad, ' ');
    out += '\n';
    return out;
}

namespace detail {

template <npy_element T>
void check_write(const std::filesystem::path& path, std::span<const std::size_t> shape,
                 std::span<const T> data) {
    std::size_t n = 1;
    for (auto e : shape)
        n *= e;
    if (n != data.size())
        npy_fail(path.string(), "cannot write: shape " + format_shape(shape) + " holds " +
                                    std::to_string(n) + " elements, the data has " +
                                    std::to_string(data.size()));
}

/// The data bytes in little-endian order (a copy only on big-endian hosts).
template <npy_element T>
std::string_view le_bytes(std::span<const T> data, std::vector<T>& scratch) {
    if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
        scratch.assign(data.begin(), data.end());
        to_little_endian_inplace(std::span<T>(scratch));
        return {reinterpret_cast<const char*>(scratch.data()), scratch.size() * sizeof(T)};
    } else {
        (void)scratch;
        return {reinterpret_cast<const char*>(data.data()), data.size() * sizeof(T)};
    }
}

/// Writes a .npy file directly (no temporary); inside a staging folder, whose
/// writer flushes it (sync_tree): the flush is only started here, unless
/// `durable` waits for it.
template <npy_element T>
void write_npy_file(const std::filesystem::path& path, std::span<const std::size_t> shape,
                    std::span<const T> data, bool durable = false) {
    check_write(path, shape, data);
    std::vector<T> scratch;
    const std::string header = npy_header_bytes(npy_traits<T>::dtype, shape);
    write_file_flushed(path, {header, le_bytes(data, scratch)},
                       durable ? flush::wait : flush::start);
}

} // namespace detail

/// The complete .npy file for `data` of `shape`, as numpy.save would write it.
template <npy_element T>
std::string encode_npy(std::span<const std::size_t> shape, std::span<const T> data) {
    detail::check_write("(in memory)", shape, data);
    std::vector<T> scratch;
    std::string out = npy_header_bytes(npy_traits<T>::dtype, shape);
    out += detail::le_bytes(data, scratch);
    return out;
}

/// Writes `data` (C order) of `shape` to `path`, replacing it atomically.
template <npy_element T>
void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               std::span<const T> data) {
    detail::check_write(path, std::span<const std::size_t>(shape), data);
    std::vector<T> scratch;
    const std::string header = npy_header_bytes(npy_traits<T>::dtype, shape);
    write_file_atomically(path, {header, detail::le_bytes(data, scratch)});
}

template <npy_element T>
void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const std::vector<T>& data) {
    write_npy(path, shape, std::span<const T>(data));
}

} // namespace dtof::io
