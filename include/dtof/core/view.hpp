#pragma once
// A strided 2-D view of caller-owned pixels (GCC 12 and Clang 14 have no
// <mdspan>): pointer, width, height and row stride in elements. Views never
// own or copy; they convert to and from row-major Eigen maps without a copy.
// Pixel (x, y) is column x of row y, at data[y * row_stride + x].
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "error.hpp"

namespace dtof {

template <class T>
struct image_view {
    using value_type = std::remove_const_t<T>;

    T* data = nullptr;
    int width = 0;
    int height = 0;
    std::ptrdiff_t row_stride = 0; ///< elements (not bytes) from one row to the next

    constexpr image_view() = default;
    constexpr image_view(T* d, int w, int h, std::ptrdiff_t stride)
        : data(d), width(w), height(h), row_stride(stride) {}
    /// A dense view: row_stride == width.
    constexpr image_view(T* d, int w, int h) : image_view(d, w, h, w) {}
    /// A mutable view converts to a read-only one.
    template <class U>
    requires(std::is_same_v<const U, T> &&
             !std::is_same_v<U, T>) constexpr image_view(const image_view<U>& v)
        : data(v.data), width(v.width), height(v.height), row_stride(v.row_stride) {}

    constexpr T& operator()(int x, int y) const { return data[y * row_stride + x]; }
    constexpr T* row(int y) const { return data + y * row_stride; }
    constexpr bool empty() const { return width <= 0 || height <= 0; }
    constexpr std::size_t pixel_count() const {
        return empty() ? 0 : static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    }
    constexpr bool contiguous() const { return row_stride == width; }
    constexpr bool same_size(int w, int h) const { return width == w && height == h; }
    template <class U>
    constexpr bool same_size(const image_view<U>& o) const {
        return width == o.width && height == o.height;
    }
    /// The w x h window whose top-left pixel is (x0, y0); bounds are checked.
    image_view subview(int x0, int y0, int w, int h) const;
};

/// The owning image: width x height pixels, row-major, rows `row_stride`
/// elements apart (== width unless built with padded rows), in one vector.
/// Views of it (view(), or the implicit conversion) never copy. Every owning
/// 2-D map in dtof is one of these; an empty buffer (0 x 0) means "absent".
template <class T>
struct image_buffer {
    using value_type = T;

    int width = 0;
    int height = 0;
    std::ptrdiff_t row_stride = 0; ///< elements from one row to the next (>= width)
    std::vector<T> pixels;         ///< row_stride * height elements

    image_buffer() = default;
    /// A dense w x h image filled with `fill`.
    image_buffer(int w, int h, T fill = T{}) : image_buffer(w, h, w, fill) {}
    /// A w x h image with rows `stride` elements apart (stride >= w), filled with `fill`.
    image_buffer(int w, int h, std::ptrdiff_t stride, T fill)
        : width(w), height(h), row_stride(stride),
          pixels(w > 0 && h > 0 && stride >= w
                     ? static_cast<std::size_t>(stride) * static_cast<std::size_t>(h)
                     : 0,
                 fill) {
        if (w > 0 && h > 0 && stride < w)
            throw domain_error("image_buffer: row stride " + std::to_string(stride) +
                               " is smaller than the width " + std::to_string(w));
    }
    /// Adopts `values` (dense, row-major, exactly w x h of them) without a copy.
    image_buffer(int w, int h, std::vector<T> values)
        : width(w), height(h), row_stride(w), pixels(std::move(values)) {
        const std::size_t want =
            w > 0 && h > 0 ? static_cast<std::size_t>(w) * static_cast<std::size_t>(h) : 0;
        if (w < 0 || h < 0 || pixels.size() != want)
            throw domain_error("image_buffer: " + std::to_string(pixels.size()) + " values for a " +
                               std::to_string(w) + " x " + std::to_string(h) + " image");
    }

