#pragma once
// Small, strict text-parsing helpers shared by the readers (trajectories, TUM lists). Strict means a field
// that is not entirely a number is an error naming `where`, never a silent 0.
#include <string>
#include <vector>

namespace demoseg::io {

/// Splits on spaces, tabs and commas; a trailing '\r' is ignored.
std::vector<std::string> splitFields(const std::string& line);
/// Parses a whole field as a double; throws IoError "where: 'field' is not a number".
double parseDouble(const std::string& field, const std::string& where);

}  // namespace demoseg::io
