#pragma once

namespace sel {
// "selective 0.1 (Embree 3.x, OpenImageIO 2.x)" style line for --version and stats files.
const char* version_string();
}  // namespace sel
