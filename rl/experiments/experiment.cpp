// The paper's experiments as sets of foos train runs (rl/experiments/experiment.h,
// docs/experiments.md).
#include "rl/experiments/experiment.h"

#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "rl/agents/agent_checkpoint.h"
#include "rl/experiments/importance.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/checkpoint_rotation.h"
#include "rl/files/file_io.h"
#include "rl/nets/seeds.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/trainer.h"

namespace foos {

namespace {

namespace fs = std::filesystem;

// The experiments as data: per experiment, the training-config keys over the paper preset
// that its variants share ("train"), and per variant its own keys and observation channels.
// Section 4.3's setup (Table 4), which the observation experiments use: a continuous
// two-dimensional action space, lr 3e-5, [64, 64].
constexpr const char* kExperiments = R"json([
  {"name": "obs-players", "figures": "Fig. 3", "paper_rollouts": 1050,
   "description": "Observation space: the initial space (own rod, ball) against the same plus the player positions of the rod",
   "train": {"action_space": "continuous", "learning_rate": 3e-5, "actor_layers": [64, 64], "critic_layers": [64, 64]},
   "variants": [
     {"name": "initial", "label": "initial (own_rod, ball)", "channels": ["own_rod", "ball"]},
     {"name": "players", "label": "players (own_rod, player_positions, ball)", "channels": ["own_rod", "player_positions", "ball"]}]},
  {"name": "obs-importance", "figures": "Fig. 4", "paper_rollouts": 1050, "importance_test": true,
   "description": "Dropout permutation test: the players space trained with its raw observations recorded as histograms, then each channel of every final agent replaced by draws from them; importance score = perturbed - unperturbed mean return",
   "train": {"action_space": "continuous", "learning_rate": 3e-5, "actor_layers": [64, 64], "critic_layers": [64, 64], "record_obs_histograms": true},
   "variants": [
     {"name": "players", "label": "players (own_rod, player_positions, ball)", "channels": ["own_rod", "player_positions", "ball"]}]},
  {"name": "obs-drop-worst", "figures": "Fig. 5", "paper_rollouts": 1050, "drop_worst": true,
   "description": "Observation space: the players space against the same without the channel with the worst importance score of an obs-importance result (--importance)",
   "train": {"action_space": "continuous", "learning_rate": 3e-5, "actor_layers": [64, 64], "critic_layers": [64, 64]},
   "variants": [
     {"name": "full", "label": "full (own_rod, player_positions, ball)", "channels": ["own_rod", "player_positions", "ball"]}]},
  {"name": "obs-binary", "figures": "Fig. 6", "paper_rollouts": 1050,
   "description": "Observation space: the players space against the same plus the binary channels contact and in_range",
   "train": {"action_space": "continuous", "learning_rate": 3e-5, "actor_layers": [64, 64], "critic_layers": [64, 64]},
   "variants": [
     {"name": "players", "label": "players (own_rod, player_positions, ball)", "channels": ["own_rod", "player_positions", "ball"]},
     {"name": "binary", "label": "players + contact, in_range", "channels": ["own_rod", "player_positions", "ball", "contact", "in_range"]}]},
  {"name": "action-space", "figures": "Figs. 7 and 8", "paper_rollouts": 2100,
   "description": "Action space: continuous [-1, 1]^2 against multi-discrete [11, 11], with lr 3e-5 and [64, 64] (Fig. 7) and with lr 3e-4 and [128, 128] (Fig. 8)",
   "variants": [
     {"name": "continuous-lr3e-5", "label": "continuous, lr 3e-5, [64, 64]", "group": "lr 3e-5, [64, 64] (Fig. 7)",
      "train": {"action_space": "continuous", "learning_rate": 3e-5, "actor_layers": [64, 64], "critic_layers": [64, 64]}},
     {"name": "multi-discrete-lr3e-5", "label": "multi-discrete, lr 3e-5, [64, 64]", "group": "lr 3e-5, [64, 64] (Fig. 7)",
      "train": {"action_space": "multi_discrete", "learning_rate": 3e-5, "actor_layers": [64, 64], "critic_layers": [64, 64]}},
     {"name": "continuous-lr3e-4", "label": "continuous, lr 3e-4, [128, 128]", "group": "lr 3e-4, [128, 128] (Fig. 8)",
      "train": {"action_space": "continuous", "learning_rate": 3e-4, "actor_layers": [128, 128], "critic_layers": [128, 128]}},
     {"name": "multi-discrete-lr3e-4", "label": "multi-discrete, lr 3e-4, [128, 128]", "group": "lr 3e-4, [128, 128] (Fig. 8)",
      "train": {"action_space": "multi_discrete", "learning_rate": 3e-4, "actor_layers": [128, 128], "critic_layers": [128, 128]}}]}
])json";

