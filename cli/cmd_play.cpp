// foos play --striker A --goalkeeper B [--task striker|game] --episodes N [--record FILE] [--json]
#include <fmt/core.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/episode_json.h"
#include "rl/agents/play.h"
#include "view/replay.h"

namespace foos::cli {

namespace {

Registrar reg("", [](CLI::App& app) {
  auto o = std::make_shared<PlayOptions>();
  auto json = std::make_shared<bool>(false);
  auto record = std::make_shared<std::string>();
  auto record_envs = std::make_shared<int>(1);
  CLI::App* c =
      app.add_subcommand("play", "Play evaluation episodes between a striker and a goalkeeper");
  c->add_option(
       "--striker", o->striker,
       "Striker: idle, random, tracker, a mixture such as tracker+random, or an agent checkpoint "
       "(foos train's agent.ckpt)")
      ->capture_default_str();
  c->add_option(
       "--goalkeeper", o->goalkeeper,
       "Goalkeeper: idle, random, tracker, a mixture, none (empty goal), or an agent checkpoint")
      ->capture_default_str();
  c->add_option("--task", o->task,
                "striker (section 4) or game (section 5); default: the task the checkpoints "
                "were trained in, striker for scripted policies")
      ->check(CLI::IsMember({"striker", "game"}));
  c->add_option("--episodes", o->episodes,
                "At least N episodes: every environment counts its first ceil(N / envs), so "
                "that long episodes count as often as short ones")
      ->check(CLI::Range(1L, 1L << 40))
      ->capture_default_str();
  c->add_option("--envs", o->envs, "Environments stepped in lockstep")
      ->check(CLI::Range(1, 1 << 22))
      ->capture_default_str();
  c->add_option("--seed", o->seed, "Seed (environments and policies)")->capture_default_str();
  c->add_option("--threads", o->threads, "Threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_option("--config", o->config,
                "Table config JSON (docs/config.md); default: the checkpoint's stored table");
  c->add_option("--record", *record,
                "Write a replay of environments [0, --record-envs) to this file");
  c->add_option("--record-envs", *record_envs, "How many environments --record records")
      ->capture_default_str();
  c->add_flag("--json", *json, "Print one JSON object instead of text");
  c->callback([o, json, record, record_envs] {
    const PlayResult r =
        record->empty() ? run_play(*o) : run_recorded_play(*o, *record, *record_envs).result;
    const EpisodeTally& t = r.tally;
    if (*json) {
      nlohmann::json j;
      j["task"] = r.task;
      j["striker"] = o->striker;
      j["goalkeeper"] = o->goalkeeper;
      j["envs"] = o->envs;
      j["seed"] = o->seed;
      j["steps"] = r.steps;
      put_episode_counts(j, t);
      j["goal_rate"] = t.goal_rate();
      j["goal_rate_ci95"] = {r.goal_rate_lo, r.goal_rate_hi};
      j["behind_striker_rate"] = t.behind_striker_rate();
      j["mean_return"] = t.mean_return(Role::striker);
      j["mean_episode_steps"] = t.mean_episode_steps();
      if (!record->empty()) j["record"] = *record;
      fmt::print("{}\n", j.dump());
      return;
    }
    fmt::print(
        "striker {} vs goalkeeper {} ({} task), {} episodes in {} steps of {} envs, seed {}\n",
        o->striker, o->goalkeeper, r.task, t.episodes, r.steps, o->envs, o->seed);
    fmt::print("  goal rate            {:.3f}  (95% Wilson interval {:.3f} to {:.3f})\n",
               t.goal_rate(), r.goal_rate_lo, r.goal_rate_hi);
    fmt::print("  behind-striker rate  {:.3f}\n", t.behind_striker_rate());
    fmt::print("  stopped / timeouts   {} / {}\n", t.stopped, t.timeouts);
    if (t.fouls[0] + t.fouls[1] > 0)
      fmt::print("  fouls (striker / goalkeeper)  {} / {}\n", t.fouls[int(Role::striker)],
                 t.fouls[int(Role::goalkeeper)]);
    fmt::print("  mean return          {:.4f}\n", t.mean_return(Role::striker));
    fmt::print("  mean episode length  {:.1f} steps ({:.2f} s)\n", t.mean_episode_steps(),
               t.mean_episode_steps() / 60.0);
    if (!record->empty()) fmt::print("  replay               {}\n", *record);
  });
});

}  // namespace

}  // namespace foos::cli
