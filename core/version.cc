#include "core/version.h"

namespace brainshift {
const char* software_version() { return BRAINSHIFT_VERSION; }
}
