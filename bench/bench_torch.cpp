// rlmpc and libtorch side by side (issue 20 item 4; built only with -DRLMPC_BENCH_TORCH=ON, not in
// CI): the same work in one process, so that the ratio can be checked on any machine.
//   - Forward: one sample through the paper's 10-128-1 network (ReLU hidden, tanh output times
//     the bound), float, independent inputs (throughput), as bench_nn's ForwardThroughput.
//   - DdpgUpdate: one DDPG update as bench_rl's BM_DdpgUpdate (actor 10-128-1, critic
//     11-128-128-1 or 11-128-1, batch 64 or 128, float, a buffer of 100000 random transitions):
//     sample a minibatch, TD targets y = r + gamma (1 - done) Q'(s', mu'(s')) from the target
//     networks, the critic's MSE step, the actor's step through dQ/da (no critic parameter
//     gradient), both gradients clipped to norm 10, Adam on both (rates 1e-4 / 1e-3), soft
//     target updates (tau 0.001).
// Every row is registered as <row>/rlmpc and <row>/libtorch; run with
// --benchmark_enable_random_interleaving=true --benchmark_repetitions=N to alternate them.
// Both print the FLOP count of the same network sizes (flop_count.hpp) and the share of this
// process's float FMA peak (fma_peak.hpp).
//
// libtorch runs on one thread, as rlmpc does: torch::set_num_threads(1) (intra-op, OpenMP) and
// torch::set_num_interop_threads(1) before any work, and OpenBLAS (which keeps its own thread
// pool, not covered by set_num_threads) set to 1 thread when it is the BLAS loaded. The BLAS that
// libtorch's sgemm_ calls resolve to is printed in the context ("libtorch_blas", the file behind
// the alternatives symlink), with libtorch's own build configuration ("libtorch_blas_info").
//
// The libtorch side is written as a careful libtorch user would: torch::nn::Linear layers,
// torch::optim::Adam, one packed replay tensor sampled with a single index_select, parameters
// cached for the soft updates (lerp_), the actor's backward restricted to the actor's parameters
// (backward(inputs = ...), so the critic's parameter gradient is skipped as in rlmpc; its input
// gradient through the critic's first layer covers all 11 inputs where rlmpc computes the action
// row only: 1.2 % more FLOPs for libtorch at the 2x128 critic), the
// forward under torch::InferenceMode and the TD targets under torch::NoGradGuard. It leaves out
// rlmpc's input normalization (x - offset) .* scale, an element-wise op rlmpc does and libtorch
// is spared. Subnormals are flushed in both (rlmpc's DdpgSettings::flush_denormals default;
// at::globalContext().setFlushDenormal(true) for libtorch).
#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <torch/torch.h>

#include <array>
#include <climits>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <rlmpc/nn/mlp.hpp>
#include <rlmpc/rl/ddpg.hpp>

#include "ddpg_fixture.hpp"
#include "flop_count.hpp"
#include "fma_peak.hpp"

