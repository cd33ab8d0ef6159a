// Reading a whole text file, for the readers of stats, manifests and answers.
#pragma once

#include <string>

namespace sel {

// The whole file; throws std::runtime_error "PATH: cannot be read" when it cannot be opened.
std::string read_text_file(const std::string& path);

}  // namespace sel
