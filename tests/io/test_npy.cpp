// .npy reading and writing: bit-exact round trips, byte equality with files
// NumPy wrote (make_fixtures.py), values of those files against literals, and
// one specific error per malformed file.
#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <dtof/io/npy.hpp>

#include "temp_dir.hpp"

namespace io = dtof::io;
using dtof_test::slurp;
using dtof_test::spit;
using dtof_test::temp_dir;

namespace {

const std::filesystem::path data_dir = DTOF_TEST_DATA_DIR;

std::string error_of(auto&& f) {
    try {
        f();
    } catch (const dtof::io_error& e) {
        return e.what();
    }
    return "(no error)";
}

/// A .npy file from a literal header dict (padded to 64 bytes unless told) and data bytes.
std::string make_npy(const std::string& dict, const std::string& data, int major = 1,
                     bool pad = true) {
    std::string h = dict;
    const std::size_t len_bytes = major == 1 ? 2 : 4;
    if (pad)
        while ((8 + len_bytes + h.size() + 1) % 64)
            h += ' ';
    h += '\n';
    std::string out = "\x93NUMPY";
    out += static_cast<char>(major);
    out += '\0';
    for (std::size_t i = 0; i < len_bytes; ++i)
        out += static_cast<char>((h.size() >> (8 * i)) & 0xff);
    return out + h + data;
}

std::string f4_bytes(std::initializer_list<float> v) {
    std::string s(v.size() * 4, '\0');
    std::memcpy(s.data(), std::data(v), s.size());
    return s;
}

} // namespace

TEST_CASE("npy: float32 round trip keeps every bit pattern (NaN payloads, infinities, denormals)") {
    const std::uint32_t bits[] = {
        0x7fc00000u, // quiet NaN
        0x7fa00001u, // signalling NaN with payload
        0xffc12345u, // negative NaN with payload
        0x7f800000u, // +inf
        0xff800000u, // -inf
        0x00000001u, // smallest denormal
        0x807fffffu, // largest negative denormal
        0x80000000u, // -0
        0x3f800000u, // 1
        0x7f7fffffu, // largest finite
        0x00800000u, // smallest normal
        0xc0490fdbu, // -pi
    };
    std::vector<float> v;
    for (auto b : bits)
        v.push_back(std::bit_cast<float>(b));
    temp_dir tmp;
    for (const std::vector<std::size_t>& shape :
         {std::vector<std::size_t>{12}, {3, 4}, {2, 3, 2}, {1, 1, 12}}) {
        const auto file = tmp / "a.npy";
        io::write_npy(file, shape, v);
        const auto back = io::read_npy<float>(file);
        CHECK(back.shape == shape);
        REQUIRE(back.data.size() == v.size());
        for (std::size_t i = 0; i < v.size(); ++i)
            CHECK(std::bit_cast<std::uint32_t>(back.data[i]) == bits[i]);
        // The data is exactly the input bytes after a 64-byte-aligned header.
        const std::string bytes = slurp(file);
        CHECK(bytes.size() % 64 == 48); // 128-byte header + 48 data bytes
        CHECK(std::memcmp(bytes.data() + bytes.size() - 48, bits, 48) == 0);
    }
}

TEST_CASE("npy: float64, uint16 and uint8 round trips are bit-exact") {
    temp_dir tmp;
    const std::uint64_t dbits[] = {0x7ff8000000000000ull, 0x7ff0000000000001ull,
                                   0xfff0000000000000ull, 0x0000000000000001ull,
                                   0x8000000000000000ull, 0x3fb999999999999aull};
    std::vector<double> d;
    for (auto b : dbits)
        d.push_back(std::bit_cast<double>(b));
    io::write_npy(tmp / "d.npy", {2, 3}, d);
    const auto db = io::read_npy<double>(tmp / "d.npy");
    CHECK(db.shape == std::vector<std::size_t>{2, 3});
    for (std::size_t i = 0; i < d.size(); ++i)
        CHECK(std::bit_cast<std::uint64_t>(db.data[i]) == dbits[i]);

    const std::vector<std::uint16_t> u{0, 1, 2, 255, 256, 4095, 32768, 65534, 65535, 12345, 7, 9};
    io::write_npy(tmp / "u.npy", {2, 2, 3}, u);
    const auto ub = io::read_npy<std::uint16_t>(tmp / "u.npy");
    CHECK(ub.shape == std::vector<std::size_t>{2, 2, 3});
    CHECK(ub.data == u);

    const std::vector<std::uint8_t> b{0, 1, 127, 128, 255};
    io::write_npy(tmp / "b.npy", {5}, b);
    CHECK(io::read_npy<std::uint8_t>(tmp / "b.npy").data == b);

    // Empty and zero-dimensional arrays.
    io::write_npy(tmp / "e.npy", {0}, std::vector<float>{});
    CHECK(io::read_npy<float>(tmp / "e.npy").shape == std::vector<std::size_t>{0});
    io::write_npy(tmp / "s.npy", {}, std::vector<float>{4.5f});
    const auto s = io::read_npy<float>(tmp / "s.npy");
    CHECK(s.shape.empty());
    CHECK(s.data == std::vector<float>{4.5f});
}

