// The one Embree device of the process, with its error callback installed before anything else
// (as Embree's tutorials do), so every Embree failure is reported in one place.
#pragma once

#include <embree3/rtcore.h>

namespace sel {

RTCDevice embree_device();

// Throws std::runtime_error with Embree's message if the device has a pending error.
void check_embree(const char* what);

}  // namespace sel
