// Umbrella header: everything rlmpc provides. Include single module headers instead to keep
// compile times short.
#pragma once

#include "rlmpc/version.hpp"

// core: the contracts every layer shares (the Policy concept)
#include "rlmpc/core/policy.hpp"

// model: plant parameters, nonlinear dynamics, linearization, ZOH discretization, RK4
#include "rlmpc/model/lti_model.hpp"
#include "rlmpc/model/matrix_exponential.hpp"
#include "rlmpc/model/qube_servo2.hpp"
#include "rlmpc/model/rk4.hpp"
#include "rlmpc/model/zoh_discretization.hpp"

// qp: dense active-set QP solver
#include "rlmpc/qp/active_set_solver.hpp"
#include "rlmpc/qp/constraint_state.hpp"
#include "rlmpc/qp/qp_settings.hpp"
#include "rlmpc/qp/qp_status.hpp"

// mpc: condensed linear MPC
#include "rlmpc/mpc/condensed_qp.hpp"
#include "rlmpc/mpc/disturbance_model.hpp"
#include "rlmpc/mpc/drmpc.hpp"
#include "rlmpc/mpc/linear_mpc.hpp"
#include "rlmpc/mpc/mpc_settings.hpp"
#include "rlmpc/mpc/offset_free_estimator.hpp"
#include "rlmpc/mpc/offset_free_mpc.hpp"
#include "rlmpc/mpc/qube_offset_free_settings.hpp"
#include "rlmpc/mpc/qube_paper_settings.hpp"
#include "rlmpc/mpc/steady_state_kalman.hpp"
#include "rlmpc/mpc/target_calculation.hpp"

// reference: reference signals, horizon windows, downsampler / extrapolator (DRMPC)
#include "rlmpc/reference/downsampler.hpp"
#include "rlmpc/reference/horizon_window.hpp"
#include "rlmpc/reference/reference_signal.hpp"
#include "rlmpc/reference/window_extrapolator.hpp"

// nn: fixed-size MLP, training, weight files
#include "rlmpc/nn/activation.hpp"
#include "rlmpc/nn/dense.hpp"
#include "rlmpc/nn/flatten.hpp"
#include "rlmpc/nn/flush_denormals.hpp"
#include "rlmpc/nn/mlp.hpp"
#include "rlmpc/nn/optimizer.hpp"
#include "rlmpc/nn/header_export.hpp"
#include "rlmpc/nn/parameter_transfer.hpp"
#include "rlmpc/nn/supervised_training.hpp"
#include "rlmpc/nn/weight_file.hpp"

// rl: replay buffer, exploration noise, DDPG / TD3
#include "rlmpc/rl/ddpg.hpp"
#include "rlmpc/rl/ddpg_settings.hpp"
#include "rlmpc/rl/exploration_noise.hpp"
#include "rlmpc/rl/random.hpp"
#include "rlmpc/rl/replay_buffer.hpp"

// control: the learned controllers (NNMPC, RLMPC), reward, supervisor, trainer
#include "rlmpc/control/nnmpc.hpp"
#include "rlmpc/control/nnmpc_dataset.hpp"
#include "rlmpc/control/nnmpc_training.hpp"
#include "rlmpc/control/offset_free_nnmpc.hpp"
#include "rlmpc/control/recovery_shield.hpp"
#include "rlmpc/control/reward.hpp"
#include "rlmpc/control/rl_base_input.hpp"
#include "rlmpc/control/rl_plus_mpc.hpp"
#include "rlmpc/control/rl_policy_types.hpp"
#include "rlmpc/control/rlmpc_observation.hpp"
#include "rlmpc/control/rlmpc_trainer.hpp"
#include "rlmpc/control/safety_supervisor.hpp"
#include "rlmpc/control/warm_start_rl.hpp"

// io: plant interface concept, state estimator, simulated QUBE-Servo 2, fixed-rate loop
#include "rlmpc/io/fault_injection.hpp"
#include "rlmpc/io/fixed_rate_loop.hpp"
#include "rlmpc/io/lab_profile.hpp"
#include "rlmpc/io/loop_clock.hpp"
#include "rlmpc/io/loop_plant_shape.hpp"
#include "rlmpc/io/plant_io.hpp"
#include "rlmpc/io/quanser_qube_backend.hpp"
#include "rlmpc/io/simulated_lti_plant.hpp"
#include "rlmpc/io/simulated_qube.hpp"
#include "rlmpc/io/software_watchdog.hpp"
#include "rlmpc/io/state_estimator.hpp"

// eval: closed-loop simulation, average cost J_ac, CSV logs
#include "rlmpc/eval/average_cost.hpp"
#include "rlmpc/eval/closed_loop.hpp"
#include "rlmpc/eval/csv_log.hpp"
#include "rlmpc/eval/plant.hpp"
