#pragma once
// One exception hierarchy for the whole library (DESIGN.md, "API shape"). Messages say what, where and why;
// a registration that does not converge is *not* an error but a status in the stage's result.
#include <stdexcept>
#include <string>

namespace demoseg {

/// Base of every exception demoseg throws.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A file or folder could not be read or written, or its content is malformed.
class IoError : public Error {
 public:
  using Error::Error;
};

/// A parameter or an input value is out of its documented domain (programmer or configuration error).
class ParameterError : public Error {
 public:
  using Error::Error;
};

/// The input data cannot support the requested computation (e.g. a first frame with no dominant plane).
class DataError : public Error {
 public:
  using Error::Error;
};

}  // namespace demoseg
