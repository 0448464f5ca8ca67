#pragma once
// Why subframes could not be aligned: a capture without what the flow needs
// (its intensity planes), or images that do not fit together.
#include "../core/error.hpp"

namespace dtof {

class align_error : public error {
  public:
    using error::error;
};

} // namespace dtof
