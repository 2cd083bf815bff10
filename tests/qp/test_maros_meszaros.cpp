// Every strictly convex problem of the Maros-Meszaros subset in tests/data/maros_meszaros/
// (14 problems, n = 2..111, up to 278 general rows), solved with Dynamic sizes: status Optimal,
// KKT residuals at rounding level relative to the data, objective equal to the independent
// interior-point reference (cvxopt). A small JSON reader lives here, not in the library.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "qp_solve_helpers.hpp"
#include "qp_test_support.hpp"
#include "rlmpc/qp/active_set_solver.hpp"

namespace rlmpc {
namespace {

// Just enough JSON: objects, arrays, numbers, strings, true/false/null (null -> NaN marker).
struct Json {
  enum class Kind { Null, Number, String, Bool, Array, Object } kind = Kind::Null;
  double number = 0;
  std::string text;
  std::vector<Json> items;
  std::map<std::string, Json> fields;
  const Json& operator[](const std::string& key) const {
    const auto it = fields.find(key);
    if (it == fields.end()) throw std::runtime_error("JSON: no field " + key);
    return it->second;
  }
};

class JsonParser {
 public:
  explicit JsonParser(std::string s) : s_(std::move(s)) {}
  Json parse() {
    Json j = value();
    skip();
    if (i_ != s_.size()) throw std::runtime_error("JSON: trailing characters");
    return j;
  }

 private:
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool eat(char c) {
    skip();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) throw std::runtime_error(std::string("JSON: expected ") + c);
  }
  std::string string() {
    expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\') ++i_;
      out += s_[i_++];
    }
    expect('"');
    return out;
  }
  Json value() {
    skip();
    Json j;
    if (i_ >= s_.size()) throw std::runtime_error("JSON: unexpected end");
    const char c = s_[i_];
    if (c == '{') {
      j.kind = Json::Kind::Object;
      ++i_;
      if (eat('}')) return j;
      do {
        skip();
        std::string key = string();
        expect(':');
        j.fields.emplace(std::move(key), value());
      } while (eat(','));
      expect('}');
    } else if (c == '[') {
      j.kind = Json::Kind::Array;
      ++i_;
      if (eat(']')) return j;
      do j.items.push_back(value());
      while (eat(','));
      expect(']');
    } else if (c == '"') {
      j.kind = Json::Kind::String;
      j.text = string();
    } else if (s_.compare(i_, 4, "null") == 0) {
      i_ += 4;
    } else if (s_.compare(i_, 4, "true") == 0) {
      j.kind = Json::Kind::Bool;
      j.number = 1;
      i_ += 4;
    } else if (s_.compare(i_, 5, "false") == 0) {
      j.kind = Json::Kind::Bool;
      i_ += 5;
    } else {
      j.kind = Json::Kind::Number;
      std::size_t used = 0;
      j.number = std::stod(s_.substr(i_, 40), &used);
      i_ += used;
    }
    return j;
  }
  std::string s_;
  std::size_t i_ = 0;
};

// null bounds are infinite: -inf for lower bounds, +inf for upper bounds.
test::VectorX vector_of(const Json& j, double null_value) {
  test::VectorX v(static_cast<int>(j.items.size()));
  for (int i = 0; i < v.size(); ++i) {
    const Json& e = j.items[static_cast<std::size_t>(i)];
    v(i) = e.kind == Json::Kind::Null ? null_value : e.number;
  }
  return v;
}

test::MatrixX matrix_of(const Json& j, int cols) {
  test::MatrixX m(static_cast<int>(j.items.size()), cols);
  for (int r = 0; r < m.rows(); ++r) m.row(r) = vector_of(j.items[static_cast<std::size_t>(r)], 0).transpose();
  return m;
}

struct MarosMeszaros {
  test::QpData qp;
  double r = 0;
  double reference_objective = 0;
  std::string reference_status;
};

MarosMeszaros load_problem(const std::string& name) {
  std::ifstream in(std::string(RLMPC_TEST_DATA_DIR) + "/maros_meszaros/" + name + ".json");
  if (!in) throw std::runtime_error("cannot open " + name);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const Json j = JsonParser(buffer.str()).parse();
  MarosMeszaros p;
  const int n = static_cast<int>(j["n"].number);
  p.qp.H = matrix_of(j["P"], n);
  p.qp.f = vector_of(j["q"], 0);
  const int m = static_cast<int>(j["m_general"].number);
  p.qp.A = m > 0 ? matrix_of(j["C"], n) : test::MatrixX(0, n);
  p.qp.lbA = vector_of(j["lC"], -test::kInf);
  p.qp.ubA = vector_of(j["uC"], test::kInf);
  p.qp.lb = vector_of(j["lb"], -test::kInf);
  p.qp.ub = vector_of(j["ub"], test::kInf);
  p.r = j["r"].number;
  p.reference_objective = j["reference"]["objective"].number;
  p.reference_status = j["reference"]["status"].text;
  return p;
}

class MarosMeszarosTest : public ::testing::TestWithParam<const char*> {};

TEST_P(MarosMeszarosTest, SolvesToKktAndReferenceObjective) {
  const MarosMeszaros p = load_problem(GetParam());
  const int n = static_cast<int>(p.qp.H.rows());
  const int m = static_cast<int>(p.qp.A.rows());
  ActiveSetSolver<Eigen::Dynamic, Eigen::Dynamic> solver(n, m);
  solver.settings().max_iterations = 10 * (n + m);
  test::load(solver, p.qp);
  const test::Solved s = test::solve(solver, p.qp);
  ASSERT_EQ(s.result.status, QpStatus::Optimal) << GetParam();
  const test::KktResiduals kkt = test::kkt_residuals(p.qp, s.z, s.yb, s.yc);
  EXPECT_LE(kkt.max(), 1e-8) << "stationarity " << kkt.stationarity << " primal " << kkt.primal << " dual "
                             << kkt.dual << " complementarity " << kkt.complementarity;
  const double objective = test::objective(p.qp, s.z) + p.r;
  EXPECT_NEAR(s.result.objective + p.r, objective, 1e-9 * test::objective_scale(p.qp, s.z));
  // The reference is an interior-point solution to 1e-12 (its status "unknown" for QPCBLEND
  // means cvxopt stopped short of its own tolerances), so compare to ~1e-6 relative.
  EXPECT_NEAR(objective, p.reference_objective, 1e-6 * (1 + std::abs(p.reference_objective)))
      << GetParam() << " reference status " << p.reference_status;
  std::printf("%-9s n %3d m %3d: %4d iterations, %3d active, KKT %.1e, objective %.10g (reference %.10g)\n",
              GetParam(), n, m, s.result.iterations, s.result.active_bounds + s.result.active_constraints,
              kkt.max(), objective, p.reference_objective);

  // A second solve warm-started from the optimal working set needs no working-set change.
  const test::Solved warm = test::solve(solver, p.qp);
  ASSERT_EQ(warm.result.status, QpStatus::Optimal);
  EXPECT_EQ(warm.result.iterations, 0);
  EXPECT_LE((warm.z - s.z).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + s.z.lpNorm<Eigen::Infinity>()));
}

INSTANTIATE_TEST_SUITE_P(StrictlyConvex, MarosMeszarosTest,
                         ::testing::Values("DUAL1", "DUAL2", "DUAL3", "DUAL4", "DUALC1", "DUALC5", "HS118",
                                           "HS21", "HS268", "HS35", "HS35MOD", "HS76", "QPCBLEND", "QPTEST"),
                         [](const auto& info) { return std::string(info.param); });

}  // namespace
}  // namespace rlmpc
