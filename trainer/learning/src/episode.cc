#include "fsrl/learning/episode.h"

#include <chrono>
#include <vector>

namespace fsrl::trainer {
namespace {

// Runs `f`, adding its wall clock to `*acc` if there is one.
template <typename F>
void timed(double* acc, F&& f) {
  if (!acc) {
    f();
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  f();
  *acc += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void start_episode(Task& task, Environment& env, Rng& start_rng, std::span<double> state) {
  task.reset(start_rng, env);
  task.observe(env);
  task.state(state);
}

Ending end_of_step(Task& task, const Environment& env, std::span<double> rewards, double& reward) {
  task.observe(env);
  reward = task.reward(rewards);
  return task.terminal() ? Ending::kTerminal : env.ended() ? Ending::kStepCap : Ending::kNone;
}

EpisodeResult run_episode(Task& task, Environment& env, Chooser& chooser, Rng& start_rng,
                          std::size_t num_dims, const EpisodeHooks& hooks) {
  EpisodeTimes* t = hooks.times;
  std::vector<double> state(num_dims), command(env.outputs().size()), actuated(command.size()),
      rewards(chooser.num_rewards());
  timed(t ? &t->task : nullptr, [&] { start_episode(task, env, start_rng, state); });
  timed(t ? &t->chooser : nullptr, [&] { chooser.begin(state, command); });
  if (hooks.on_state) hooks.on_state(state);
  EpisodeResult result;
  for (;;) {
    ++result.decisions;
    actuated = command;  // the chooser's own stays as it chose it
    timed(t ? &t->task : nullptr, [&] { task.actuate(actuated); });
    timed(t ? &t->environment : nullptr, [&] { env.step(actuated); });
    double r = 0;
    Ending ending = Ending::kNone;
    timed(t ? &t->task : nullptr, [&] {
      ending = end_of_step(task, env, rewards, r);
      if (ending == Ending::kNone || chooser.wants_state(ending)) task.state(state);
    });
    result.ret += r;
    if (hooks.after_step) hooks.after_step();
    timed(t ? &t->chooser : nullptr, [&] { chooser.next(rewards, state, ending, command); });
    if (ending != Ending::kNone) return result;
    if (hooks.on_state) hooks.on_state(state);
  }
}

}  // namespace fsrl::trainer
