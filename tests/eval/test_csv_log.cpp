// CSV log: header and every value round-trip at full precision.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "rlmpc/eval/csv_log.hpp"

namespace rlmpc {
namespace {

TEST(CsvLog, RoundTrips) {
  ClosedLoopLog<2, 1, double> log;
  log.reserve(3);
  log.steps = 3;
  for (int k = 0; k < 3; ++k) {
    log.time(k) = 0.01 * k;
    log.state.col(k) << 1.0 / 3.0 + k, -2.0 / 7.0;
    log.input(0, k) = 1e-17 * k;
    log.reference(k) = std::sqrt(2.0) * k;
    log.status[k] = k == 2 ? PolicyStatus::IterationLimit : PolicyStatus::Ok;
  }
  const auto path = std::filesystem::temp_directory_path() / "rlmpc_csv_log_test.csv";
  write_csv(log, path);
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,x1,x2,u1,reference,status");
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(std::getline(in, line));
    std::stringstream row(line);
    std::string cell;
    double values[5];
    for (double& v : values) {
      std::getline(row, cell, ',');
      v = std::stod(cell);
    }
    std::getline(row, cell);
    EXPECT_EQ(values[0], log.time(k));
    EXPECT_EQ(values[1], log.state(0, k));
    EXPECT_EQ(values[2], log.state(1, k));
    EXPECT_EQ(values[3], log.input(0, k));
    EXPECT_EQ(values[4], log.reference(k));
    EXPECT_EQ(cell, to_string(log.status[k]));
  }
  EXPECT_FALSE(std::getline(in, line));
  std::filesystem::remove(path);
  EXPECT_THROW(write_csv(log, "/nonexistent-dir/x.csv"), std::runtime_error);
}

}  // namespace
}  // namespace rlmpc
