// The header exported at build time by export_generator, compiled into this test, holds exactly
// the fixture's values and gives bit-identical outputs.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "export_fixture.hpp"
#include "exported_double.hpp"
#include "exported_float.hpp"
#include "rlmpc/nn/header_export.hpp"

namespace rlmpc {
namespace {

static_assert(std::is_same_v<exported_float_weights::Network, test::ExportFloatNet>);
static_assert(std::is_same_v<exported_double_weights::Network, test::ExportDoubleNet>);
// The arrays are usable at compile time.
static_assert(exported_float_weights::kOutputScale[0] == 12.0f);

template <typename Net>
void expect_identical(const Net& compiled, const Net& reference) {
  EXPECT_TRUE(compiled == reference);
  for (int i = 0; i < Net::kParameterCount; ++i) {
    EXPECT_EQ(std::signbit(compiled.parameter_data()[i]), std::signbit(reference.parameter_data()[i]));
  }
  for (int trial = 0; trial < 50; ++trial) {
    const typename Net::Input x = Net::Input::Random() * 3;
    const typename Net::Output a = compiled.forward(x);
    const typename Net::Output b = reference.forward(x);
    for (int k = 0; k < Net::kOutputs; ++k) EXPECT_EQ(a(k), b(k));
  }
}

TEST(HeaderExport, FloatNetworkCompiledInIsIdentical) {
  auto compiled = std::make_unique<exported_float_weights::Network>();
  exported_float_weights::load(*compiled);
  auto reference = std::make_unique<test::ExportFloatNet>();
  test::make_export_fixture(*reference, 2024);
  expect_identical(*compiled, *reference);
  EXPECT_EQ(compiled->parameter_data()[2], std::numeric_limits<float>::denorm_min());
}

TEST(HeaderExport, DoubleNetworkCompiledInIsIdentical) {
  auto compiled = std::make_unique<exported_double_weights::Network>();
  exported_double_weights::load(*compiled);
  auto reference = std::make_unique<test::ExportDoubleNet>();
  test::make_export_fixture(*reference, 77);
  expect_identical(*compiled, *reference);
}

TEST(HeaderExport, RejectsBadIdentifiersAndNonFiniteWeights) {
  test::ExportDoubleNet net;
  test::make_export_fixture(net, 1);
  EXPECT_THROW((void)weights_header_text(net, "9lives"), std::invalid_argument);
  EXPECT_THROW((void)weights_header_text(net, "has space"), std::invalid_argument);
  net.parameters()(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)weights_header_text(net, "ok"), std::runtime_error);
}

}  // namespace
}  // namespace rlmpc