TEST_CASE("npy: the header is numpy's, byte for byte") {
    const std::size_t shape[] = {2, 3};
    const std::string h = io::npy_header_bytes(io::npy_dtype::f4, shape);
    // numpy 1.24: dict, room for a 21-digit first axis, spaces, newline; 128 bytes in all.
    std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
    dict += std::string(20, ' ');
    CHECK(h.size() == 128);
    CHECK(h.substr(0, 10) == std::string("\x93NUMPY\x01\x00\x76\x00", 10));
    CHECK(h.substr(10, dict.size()) == dict);
    CHECK(h.back() == '\n');
    CHECK(h.find_first_not_of(' ', 10 + dict.size()) == h.size() - 1);

    // The files NumPy wrote are reproduced exactly.
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    const std::vector<float> f4{0.0f,     1.5f,  -2.25f, 0.1f,
                                nan,      inf,   -inf,   std::bit_cast<float>(1u),
                                65504.0f, -0.0f, 7.0f,   -3.0e10f};
    const std::size_t s223[] = {2, 2, 3};
    CHECK(io::encode_npy<float>(s223, f4) == slurp(data_dir / "f4_3d.npy"));
    const std::vector<double> f8{0.1, -1e-300, 2.5, 1e300, 3.141592653589793, -0.0};
    CHECK(io::encode_npy<double>(shape, f8) == slurp(data_dir / "f8_2d.npy"));
    const std::vector<std::uint16_t> u2{0, 1, 65535, 1234, 4096, 7};
    CHECK(io::encode_npy<std::uint16_t>(shape, u2) == slurp(data_dir / "u2_2d.npy"));
    const std::vector<std::uint8_t> u1{0, 7, 255};
    const std::size_t s3[] = {3};
    CHECK(io::encode_npy<std::uint8_t>(s3, u1) == slurp(data_dir / "u1_1d.npy"));
    const std::size_t s0[] = {0};
    CHECK(io::encode_npy<float>(s0, std::vector<float>{}) == slurp(data_dir / "f4_empty.npy"));
    CHECK(io::encode_npy<float>({}, std::vector<float>{2.5f}) == slurp(data_dir / "f4_0d.npy"));

    // Every header ends on a 64-byte boundary, for any shape.
    for (std::size_t n : {std::size_t{1}, std::size_t{99999}, std::size_t{123456789012}})
        for (std::size_t nd = 1; nd <= 6; ++nd) {
            std::vector<std::size_t> sh(nd, n);
            const auto hh = io::npy_header_bytes(io::npy_dtype::u2, sh);
            CHECK(hh.size() % 64 == 0);
            CHECK(hh.back() == '\n');
        }
}

