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

/// An output file or folder could not be created or written (a kind of IoError, so existing handlers still
/// catch it; the tool exits with its own status for it, docs/tool.md).
class OutputError : public IoError {
 public:
  using IoError::IoError;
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

/// A sensor is absent or failed (no Kinect found, unplugged, USB error). The message says which.
class DeviceError : public Error {
 public:
  using Error::Error;
};

}  // namespace demoseg
