// Working-set membership of one QP constraint (a bound or a general row): the warm-start
// currency of qp/active_set_solver.hpp, shifted by the MPC from one control step to the next.
#pragma once

#include <cstdint>

namespace rlmpc {

// Inactive, or held at its lower or its upper bound. Equality rows (lb == ub) report AtLower.
enum class ConstraintState : std::uint8_t { Inactive, AtLower, AtUpper };

[[nodiscard]] constexpr const char* to_string(ConstraintState state) {
  switch (state) {
    case ConstraintState::Inactive: return "inactive";
    case ConstraintState::AtLower: return "at lower";
    case ConstraintState::AtUpper: return "at upper";
  }
  return "unknown";
}

}  // namespace rlmpc