TEST_CASE("npy: files written by NumPy read as the literal values") {
    const auto a = io::read_npy<float>(data_dir / "f4_3d.npy");
    REQUIRE(a.shape == std::vector<std::size_t>{2, 2, 3});
    REQUIRE(a.data.size() == 12);
    CHECK(a.data[0] == 0.0f);
    CHECK(a.data[1] == 1.5f);
    CHECK(a.data[2] == -2.25f);
    CHECK(std::bit_cast<std::uint32_t>(a.data[3]) == 0x3dcccccdu); // float32(0.1)
    CHECK(std::isnan(a.data[4]));
    CHECK(a.data[5] == std::numeric_limits<float>::infinity());
    CHECK(a.data[6] == -std::numeric_limits<float>::infinity());
    CHECK(std::bit_cast<std::uint32_t>(a.data[7]) == 1u); // 1e-45 -> smallest denormal
    CHECK(a.data[8] == 65504.0f);
    CHECK(std::bit_cast<std::uint32_t>(a.data[9]) == 0x80000000u);
    CHECK(a.data[10] == 7.0f);
    CHECK(a.data[11] == -3.0e10f);

    const auto d = io::read_npy<double>(data_dir / "f8_2d.npy");
    CHECK(d.shape == std::vector<std::size_t>{2, 3});
    CHECK(d.data == std::vector<double>{0.1, -1e-300, 2.5, 1e300, 3.141592653589793, -0.0});
    CHECK(std::signbit(d.data[5]));

    const auto u = io::read_npy<std::uint16_t>(data_dir / "u2_2d.npy");
    CHECK(u.shape == std::vector<std::size_t>{2, 3});
    CHECK(u.data == std::vector<std::uint16_t>{0, 1, 65535, 1234, 4096, 7});

    CHECK(io::read_npy<std::uint8_t>(data_dir / "u1_1d.npy").data ==
          std::vector<std::uint8_t>{0, 7, 255});

    const auto h2 = io::read_npy_header(data_dir / "f4_1d_v2.npy");
    CHECK(h2.major_version == 2);
    CHECK(h2.data_offset % 64 == 0);
    CHECK(io::read_npy<float>(data_dir / "f4_1d_v2.npy").data ==
          std::vector<float>{1.0f, -2.0f, 3.5f});

    CHECK(io::read_npy<float>(data_dir / "f4_0d.npy").data == std::vector<float>{2.5f});
    CHECK(io::read_npy<float>(data_dir / "f4_empty.npy").data.empty());
    // A single row in Fortran order has C order's bytes.
    CHECK(io::read_npy<float>(data_dir / "fortran_row_f4.npy").data == std::vector<float>{1, 2, 3});

    // Conversion to float32 of the other dtypes.
    CHECK(io::read_npy_as_float(data_dir / "u2_2d.npy").data ==
          std::vector<float>{0, 1, 65535, 1234, 4096, 7});
    CHECK(io::read_npy_as_float(data_dir / "u1_1d.npy").data == std::vector<float>{0, 7, 255});
    const auto df = io::read_npy_as_float(data_dir / "f8_2d.npy");
    CHECK(df.data[0] == 0.1f);
    CHECK(df.data[1] == -0.0f); // -1e-300 underflows
    CHECK(df.data[3] == std::numeric_limits<float>::infinity());
    CHECK(df.data[4] == 3.14159265f);

    // Expected shapes, with wildcards.
    CHECK(io::read_npy<float>(data_dir / "f4_3d.npy", {io::npy_any, 2, 3}).data.size() == 12);
    CHECK(io::read_npy_as_float(data_dir / "u2_2d.npy", {2, io::npy_any}).data.size() == 6);
}

TEST_CASE("npy: NumPy files that must be rejected") {
    CHECK(error_of([] {
              io::read_npy<float>(data_dir / "be_f4.npy");
          }).find("big-endian data ('>f4') is not supported") != std::string::npos);
    CHECK(error_of([] {
              io::read_npy<float>(data_dir / "fortran_f4.npy");
          }).find("fortran_order True is not supported") != std::string::npos);
    CHECK(error_of([] {
              io::read_npy_as_float(data_dir / "i4.npy");
          }).find("unsupported dtype '<i4'") != std::string::npos);
    const auto mismatch = error_of([] { io::read_npy<double>(data_dir / "f4_3d.npy"); });
    CHECK(
        mismatch.find("dtype mismatch: the file holds '<f4' (float32), expected '<f8' (float64)") !=
        std::string::npos);
    CHECK(mismatch.find("f4_3d.npy") != std::string::npos); // names the file
    CHECK(error_of([] {
              io::read_npy<float>(data_dir / "f4_3d.npy", {2, 2, 4});
          }).find("shape (2, 2, 3) where (2, 2, 4) was expected") != std::string::npos);
    CHECK(error_of([] {
              io::read_npy<float>(data_dir / "f4_3d.npy", {io::npy_any, 3});
          }).find("where (*, 3) was expected") != std::string::npos);
}

