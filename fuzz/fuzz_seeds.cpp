// Writes a small valid agent checkpoint and league checkpoint into a folder, as the seed
// corpus of foos_fuzz_checkpoint: foos_fuzz_seeds DIR
#include <fmt/core.h>

#include <filesystem>

#include "rl/files/checkpoint_io.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    fmt::print(stderr, "usage: foos_fuzz_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::filesystem::create_directories(dir);
  foos::AgentCheckpoint c;
  c.role = "striker";
  c.channels = {"ball", "rods"};
  c.obs_dim = 3;
  c.action_space = "multi_discrete";
  c.action_nvec = {11, 11};
  c.params = {{"actor.0.weight", {2, 3}, {1, 2, 3, 4, 5, 6}}, {"actor.0.bias", {2}, {0, 1}}};
  c.adam_m = c.params;
  c.adam_v = c.params;
  c.adam_step = 3;
  c.obs_norm = {{0, 1, 2}, {1, 1, 1}, 10.0, true};
  c.ret_norm = {{0}, {2}, 5.0, true};
  c.ret_running = {0.5, -0.5};
  c.rng_state = {1, 2};
  c.samples = 4096;
  c.rollouts = 2;
  c.updates = 20;
  c.wall_s = 1.5;
  c.train_config_json = R"({"ppo":{"n_steps":2048}})";
  c.table_config_json = "{}";
  foos::save_agent_checkpoint(c, dir + "/agent.ckpt");
  foos::LeagueCheckpoint l;
  l.iteration = 1;
  l.strikers = {{"s0.ckpt", foos::sha256_hex("s", 1)}};
  l.goalkeepers = {{"g0.ckpt", foos::sha256_hex("g", 1)}, {"g1.ckpt", foos::sha256_hex("h", 1)}};
  l.striker_return = {1.0, -2.0};
  l.goal_rate = {0.5, 0.25};
  l.behind_striker_rate = {0.1, 0.2};
  l.episodes_per_pair = 100;
  l.striker_opponents = {1};
  l.goalkeeper_opponents = {0, 0};
  l.rng_state = {7};
  l.config_json = R"({"n":1})";
  foos::save_league_checkpoint(l, dir + "/league.league");
  return 0;
}