namespace {

constexpr int kStates = 10;  // bench_rl: [x (4), downsampled reference C(1,:) (6)]
constexpr int kHidden = 128;
constexpr int kCapacity = 100000;
constexpr float kBound = 15.0f;  // the actor's action bound, as in bench_rl
constexpr float kClipNorm = 10.0f;

using Actor = rlmpc::DdpgActor<float, kStates>;
using Critic2 = rlmpc::DdpgCritic<float, kStates>;
using Critic1 = rlmpc::DdpgCriticOneHidden<float, kStates>;

// ---- one thread, and which BLAS ----

// Before the first benchmark (a static initializer): libtorch's thread counts can only be set
// before its pools start.
[[maybe_unused]] const bool kSingleThreaded = [] {
  torch::set_num_threads(1);
  torch::set_num_interop_threads(1);
  // OpenBLAS's pthread build sizes its own pool from the core count; libtorch does not set it.
  using SetThreads = void (*)(int);
  if (void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) reinterpret_cast<SetThreads>(f)(1);
  at::globalContext().setFlushDenormal(true);
  return true;
}();

// The shared object that defines sgemm_ as this process loaded it (Debian: the target of the
// libblas.so.3 alternative), with symlinks resolved.
std::string loaded_blas() {
  void* sgemm = dlsym(RTLD_DEFAULT, "sgemm_");
  Dl_info info{};
  if (sgemm == nullptr || dladdr(sgemm, &info) == 0 || info.dli_fname == nullptr) return "sgemm_ not found";
  char resolved[PATH_MAX];
  return realpath(info.dli_fname, resolved) != nullptr ? std::string(resolved) : std::string(info.dli_fname);
}

// libtorch's build configuration's BLAS line ("BLAS_INFO=...") from at::show_config().
std::string torch_blas_info() {
  const std::string config = at::show_config();
  const auto at = config.find("BLAS_INFO=");
  if (at == std::string::npos) return "not in show_config()";
  return config.substr(at, config.find_first_of(",\n", at) - at);
}

[[maybe_unused]] const bool kContext = [] {
  benchmark::AddCustomContext("libtorch_version", TORCH_VERSION);
  benchmark::AddCustomContext("libtorch_threads", std::to_string(torch::get_num_threads()));
  benchmark::AddCustomContext("libtorch_blas", loaded_blas());
  benchmark::AddCustomContext("libtorch_blas_info", torch_blas_info());
  // OpenBLAS's version, build options and the kernels it chose for this CPU (openblas_get_config).
  using Config = const char* (*)();
  void* config = dlsym(RTLD_DEFAULT, "openblas_get_config");
  benchmark::AddCustomContext("openblas", config ? reinterpret_cast<Config>(config)() : "not loaded");
  benchmark::AddCustomContext("openblas_threads_set_to_1",
                              dlsym(RTLD_DEFAULT, "openblas_set_num_threads") ? "yes" : "no (not OpenBLAS)");
  return true;
}();

// ---- libtorch networks ----

// Linear layers of the given sizes, ReLU between them; the output is bound * tanh(.) (the
// actor) or linear (the critic).
struct TorchMlpImpl : torch::nn::Module {
  TorchMlpImpl(const std::vector<int64_t>& sizes, bool tanh_output, float output_bound)
      : tanh_output_(tanh_output), output_bound_(output_bound) {
    for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
      layers_.push_back(register_module("fc" + std::to_string(l), torch::nn::Linear(sizes[l], sizes[l + 1])));
    }
  }
  torch::Tensor forward(torch::Tensor x) {
    for (std::size_t l = 0; l + 1 < layers_.size(); ++l) x = torch::relu(layers_[l](x));
    x = layers_.back()(x);
    return tanh_output_ ? torch::tanh(x) * output_bound_ : x;
  }

 private:
  std::vector<torch::nn::Linear> layers_;
  bool tanh_output_;
  float output_bound_;
};
TORCH_MODULE(TorchMlp);

TorchMlp torch_actor() { return TorchMlp(std::vector<int64_t>{kStates, kHidden, 1}, true, kBound); }
template <typename Critic>
TorchMlp torch_critic() {
  std::vector<int64_t> sizes{Critic::kLayerInputs[0]};
  for (const auto out : Critic::kLayerOutputs) sizes.push_back(out);
  return TorchMlp(sizes, false, 1.0f);
}

// ---- the single-sample forward ----

// rlmpc: bench_nn's ForwardThroughput<float> (a ring of 64 independent inputs).
void BM_ForwardRlmpc(benchmark::State& state) {
  auto net = std::make_unique<Actor>();
  net->initialize(1);
  net->output_scale().setConstant(kBound);
  std::array<Actor::Input, 64> inputs;
  for (auto& x : inputs) x.setRandom();
  const double peak = rlmpc_bench::peak_gflops<float>();
  std::size_t i = 0;
  for (auto _ : state) {
    auto y = net->forward(inputs[i++ & 63]);
    benchmark::DoNotOptimize(y);
  }
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Actor>(), peak);
}