    T* data() { return pixels.data(); }
    const T* data() const { return pixels.data(); }
    T* row(int y) { return pixels.data() + static_cast<std::size_t>(y) * row_stride; }
    const T* row(int y) const { return pixels.data() + static_cast<std::size_t>(y) * row_stride; }
    T& operator()(int x, int y) { return pixels[static_cast<std::size_t>(y) * row_stride + x]; }
    const T& operator()(int x, int y) const {
        return pixels[static_cast<std::size_t>(y) * row_stride + x];
    }
    /// The stored elements in order (row by row, padding included): pixel
    /// (i % width, i / width) of a dense buffer is element i.
    T& operator[](std::size_t i) { return pixels[i]; }
    const T& operator[](std::size_t i) const { return pixels[i]; }
    std::size_t size() const { return pixels.size(); }
    auto begin() { return pixels.begin(); }
    auto end() { return pixels.end(); }
    auto begin() const { return pixels.begin(); }
    auto end() const { return pixels.end(); }
    bool empty() const { return width <= 0 || height <= 0; }
    /// width x height (not counting the padding of padded rows).
    std::size_t pixel_count() const {
        return empty() ? 0 : static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    }
    bool contiguous() const { return row_stride == width; }
    bool same_size(int w, int h) const { return width == w && height == h; }
    template <class U>
    bool same_size(const image_buffer<U>& o) const {
        return width == o.width && height == o.height;
    }

    image_view<T> view() { return {pixels.data(), width, height, row_stride}; }
    image_view<const T> view() const { return {pixels.data(), width, height, row_stride}; }
    operator image_view<T>() { return view(); }
    operator image_view<const T>() const { return view(); }

    friend bool operator==(const image_buffer&, const image_buffer&) = default;
};

/// `planes` images of the same width x height in one allocation, plane-major
/// ([planes][height][width], dense), as a capture's raw.npy holds them. Plane p
/// is viewed by view(p) without a copy; plane(p) points at its first pixel.
template <class T>
struct plane_stack {
    using value_type = T;

    int planes = 0;
    int height = 0;
    int width = 0;
    std::vector<T> pixels; ///< planes * height * width elements

    plane_stack() = default;
    /// Adopts `values` ([planes][height][width], row-major) without a copy.
    /// The argument order is that of the axes of the array.
    plane_stack(int n, int h, int w, std::vector<T> values)
        : planes(n), height(h), width(w), pixels(std::move(values)) {}

