// The software version (CMake's PROJECT_VERSION), recorded in model bundles and
// provenance sidecars.
#pragma once

namespace brainshift {
const char* software_version();
}
