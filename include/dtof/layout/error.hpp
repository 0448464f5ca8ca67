#pragma once
#include "../core/error.hpp"

namespace dtof {

/// A capture that does not fit its sensor layout (a plane it does not have, a
/// missing "pixels" or "registration" key, two subframes on the same samples),
/// or a layout name nobody registered. Reported before any pixel is touched.
class layout_error : public error {
  public:
    using error::error;
};

} // namespace dtof
