// Build-time generator: writes the exported headers of the export fixtures (see CMakeLists.txt).
#include <cstdio>
#include <memory>

#include "export_fixture.hpp"
#include "rlmpc/nn/header_export.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <float header> <double header>\n", argv[0]);
    return 2;
  }
  auto f = std::make_unique<rlmpc::test::ExportFloatNet>();
  rlmpc::test::make_export_fixture(*f, 2024);
  rlmpc::export_weights_header(*f, argv[1], "exported_float");
  auto d = std::make_unique<rlmpc::test::ExportDoubleNet>();
  rlmpc::test::make_export_fixture(*d, 77);
  rlmpc::export_weights_header(*d, argv[2], "exported_double");
  return 0;
}