// libtorch: the same ring of 64 inputs as [1, 10] tensors made before the loop, forward under
// InferenceMode, the output's value read as a controller would.
void BM_ForwardTorch(benchmark::State& state) {
  torch::manual_seed(1);
  TorchMlp net = torch_actor();
  net->eval();
  const torch::InferenceMode inference;
  std::vector<torch::Tensor> inputs;
  for (int k = 0; k < 64; ++k) inputs.push_back(torch::rand({1, kStates}) * 2 - 1);
  const double peak = rlmpc_bench::peak_gflops<float>();
  std::size_t i = 0;
  for (auto _ : state) {
    const torch::Tensor y = net->forward(inputs[i++ & 63]);
    benchmark::DoNotOptimize(*y.data_ptr<float>());
  }
  rlmpc_bench::flop_counters(state, rlmpc_bench::forward_flops<Actor>(), peak);
}
// Process CPU time (all threads), so that work a library hands to a thread of its own (an
// OpenBLAS or OpenMP pool the settings above missed) is counted; on one thread it is the same.
BENCHMARK(BM_ForwardRlmpc)->Name("Forward/10-128-1/float/rlmpc")->MeasureProcessCPUTime();
BENCHMARK(BM_ForwardTorch)->Name("Forward/10-128-1/float/libtorch")->MeasureProcessCPUTime();

// ---- the DDPG update ----

// rlmpc: bench_rl's BM_DdpgUpdate (its make_learner's settings).
template <typename Critic, int Batch>
void BM_DdpgUpdateRlmpc(benchmark::State& state) {
  rlmpc::DdpgSettings<float> s;
  s.action_bound = kBound;
  s.warmup_steps = 0;
  s.gradient_clip_norm = kClipNorm;
  s.seed = 1;
  auto learner = rlmpc_bench::filled_learner<rlmpc::Ddpg<float, Actor, Critic, kCapacity, Batch>>(s, kCapacity);
  const double peak = rlmpc_bench::peak_gflops<float>();
  rlmpc_bench::time_updates(state, *learner);
  rlmpc_bench::flop_counters(state, rlmpc_bench::ddpg_update_flops<Actor, Critic>(Batch), peak);
}

// libtorch: the same update (see the top of this file), the learner's defaults from
// rlmpc::DdpgSettings so that both use the same discount, rates and tau.
class TorchDdpg {
 public:
  TorchDdpg(TorchMlp actor, TorchMlp critic, TorchMlp target_actor, TorchMlp target_critic, int batch)
      : actor_(actor), critic_(critic), target_actor_(target_actor), target_critic_(target_critic), batch_(batch),
        actor_optimizer_(actor_->parameters(), torch::optim::AdamOptions(defaults_.actor_learning_rate)),
        critic_optimizer_(critic_->parameters(), torch::optim::AdamOptions(defaults_.critic_learning_rate)) {
    const torch::NoGradGuard no_grad;
    copy_parameters(target_actor_, actor_);
    copy_parameters(target_critic_, critic_);
    actor_parameters_ = actor_->parameters();
    critic_parameters_ = critic_->parameters();
    target_actor_parameters_ = target_actor_->parameters();
    target_critic_parameters_ = target_critic_->parameters();
    fill_buffer();
  }

  void update() {
    // Columns of a row of the buffer: [s (10) | a (1) | r (1) | s' (10) | not done (1)].
    const torch::Tensor rows = buffer_.index_select(0, torch::randint(kCapacity, {batch_}, torch::kLong));
    const torch::Tensor state_action = rows.narrow(1, 0, kStates + 1);
    const torch::Tensor states = rows.narrow(1, 0, kStates);
    const torch::Tensor rewards = rows.narrow(1, kStates + 1, 1);
    const torch::Tensor next_states = rows.narrow(1, kStates + 2, kStates);
    const torch::Tensor not_done = rows.narrow(1, 2 * kStates + 2, 1);
    torch::Tensor targets;
    {
      const torch::NoGradGuard no_grad;
      const torch::Tensor next_q = target_critic_->forward(torch::cat({next_states, target_actor_->forward(next_states)}, 1));
      targets = rewards + defaults_.discount * not_done * next_q;
    }
    critic_optimizer_.zero_grad();
    torch::mse_loss(critic_->forward(state_action), targets).backward();
    torch::nn::utils::clip_grad_norm_(critic_parameters_, kClipNorm);
    critic_optimizer_.step();

    actor_optimizer_.zero_grad();
    const torch::Tensor objective = critic_->forward(torch::cat({states, actor_->forward(states)}, 1)).mean();
    (-objective).backward({}, c10::nullopt, false, actor_parameters_);
    torch::nn::utils::clip_grad_norm_(actor_parameters_, kClipNorm);
    actor_optimizer_.step();

    const torch::NoGradGuard no_grad;
    soft_update(target_actor_parameters_, actor_parameters_);
    soft_update(target_critic_parameters_, critic_parameters_);
  }

