// dtof info: what a capture folder holds, whether it is valid, and which
// estimator `reconstruct --estimator auto` would use for it; or what a
// calibration folder holds.
#include <filesystem>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dtof/io/calibration.hpp"
#include "dtof/io/capture.hpp"
#include "dtof/layout/registry.hpp"
#include "dtof/pipeline/roles.hpp"

namespace dtof::tool {

int run_info(const std::string& dir, std::ostream& out, std::ostream& err) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(fs::path(dir) / io::calibration_file, ec) &&
        !fs::exists(fs::path(dir) / io::meta_file, ec)) {
        // read_calibration checks every file; it throws for an invalid folder.
        out << io::describe_calibration(io::read_calibration(dir));
        out << "valid: yes\n";
        return 0;
    }
    nlohmann::json extra = nlohmann::json::object();
    const capture_meta meta = io::read_capture_meta(dir, &extra); // throws if meta.json is unusable
    out << io::describe(meta);
    const auto roles = find_roles(meta);
    if (roles.plan) {
        const auto& p = *roles.plan;
        out << "plan: k = " << p.k << ", l = " << p.l
            << " (f_h - f_g = " << p.heterodyne_hz() - p.illumination_hz()
            << " Hz), unambiguous range " << p.unambiguous_range_m() << " m\n";
    } else {
        out << "plan: none (" << roles.plan_problem << ")\n";
    }
    std::vector<std::string> problems = io::validate_capture(dir);
    try {
        layout_of(meta).validate(meta, meta.plane_count());
    } catch (const error& e) {
        problems.push_back(e.what());
    }
    if (roles.plan) {
        const auto quad = check_closed_form(meta, roles, true);
        const auto ratio = check_closed_form(meta, roles, false);
        out << "auto estimator: "
            << (quad.exact    ? "quadrature (" + quad.reason + ")"
                : ratio.exact ? "ratio (" + ratio.reason + ")"
                              : "fit (" + ratio.reason + ")")
            << '\n';
    } else {
        problems.push_back(roles.plan_problem);
    }
    if (const auto truth = io::read_capture_truth(dir)) out << "ground truth: yes\n";
    if (extra.is_object() && extra.contains("simulation"))
        out << "simulated: " << extra["simulation"].dump() << '\n';
    if (problems.empty()) {
        out << "valid: yes\n";
        return 0;
    }
    out << "valid: no\n";
    for (const auto& p : problems)
        out << "  problem: " << p << '\n';
    err << "dtof info: " << dir << " is not a valid capture: " << one_line(problems.front())
        << '\n';
    return 1;
}

} // namespace dtof::tool
