#include "rl/train/train_progress.h"

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

namespace foos {

const char* const kProgressCsvHeader =
    "samples,wall_s,mean_return,goal_rate,behind_striker_rate,mean_episode_steps,episodes,"
    "rollout/ep_rew_mean,rollout/ep_len_mean,train/policy_gradient_loss,train/value_loss,"
    "train/entropy_loss,train/approx_kl,train/clip_fraction,train/explained_variance,"
    "train/learning_rate,train/loss,train/n_updates,train/clip_range,train/clip_range_vf,"
    "train/std,train/grad_norm,time/fps,sim_s,inference_s,update_s\n";

namespace {
std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{:.8g}", v) : "nan";
}

}  // namespace

std::string progress_csv_row(const RolloutReport& r, Role role) {
  const auto& e = r.episodes;
  const auto& p = r.ppo;
  const double dt = r.sim_s + r.inference_s + r.update_s;
  std::vector<std::string> f = {fmt::format("{}", r.samples),
                                num(r.wall_s),
                                num(e.mean_return(role)),
                                num(e.goal_rate()),
                                num(e.behind_striker_rate()),
                                num(e.mean_episode_steps()),
                                fmt::format("{}", e.episodes),
                                num(r.ep_rew_mean),
                                num(r.ep_len_mean),
                                num(p.policy_gradient_loss),
                                num(p.value_loss),
                                num(p.entropy_loss),
                                num(p.approx_kl),
                                num(p.clip_fraction),
                                num(p.explained_variance),
                                num(p.learning_rate),
                                num(p.loss),
                                fmt::format("{}", p.n_updates),
                                num(p.clip_range),
                                num(p.clip_range_vf),
                                num(p.std),
                                num(p.grad_norm),
                                num(dt > 0 ? r.rollout_samples / dt : std::nan("")),
                                num(r.sim_s),
                                num(r.inference_s),
                                num(r.update_s)};
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s + "\n";
}

}  // namespace foos
