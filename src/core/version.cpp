#include "demoseg/version.hpp"

namespace demoseg {
const char* version_string() { return DEMOSEG_VERSION_STRING; }
}  // namespace demoseg
