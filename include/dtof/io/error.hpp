#pragma once
// The one exception type of the I/O layer.
#include "../core/error.hpp"

namespace dtof {

/// A file or folder that cannot be read or written, or whose contents break
/// their format. The message names the file (and the key or header field)
/// and says what was expected.
class io_error : public error {
  public:
    using error::error;
};

} // namespace dtof
