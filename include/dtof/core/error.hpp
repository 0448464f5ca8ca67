#pragma once
#include <stdexcept>
#include <string>

namespace dtof {

/// Every error dtof reports at run time derives from this; the message names
/// the offending quantity and what was expected.
class error : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// A frequency plan that is not orthogonal, or outside what the models support.
class plan_error : public error {
  public:
    using error::error;
};

/// An argument outside its documented domain (negative exposure, NaN, ...).
class domain_error : public error {
  public:
    using error::error;
};

} // namespace dtof
