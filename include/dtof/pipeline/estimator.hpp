#pragma once
// Which estimator a reconstruction uses (docs/pipeline.md, "What auto picks").
#include <string>

#include "../core/error.hpp"

namespace dtof {

enum class estimator_kind { automatic, ratio, linear, quadrature, fit };

inline std::string to_string(estimator_kind e) {
    switch (e) {
    case estimator_kind::automatic:
        return "auto";
    case estimator_kind::ratio:
        return "ratio";
    case estimator_kind::linear:
        return "linear";
    case estimator_kind::quadrature:
        return "quadrature";
    case estimator_kind::fit:
        return "fit";
    }
    return "?";
}

/// The estimator of a name ("auto", "ratio", "linear", "quadrature", "fit");
/// throws dtof::domain_error for anything else.
inline estimator_kind estimator_of(const std::string& name) {
    for (auto e : {estimator_kind::automatic, estimator_kind::ratio, estimator_kind::linear,
                   estimator_kind::quadrature, estimator_kind::fit})
        if (to_string(e) == name) return e;
    throw domain_error("unknown estimator \"" + name +
                       "\"; expected auto, ratio, linear, quadrature or fit");
}

} // namespace dtof
