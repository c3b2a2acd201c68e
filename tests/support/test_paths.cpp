#include "support/test_paths.hpp"

namespace backstep::test {

std::string source_dir() { return BACKSTEP_SOURCE_DIR; }
std::string binary_dir() { return BACKSTEP_BINARY_DIR; }
std::string cli_path() {
#ifdef BACKSTEP_CLI_PATH
  return BACKSTEP_CLI_PATH;
#else
  return {};
#endif
}

}  // namespace backstep::test