TEST_CASE("npy: malformed files give specific errors") {
    temp_dir tmp;
    const std::string good_dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
    const std::string two = f4_bytes({1.0f, 2.0f});
    struct bad_case {
        const char* name;
        std::string bytes;
        const char* expected;
    };
    std::string bad_version = make_npy(good_dict, two);
    bad_version[6] = 4;
    const bad_case cases[] = {
        {"empty file", "", "bad magic"},
        {"bad magic", "\x93NUMPX\x01\x00\x00\x00", "bad magic"},
        {"text file", "descr,shape\n1,2\n", "bad magic"},
        {"version 4.0", bad_version, "unsupported .npy format version 4.0"},
        {"header not a dict", make_npy("[1, 2]", two), "must be a Python dict literal"},
        {"unparsable bool",
         make_npy("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2,), }", two),
         "expected True or False"},
        {"missing shape", make_npy("{'descr': '<f4', 'fortran_order': False, }", two),
         "no 'shape' key"},
        {"missing descr", make_npy("{'fortran_order': False, 'shape': (2,), }", two),
         "no 'descr' key"},
        {"unknown key",
         make_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'x': 1, }", two),
         "unexpected key 'x'"},
        {"shape not a tuple",
         make_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2), }", two),
         "is an integer, not a tuple"},
        {"negative extent",
         make_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (-2,), }", two),
         "expected a non-negative integer in 'shape'"},
        {"structured dtype",
         make_npy("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (2,), }", two),
         "structured dtypes are not supported"},
        {"text after dict", make_npy(good_dict + " x", two), "unexpected text after the closing"},
        {"unterminated", make_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2,", two),
         "unexpected end of the header"},
        {"truncated data", make_npy(good_dict, two.substr(0, 6)),
         "truncated: shape (2,) of <f4 needs 8 data bytes, the file has 6"},
        {"trailing bytes", make_npy(good_dict, two + "xyz"), "3 unexpected bytes after the data"},
        {"ends inside header", make_npy(good_dict, two).substr(0, 40), "ends inside the header"},
        {"ends inside preamble", std::string("\x93NUMPY\x02\x00\x10", 9),
         "ends inside the .npy preamble"},
        {"huge header length", std::string("\x93NUMPY\x02\x00\xff\xff\xff\x7f", 12) + "{",
         "implausible"},
        {"big-endian uint16",
         make_npy("{'descr': '>u2', 'fortran_order': False, 'shape': (2,), }", "abcd"),
         "big-endian data ('>u2')"},
        {"float16", make_npy("{'descr': '<f2', 'fortran_order': False, 'shape': (2,), }", "abcd"),
         "unsupported dtype '<f2'"},
        {"huge shape",
         make_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296), }",
                  two),
         "is too large"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.name);
        const auto file = tmp / "bad.npy";
        spit(file, c.bytes);
        const std::string e = error_of([&] { io::read_npy_as_float(file); });
        CHECK_MESSAGE(e.find(c.expected) != std::string::npos, e);
        CHECK(e.find(file.string()) == 0); // every message starts with the file
    }
    CHECK(error_of([&] { io::read_npy<float>(tmp / "missing.npy"); }).find("file not found") !=
          std::string::npos);

    // Accepted variations: no 64-byte padding, double quotes, Python 2 longs, version 3.0.
    const auto file = tmp / "ok.npy";
    spit(file, make_npy("{\"descr\": \"<f4\", \"fortran_order\": False, \"shape\": (2L,)}", two, 1,
                        false));
    CHECK(io::read_npy<float>(file).data == std::vector<float>{1.0f, 2.0f});
    spit(file, make_npy(good_dict, two, 3));
    CHECK(io::read_npy<float>(file).data == std::vector<float>{1.0f, 2.0f});

    // Writing checks the element count.
    CHECK(error_of([&] {
              io::write_npy(tmp / "w.npy", {2, 3}, std::vector<float>(5));
          }).find("shape (2, 3) holds 6 elements, the data has 5") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(tmp / "w.npy"));
}

TEST_CASE("npy: format_shape writes Python tuples") {
    CHECK(io::format_shape(std::vector<std::size_t>{}) == "()");
    CHECK(io::format_shape(std::vector<std::size_t>{3}) == "(3,)");
    CHECK(io::format_shape(std::vector<std::size_t>{3, 120, 160}) == "(3, 120, 160)");
    CHECK(io::format_shape(std::vector<std::size_t>{io::npy_any, 4}) == "(*, 4)");
}
