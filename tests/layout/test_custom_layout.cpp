// The row-interleaved layout of examples/ satisfies the concept, works through
// the registry and any_layout, and demultiplexes as its rule says.
#include <doctest/doctest.h>

#include <dtof/layout/layout.hpp>

#include "../../examples/row_interleaved.hpp"

using namespace dtof;

TEST_CASE("a layout defined outside the library plugs into the registry") {
    layout_registry reg;
    reg.add<row_interleaved>();
    capture_meta m;
    m.width = 3;
    m.height = 5;
    m.layout = "row_interleaved";
    m.subframes = {{30e6, 0, 0, 0, pixel_set::even, 0}, {30e6, 0, 0, 0, pixel_set::odd, 0}};
    const any_layout L = reg.make(m.layout);
    CHECK(L.name() == "row_interleaved");
    CHECK(L.subframe_at(m, 0, 1, 2) == 0);
    CHECK(L.subframe_at(m, 0, 1, 3) == 1);
    CHECK(L.subframe_at(m, 1, 1, 3) == -1);

    // plane value = 10 y + x
    raw_planes raw{1, 5, 3, std::vector<float>(15)};
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 3; ++x)
            raw.plane(0)[y * 3 + x] = float(10 * y + x);
    const auto d = demultiplex_all(L, m, raw);
    // even rows measured (0, 2, 4); odd rows the mean of their neighbours: row 1 -> 10 + x, row 3
    // -> 30 + x
    for (int x = 0; x < 3; ++x) {
        CHECK(d.subframes[0](x, 0) == float(x));
        CHECK(d.subframes[0](x, 1) == float(10 + x));
        CHECK(d.subframes[0](x, 3) == float(30 + x));
        // odd subframe: rows 1, 3 measured; row 0 copies row 1 (border), row 2 the mean of 1 and 3,
        // row 4 copies row 3
        CHECK(d.subframes[1](x, 0) == float(10 + x));
        CHECK(d.subframes[1](x, 2) == float(20 + x));
        CHECK(d.subframes[1](x, 4) == float(30 + x));
        CHECK(d.valid(x, 2) == 1);
    }
    auto bad = m;
    bad.subframes[1].pixels = pixel_set::even;
    CHECK_THROWS_WITH_AS(L.validate(bad, 1),
                         "row_interleaved: subframes 0 and 1 claim the same rows", layout_error);
    bad.subframes[1].pixels = pixel_set::all;
    CHECK_THROWS_AS(L.validate(bad, 1), layout_error);
}