ExperimentDef experiment_from_json(const nlohmann::json& j) {
  ExperimentDef e;
  e.name = j.at("name");
  e.figures = j.at("figures");
  e.description = j.at("description");
  e.paper_rollouts = j.at("paper_rollouts");
  e.importance_test = j.value("importance_test", false);
  e.drop_worst = j.value("drop_worst", false);
  const nlohmann::json shared = j.value("train", nlohmann::json::object());
  for (const nlohmann::json& v : j.at("variants")) {
    ExperimentVariant x;
    x.name = v.at("name");
    x.label = v.at("label");
    x.group = v.value("group", "");
    x.channels = v.value("channels", std::vector<std::string>{});
    x.train = shared;
    x.train.update(v.value("train", nlohmann::json::object()));
    e.variants.push_back(x);
  }
  return e;
}

}  // namespace

std::string read_experiment_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ExperimentError(fmt::format("{}: cannot be read", path));
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const std::vector<ExperimentDef>& experiments() {
  static const std::vector<ExperimentDef> defs = [] {
    std::vector<ExperimentDef> d;
    for (const nlohmann::json& j : nlohmann::json::parse(kExperiments))
      d.push_back(experiment_from_json(j));
    return d;
  }();
  return defs;
}

const ExperimentDef& find_experiment(const std::string& name) {
  std::vector<std::string> names;
  for (const auto& e : experiments()) {
    if (e.name == name) return e;
    names.push_back(e.name);
  }
  throw ExperimentError(
      fmt::format("unknown experiment '{}'; available: {}", name, fmt::join(names, ", ")));
}

nlohmann::json ExperimentPlan::to_json() const {
  nlohmann::json j = {{"experiment", experiment},
                      {"budget", budget},
                      {"samples", samples},
                      {"seeds", seeds},
                      {"eval_episodes", eval_episodes}};
  if (!drop_channel.empty()) {
    j["drop_channel"] = drop_channel;
    j["importance"] = importance;
  }
  return j;
}

std::vector<ExperimentVariant> plan_variants(const ExperimentDef& def, const ExperimentPlan& plan) {
  if (!def.drop_worst) return def.variants;
  if (plan.drop_channel.empty())
    throw ExperimentError(fmt::format(
        "experiment {}: no channel to drop; give --importance DIR (a finished foos experiment "
        "obs-importance)",
        def.name));
  ExperimentVariant full = def.variants.at(0), without = full;
  without.channels.clear();
  for (const auto& c : full.channels)
    if (c != plan.drop_channel) without.channels.push_back(c);
  if (without.channels.size() + 1 != full.channels.size())
    throw ExperimentError(fmt::format("experiment {}: channel '{}' is not one of {}", def.name,
                                      plan.drop_channel, fmt::join(full.channels, ", ")));
  without.name = "without-" + plan.drop_channel;
  without.label =
      fmt::format("without {} ({})", plan.drop_channel, fmt::join(without.channels, ", "));
  return {full, without};
}

int64_t budget_samples(const ExperimentDef& def, const std::string& budget,
                       int64_t samples_override) {
  const int64_t rollout = train_preset("paper").rollout_transitions();
  int64_t s = 0;
  if (budget == "quick")
    s = kQuickRollouts * rollout;
  else if (budget == "paper")
    s = def.paper_rollouts * rollout;
  else
    throw ExperimentError(fmt::format("--budget {}: use quick or paper", budget));
  return samples_override > 0 ? samples_override : s;
}

TrainConfig variant_config(const ExperimentVariant& v, int64_t samples,
                           const std::string& table_path) {
  TrainConfig c;
  try {
    c = parse_train_config(v.train.dump(), "experiment variant " + v.name, train_preset("paper"));
  } catch (const TrainConfigError& e) {
    throw ExperimentError(e.what());
  }
  c.table = table_path;
  c.samples = samples;
  const int64_t rollouts = (samples + c.rollout_transitions() - 1) / c.rollout_transitions();
  // about ten checkpoints per run, so that a killed run loses little
  c.checkpoint_every_rollouts = int(std::clamp<int64_t>(rollouts / 10, 1, 100));
  validate(c, "experiment variant " + v.name);
  return c;
}

std::string variant_table_json(const ExperimentVariant& v) {
  if (v.channels.empty()) return "";
  return nlohmann::json{{"observation", {{"channels", v.channels}}}}.dump(2) + "\n";
}

