#pragma once
#include "../core/error.hpp"

namespace dtof {

/// A calibration that cannot be fitted or applied: too few sweep samples, a
/// sweep that leaves part of the phase circle uncovered, images of the wrong
/// size. The message names the quantity, the value and what was expected.
class calibration_error : public error {
  public:
    using error::error;
};

} // namespace dtof
