// <dtof/dtof.hpp> compiles on its own with dtof::dtof only, and the error
// types of every module share one root, so `catch (const dtof::error&)`
// catches whatever the library throws at run time.
#include <dtof/dtof.hpp>
#include <dtof/io/error.hpp>

#include <type_traits>

#include <doctest/doctest.h>

namespace {

template <class E>
constexpr bool rooted =
    std::is_base_of_v<dtof::error, E>&& std::is_base_of_v<std::runtime_error, E>;

// A module's own error says "this data does not fit the module" and derives
// from dtof::error directly; dtof::domain_error is for an argument outside
// its documented domain, wherever it is thrown. Neither is a kind of the other.
template <class E>
constexpr bool module_error = rooted<E> && !std::is_base_of_v<dtof::domain_error, E> &&
                              !std::is_base_of_v<dtof::plan_error, E>;

static_assert(rooted<dtof::plan_error> && rooted<dtof::domain_error>);
static_assert(module_error<dtof::layout_error>);
static_assert(module_error<dtof::align_error>);
static_assert(module_error<dtof::calibration_error>);
static_assert(module_error<dtof::io_error>);

} // namespace

TEST_CASE("the umbrella header reaches every header-only module") {
    // one name from each module, so a module dropped from dtof.hpp fails to compile here
    CHECK(dtof::sinc(0.0) == 1.0);                          // core
    CHECK(dtof::heterodyne_ratio(1.0, 2.0) == 0.5);         // estimate
    CHECK(std::is_class_v<dtof::sequential>);               // layout
    CHECK(std::is_class_v<dtof::alignment_options>);        // align
    CHECK(std::is_class_v<dtof::velocity_denoise_options>); // denoise
    CHECK(std::is_class_v<dtof::phase_response_options>);   // calibrate
    CHECK(std::is_class_v<dtof::reconstruction>);           // pipeline
    CHECK(std::is_class_v<dtof::reconstruct_options>);      // pipeline
    CHECK(std::is_class_v<dtof::sim::scene>);               // sim
}

TEST_CASE("a layout error is caught as dtof::error, not as a domain error") {
    bool as_domain = false, as_error = false;
    try {
        throw dtof::layout_error("plane 3 of 2");
    } catch (const dtof::domain_error&) {
        as_domain = true;
    } catch (const dtof::error&) {
        as_error = true;
    }
    CHECK(!as_domain);
    CHECK(as_error);
}
