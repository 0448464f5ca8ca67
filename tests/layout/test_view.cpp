#include <doctest/doctest.h>

#include <string>
#include <utility>
#include <vector>

#include <dtof/core/view.hpp>

using namespace dtof;

namespace {
template <class F>
std::string message_of(F&& f) {
    try {
        f();
    } catch (const domain_error& e) {
        return e.what();
    }
    return "no error";
}
} // namespace

TEST_CASE("image_view addresses pixel (x, y) at data[y * stride + x]") {
    std::vector<float> buf(4 * 3);
    for (std::size_t i = 0; i < buf.size(); ++i)
        buf[i] = static_cast<float>(i);
    const image_view<float> v(buf.data(), 3, 3, 4); // one padding column
    CHECK(v(0, 0) == 0.0f);
    CHECK(v(2, 0) == 2.0f);
    CHECK(v(0, 1) == 4.0f);
    CHECK(v(2, 2) == 10.0f);
    CHECK(v.row(2) == buf.data() + 8);
    CHECK_FALSE(v.contiguous());
    CHECK(v.pixel_count() == 9);
    const image_view<const float> c = v; // mutable -> read-only
    CHECK(c(1, 1) == 5.0f);
    const auto s = v.subview(1, 1, 2, 2);
    CHECK(s(0, 0) == 5.0f);
    CHECK(s(1, 1) == 10.0f);
    CHECK(s.row_stride == 4);
    CHECK_THROWS_AS(v.subview(2, 2, 2, 1), domain_error);
}

TEST_CASE("Eigen maps share the view's pixels without a copy") {
    std::vector<float> buf(5 * 2, 0.0f);
    const image_view<float> v(buf.data(), 4, 2, 5);
    auto m = as_eigen(v);
    CHECK(m.rows() == 2);
    CHECK(m.cols() == 4);
    CHECK(m.outerStride() == 5);
    m(1, 3) = 7.0f; // row 1, column 3 == pixel (3, 1)
    CHECK(buf[1 * 5 + 3] == 7.0f);
    CHECK(m.data() == buf.data());

    const auto back = as_view(m);
    CHECK(back.data == buf.data());
    CHECK(back.width == 4);
    CHECK(back.height == 2);
    CHECK(back.row_stride == 5);

    eigen_image<double> owned(3, 6);
    owned.setZero();
    auto ov = as_view(owned);
    ov(5, 2) = 1.5;
    CHECK(owned(2, 5) == 1.5);
    CHECK(ov.row_stride == 6);

    const image_view<const float> cv(buf.data(), 4, 2, 5);
    const auto cm = as_eigen(cv);
    CHECK(cm(1, 3) == 7.0f);
}

TEST_CASE("view validation names the problem") {
    float x[8] = {};
    CHECK(message_of([&] {
              require_valid(image_view<float>(nullptr, 2, 2, 2), "velocity");
          }).find("velocity: null pixel pointer") != std::string::npos);
    CHECK(message_of([&] {
              require_valid(image_view<float>(x, 4, 2, 3), "depth");
          }).find("row stride 3 elements is smaller than the width 4") != std::string::npos);
    CHECK(message_of([&] {
              require_valid(image_view<float>(x, -1, 2, 3), "a");
          }).find("negative") != std::string::npos);
    CHECK(message_of([&] {
              require_size(image_view<float>(x, 2, 2, 2), 2, 3, "mask");
          }).find("size 2 x 2 does not match the expected 2 x 3") != std::string::npos);
    CHECK(message_of([&] {
              require_same_size(image_view<float>(x, 2, 2), "h", image_view<float>(x, 4, 1), "m");
          }).find("m (against h)") != std::string::npos);
    CHECK_NOTHROW(require_valid(image_view<float>(nullptr, 0, 0, 0), "empty"));
    alignas(64) float aligned[32] = {};
    CHECK_NOTHROW(require_aligned(image_view<float>(aligned, 4, 2, 16), 64, "a"));
    CHECK(message_of([&] {
              require_aligned(image_view<float>(aligned + 1, 4, 2, 16), 64, "a");
          }).find("not aligned to 64 bytes") != std::string::npos);
    CHECK(message_of([&] {
              require_aligned(image_view<float>(aligned, 4, 2, 5), 64, "a");
          }).find("row pitch of 20 bytes") != std::string::npos);
}

TEST_CASE("image_buffer owns dense storage") {
    image_buffer<int> b(3, 2, 7);
    CHECK(b.pixels.size() == 6);
    b(2, 1) = 4;
    CHECK(b.view()(2, 1) == 4);
    CHECK(b.view().contiguous());
}

TEST_CASE("image_buffer: padded rows, adopted values, views without copies") {
    image_buffer<float> padded(3, 2, std::ptrdiff_t{8}, 1.0f);
    CHECK(padded.row_stride == 8);
    CHECK(padded.pixels.size() == 16);
    CHECK(padded.pixel_count() == 6);
    CHECK_FALSE(padded.contiguous());
    padded(2, 1) = 5.0f;
    CHECK(padded.row(1)[2] == 5.0f);
    CHECK(padded[8 + 2] == 5.0f);
    const image_view<const float> v = padded;
    CHECK(v.data == padded.data());
    CHECK(v.row_stride == 8);
    CHECK(v(2, 1) == 5.0f);
    CHECK_THROWS_AS(image_buffer<float>(4, 2, std::ptrdiff_t{3}, 0.0f), dtof::domain_error);

    std::vector<int> values{1, 2, 3, 4, 5, 6};
    const int* storage = values.data();
    const image_buffer<int> adopted(3, 2, std::move(values));
    CHECK(adopted.data() == storage);
    CHECK(adopted(0, 1) == 4);
    CHECK(adopted.size() == 6);
    CHECK(adopted == image_buffer<int>(3, 2, {1, 2, 3, 4, 5, 6}));
    CHECK_THROWS_AS(image_buffer<int>(3, 2, std::vector<int>(5)), dtof::domain_error);

    const image_buffer<int> none;
    CHECK(none.empty());
    CHECK(none.view().empty());
    const image_buffer<int> no_rows(5, 0);
    CHECK(no_rows.width == 5);
    CHECK(no_rows.empty());
    CHECK(no_rows.pixels.empty());
}

TEST_CASE("plane_stack: planes of one size in one allocation, each a view") {
    plane_stack<float> s(3, 2, 4, std::vector<float>(24));
    for (std::size_t i = 0; i < s.pixels.size(); ++i)
        s.pixels[i] = static_cast<float>(i);
    CHECK(s.plane_size() == 8);
    CHECK(s.plane(2) == s.data() + 16);
    const auto p1 = s.view(1);
    CHECK(p1.width == 4);
    CHECK(p1.height == 2);
    CHECK(p1.contiguous());
    CHECK(p1(3, 1) == 8.0f + 7.0f);
    const plane_stack<float>& c = s;
    CHECK(c.view(2)(0, 0) == 16.0f);
    CHECK(plane_stack<float>{}.empty());
}
