// Where the tests find the repository, the build tree and the CLI. Defined
// in test_paths.cpp, the one test unit that sees the paths, so every other
// unit compiles the same in any checkout (ccache shares them).
#pragma once

#include <string>

namespace backstep::test {

std::string source_dir();  ///< the repository root
std::string binary_dir();  ///< the top of the build tree
std::string cli_path();    ///< the `backstep` executable

}  // namespace backstep::test
