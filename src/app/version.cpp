#include "app/version.h"

#include <embree3/rtcore_config.h>


namespace sel {
const char* version_string() {
  return "selective 0.1 (Embree " RTC_VERSION_STRING ")";
}
}  // namespace sel