    /// Elements per plane.
    std::size_t plane_size() const {
        return height > 0 && width > 0
                   ? static_cast<std::size_t>(height) * static_cast<std::size_t>(width)
                   : 0;
    }
    bool empty() const { return pixels.empty(); }
    T* data() { return pixels.data(); }
    const T* data() const { return pixels.data(); }
    T* plane(int p) { return pixels.data() + static_cast<std::size_t>(p) * plane_size(); }
    const T* plane(int p) const {
        return pixels.data() + static_cast<std::size_t>(p) * plane_size();
    }
    image_view<T> view(int p) { return {plane(p), width, height, width}; }
    image_view<const T> view(int p) const { return {plane(p), width, height, width}; }
};

// ---- validation: throw before any pixel is touched ---------------------------------------

/// Throws dtof::domain_error naming `what` unless the view is well formed:
/// non-negative size, a non-null pointer when it holds pixels, row_stride >= width.
template <class T>
void require_valid(const image_view<T>& v, std::string_view what) {
    const std::string name(what);
    if (v.width < 0 || v.height < 0)
        throw domain_error(name + ": negative size " + std::to_string(v.width) + " x " +
                           std::to_string(v.height));
    if (v.empty()) return;
    if (v.data == nullptr)
        throw domain_error(name + ": null pixel pointer for a " + std::to_string(v.width) + " x " +
                           std::to_string(v.height) + " view");
    if (v.row_stride < v.width)
        throw domain_error(name + ": row stride " + std::to_string(v.row_stride) +
                           " elements is smaller than the width " + std::to_string(v.width));
}

/// Throws unless the view is valid and exactly w x h.
template <class T>
void require_size(const image_view<T>& v, int w, int h, std::string_view what) {
    require_valid(v, what);
    if (!v.same_size(w, h))
        throw domain_error(std::string(what) + ": size " + std::to_string(v.width) + " x " +
                           std::to_string(v.height) + " does not match the expected " +
                           std::to_string(w) + " x " + std::to_string(h));
}

/// Throws unless both views are valid and of the same size.
template <class T, class U>
void require_same_size(const image_view<T>& a, std::string_view a_name, const image_view<U>& b,
                       std::string_view b_name) {
    require_valid(a, a_name);
    require_size(b, a.width, a.height,
                 std::string(b_name) + " (against " + std::string(a_name) + ")");
}

/// Throws unless every row of the view starts on an `alignment`-byte boundary
/// (needed by aligned loads: the first pixel and the row pitch must both align).
template <class T>
void require_aligned(const image_view<T>& v, std::size_t alignment, std::string_view what) {
    require_valid(v, what);
    if (v.empty() || alignment <= 1) return;
    const auto address = reinterpret_cast<std::uintptr_t>(v.data);
    const std::size_t pitch = static_cast<std::size_t>(v.row_stride) * sizeof(T);
    if (address % alignment != 0)
        throw domain_error(std::string(what) + ": pixel buffer at address " +
                           std::to_string(address) + " is not aligned to " +
                           std::to_string(alignment) + " bytes");
    if (v.height > 1 && pitch % alignment != 0)
        throw domain_error(std::string(what) + ": row pitch of " + std::to_string(pitch) +
                           " bytes is not a multiple of the " + std::to_string(alignment) +
                           "-byte alignment");
}

template <class T>
image_view<T> image_view<T>::subview(int x0, int y0, int w, int h) const {
    if (x0 < 0 || y0 < 0 || w < 0 || h < 0 || x0 + w > width || y0 + h > height)
        throw domain_error("image_view::subview: window (" + std::to_string(x0) + ", " +
                           std::to_string(y0) + ") " + std::to_string(w) + " x " +
                           std::to_string(h) + " does not fit a " + std::to_string(width) + " x " +
                           std::to_string(height) + " view");
    return {data + y0 * row_stride + x0, w, h, row_stride};
}

// ---- Eigen interoperability (no copies) ----------------------------------------------------

template <class T>
using eigen_image =
    Eigen::Matrix<std::remove_const_t<T>, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Row-major Eigen map with a run-time row stride; rows = height, columns = width.
template <class T>
using eigen_image_map =
    Eigen::Map<std::conditional_t<std::is_const_v<T>, const eigen_image<T>, eigen_image<T>>,
               Eigen::Unaligned, Eigen::OuterStride<>>;

/// The view as an Eigen map over the same pixels: m(y, x) == v(x, y).
template <class T>
eigen_image_map<T> as_eigen(const image_view<T>& v) {
    require_valid(v, "as_eigen");
    return eigen_image_map<T>(v.data, v.height, v.width, Eigen::OuterStride<>(v.row_stride));
}

/// A view of any row-major, directly addressable Eigen object (Matrix, Map,
/// Block of one) whose elements are contiguous within a row.
template <class M>
requires requires(M& m) {
    m.data();
    m.outerStride();
    m.innerStride();
}
auto as_view(M& m) {
    static_assert(static_cast<bool>(std::remove_cvref_t<M>::IsRowMajor),
                  "dtof::as_view: the Eigen object must be row-major (rows are image rows); "
                  "use Eigen::RowMajor or transpose the data");
    using pointer = decltype(m.data());
    using element = std::remove_pointer_t<pointer>;
    if (m.innerStride() != 1)
        throw domain_error("as_view: Eigen object has inner stride " +
                           std::to_string(m.innerStride()) +
                           "; pixels within a row must be contiguous");
    return image_view<element>(m.data(), static_cast<int>(m.cols()), static_cast<int>(m.rows()),
                               static_cast<std::ptrdiff_t>(m.outerStride()));
}

} // namespace dtof