ExperimentRun::State run_state(const std::string& run_dir, const ExperimentPlan& plan,
                               int64_t* samples_done) {
  int64_t done = 0;
  const std::vector<std::string> saved = run_checkpoints(run_dir);
  for (const std::string& c : saved) done = std::max(done, load_agent_checkpoint(c).samples);
  if (samples_done) *samples_done = done;
  if (saved.empty()) return ExperimentRun::State::fresh;
  const fs::path fin = fs::path(run_dir) / "agent.ckpt";
  if (fs::exists(fin) && load_agent_checkpoint(fin.string()).samples >= plan.samples) {
    // a run killed after its final checkpoint can miss the files written after it
    const bool eval_missing =
        plan.eval_episodes > 0 && !fs::exists(fs::path(run_dir) / "eval.json");
    const bool report_missing = plan.report && !fs::exists(fs::path(run_dir) / "report.html");
    return eval_missing || report_missing ? ExperimentRun::State::evaluate
                                          : ExperimentRun::State::done;
  }
  return ExperimentRun::State::resume;
}

ExperimentPlan load_plan(const std::string& dir) {
  const std::string path = (fs::path(dir) / "experiment.json").string();
  if (!fs::exists(path))
    throw ExperimentError(
        fmt::format("{}: no experiment.json (not a foos experiment folder)", dir));
  ExperimentPlan p;
  try {
    const auto j = nlohmann::json::parse(read_experiment_file(path));
    p.experiment = j.at("experiment").get<std::string>();
    p.budget = j.at("budget").get<std::string>();
    p.samples = j.at("samples").get<int64_t>();
    p.seeds = j.at("seeds").get<std::vector<uint64_t>>();
    p.eval_episodes = j.at("eval_episodes").get<int>();
    if (j.contains("drop_channel")) {
      p.drop_channel = j.at("drop_channel").get<std::string>();
      p.importance = j.value("importance", std::string());
    }
  } catch (const nlohmann::json::exception& e) {
    throw ExperimentError(fmt::format("{}: {}", path, e.what()));
  }
  return p;
}

std::vector<ExperimentRun> prepare_experiment(const std::string& dir, const ExperimentPlan& plan) {
  const ExperimentDef& def = find_experiment(plan.experiment);
  const fs::path root(dir);
  const std::string plan_path = (root / "experiment.json").string();
  if (fs::exists(plan_path)) {
    const nlohmann::json old = load_plan(dir).to_json(), now = plan.to_json();
    for (const char* key :
         {"experiment", "budget", "samples", "seeds", "eval_episodes", "drop_channel"})
      if (old.value(key, nlohmann::json()) != now.value(key, nlohmann::json()))
        throw ExperimentError(fmt::format(
            "{} holds another experiment: key '{}' of {} is {}, this command asks for {}; use "
            "another --out DIR, or repeat that experiment's options to resume it",
            dir, key, plan_path, old.value(key, nlohmann::json()).dump(),
            now.value(key, nlohmann::json()).dump()));
  } else if (fs::exists(root) && !fs::is_empty(root)) {
    throw ExperimentError(fmt::format(
        "{} is not empty and holds no experiment.json; use an empty or new --out DIR", dir));
  }
  fs::create_directories(root);
  write_text_atomic(plan_path, plan.to_json().dump(2) + "\n");
  std::vector<ExperimentRun> runs;
  for (const ExperimentVariant& v : plan_variants(def, plan)) {
    const fs::path vdir = root / v.name;
    fs::create_directories(vdir);
    // the table by its path relative to DIR, the working folder of every run (on any rank),
    // so that a run's files do not depend on the folder or the machine it ran in
    std::string table;
    if (const std::string t = variant_table_json(v); !t.empty()) {
      table = v.name + "/table-config.json";
      write_text_atomic((root / table).string(), t);
    }
    const std::string config = (vdir / "train-config.json").string();
    write_text_atomic(config, train_config_to_json(variant_config(v, plan.samples, table)) + "\n");
    for (uint64_t s : plan.seeds) {
      ExperimentRun r;
      r.variant = v.name;
      r.seed = s;
      r.dir = (vdir / fmt::format("seed-{}", s)).string();
      r.config = config;
      r.rel_dir = v.name + fmt::format("/seed-{}", s);
      r.rel_config = v.name + "/train-config.json";
      r.state = run_state(r.dir, plan, &r.samples_done);
      runs.push_back(r);
    }
  }
  return runs;
}

}  // namespace foos
