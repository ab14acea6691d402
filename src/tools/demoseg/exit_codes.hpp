#pragma once
// The `demoseg` tool's exit statuses (docs/tool.md, "Exit codes"): one per kind of failure, so that a script
// driving the robot can tell a typo from a missing file, a full disk or a wall it cannot see. Every failure
// also prints one line, "demoseg <command>: error: <file or option>: <cause>", on stderr.
#include <exception>

#include <CLI/CLI.hpp>

#include "demoseg/core/error.hpp"

namespace demoseg::tool {

enum ExitCode : int {
  kOk = 0,
  kFailed = 1,      ///< a demoseg::Error of no more specific kind below
  kUsage = 2,       ///< bad command line (CLI11's parse errors) or an option value out of its domain (ParameterError)
  kInput = 3,       ///< an input file or folder is missing, unreadable or malformed (IoError)
  kIncomplete = 4,  ///< the command ran to its end without reaching its goal (demolish: bricks left standing)
  kData = 5,        ///< well-formed input the computation cannot work on: no wall plane to start tracking from,
                    ///< no pose for a requested frame (DataError)
  kDevice = 6,      ///< the sensor is absent or failed: no Kinect, unplugged, a stalled stream (DeviceError)
  kOutput = 7,      ///< an output file or folder cannot be created or written (OutputError)
  kInternal = 70,   ///< a bug: an exception that is not a demoseg::Error (EX_SOFTWARE of sysexits.h)
};

/// The status of a demoseg exception, most specific type first.
inline int exitCodeOf(const demoseg::Error& e) {
  if (dynamic_cast<const OutputError*>(&e)) return kOutput;
  if (dynamic_cast<const IoError*>(&e)) return kInput;
  if (dynamic_cast<const ParameterError*>(&e)) return kUsage;
  if (dynamic_cast<const DataError*>(&e)) return kData;
  if (dynamic_cast<const DeviceError*>(&e)) return kDevice;
  return kFailed;
}

/// CLI11 prints the message (or the help) itself; --help and --version are not failures.
inline int exitCodeOf(const CLI::ParseError& e) { return e.get_exit_code() == 0 ? kOk : kUsage; }

}  // namespace demoseg::tool