 private:
  static void copy_parameters(TorchMlp& to, TorchMlp& from) {
    auto target = to->parameters();
    auto source = from->parameters();
    for (std::size_t k = 0; k < target.size(); ++k) target[k].copy_(source[k]);
  }
  void soft_update(std::vector<torch::Tensor>& target, const std::vector<torch::Tensor>& source) const {
    for (std::size_t k = 0; k < target.size(); ++k) target[k].lerp_(source[k], defaults_.target_smoothing);
  }
  // As ddpg_fixture.hpp's: states ~ N(0, 1), actions within the bound, rewards in [-1, 0], an
  // episode end every 700 transitions.
  void fill_buffer() {
    const torch::Tensor states = torch::randn({kCapacity, kStates});
    const torch::Tensor actions = (torch::rand({kCapacity, 1}) * 2 - 1) * kBound;
    const torch::Tensor rewards = -torch::rand({kCapacity, 1});
    const torch::Tensor next_states = torch::randn({kCapacity, kStates});
    const torch::Tensor not_done =
        (torch::arange(kCapacity).remainder(700) != 699).to(torch::kFloat).unsqueeze(1);
    buffer_ = torch::cat({states, actions, rewards, next_states, not_done}, 1).contiguous();
  }

  const rlmpc::DdpgSettings<float> defaults_{};
  TorchMlp actor_, critic_, target_actor_, target_critic_;
  int64_t batch_;
  torch::optim::Adam actor_optimizer_;
  torch::optim::Adam critic_optimizer_;
  std::vector<torch::Tensor> actor_parameters_, critic_parameters_;
  std::vector<torch::Tensor> target_actor_parameters_, target_critic_parameters_;
  torch::Tensor buffer_;
};

template <typename Critic, int Batch>
void BM_DdpgUpdateTorch(benchmark::State& state) {
  torch::manual_seed(1);
  TorchDdpg learner(torch_actor(), torch_critic<Critic>(), torch_actor(), torch_critic<Critic>(), Batch);
  const double peak = rlmpc_bench::peak_gflops<float>();
  for (auto _ : state) learner.update();
  rlmpc_bench::flop_counters(state, rlmpc_bench::ddpg_update_flops<Actor, Critic>(Batch), peak);
}

#define RLMPC_TORCH_UPDATE_ROWS(Critic, name, Batch)                                                 \
  BENCHMARK(BM_DdpgUpdateRlmpc<Critic, Batch>)                                                       \
      ->Name("DdpgUpdate/" name "/batch_" #Batch "/rlmpc")                                         \
      ->MeasureProcessCPUTime()                                                                    \
      ->Unit(benchmark::kMicrosecond);                                                             \
  BENCHMARK(BM_DdpgUpdateTorch<Critic, Batch>)                                                       \
      ->Name("DdpgUpdate/" name "/batch_" #Batch "/libtorch")                                      \
      ->MeasureProcessCPUTime()                                                                    \
      ->Unit(benchmark::kMicrosecond)
RLMPC_TORCH_UPDATE_ROWS(Critic2, "critic_2x128", 64);
RLMPC_TORCH_UPDATE_ROWS(Critic2, "critic_2x128", 128);
RLMPC_TORCH_UPDATE_ROWS(Critic1, "critic_1x128", 64);
RLMPC_TORCH_UPDATE_ROWS(Critic1, "critic_1x128", 128);

BENCHMARK(rlmpc_bench::BM_FmaPeak<float>)->Name("Calibration/FmaPeak/float");

}  // namespace
