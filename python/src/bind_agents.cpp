// _Agent (foos.load_agent), _tournament (foos.tournament) and _plan (foos.plan).
#include <fmt/core.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <type_traits>

#include "cli/progress.h"
#include "python/src/arrays.h"
#include "python/src/bindings.h"
#include "rl/agents/agent.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/files/checkpoint_io.h"
#include "rl/league/tournament.h"
#include "rl/search/demonstrations.h"
#include "rl/train/plan_setup.h"

namespace foos::py {

namespace {

// A checkpoint's agent played frozen, as foos play and the league's opponents play it
// (FrozenPolicy): the mode when deterministic, else a sample from its own stream.
class AgentHandle {
 public:
  AgentHandle(const std::string& path, uint64_t seed) : path_(path) {
    ckpt_ = load_agent_checkpoint(path);
    Agent a = from_checkpoint(ckpt_, path);
    mode_ = std::make_unique<FrozenPolicy>(a, seed, true);
    sample_ = std::make_unique<FrozenPolicy>(std::move(a), seed, false);
  }
  const AgentCheckpoint& checkpoint() const { return ckpt_; }
  const std::string& path() const { return path_; }
  int obs_dim() const { return mode_->obs_dim(); }
  bool discrete() const { return ckpt_.action_space == "multi_discrete"; }

  pyb::array act(pyb::handle obs_in, bool deterministic) {
    pyb::array a = pyb::array::ensure(obs_in);
    if (!a || a.ndim() != 2 || a.shape(1) != obs_dim())
      throw pyb::value_error(fmt::format(
          "{}: observations must be an array of shape (n, {}) (the {}'s observation size)", path_,
          obs_dim(), ckpt_.role));
    const char kind = a.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u')
      throw pyb::type_error(fmt::format("{}: observations must be a float array, got dtype {}",
                                        path_, std::string(pyb::str(a.dtype()))));
    auto obs = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(a);
    const int n = int(obs.shape(0));
    const float* o = obs.data();
    for (size_t j = 0; j < size_t(n) * size_t(obs_dim()); ++j)
      if (!std::isfinite(o[j]))
        throw pyb::value_error(
            fmt::format("{}: observation {} value {} is {}; observations must "
                        "be finite",
                        path_, j / size_t(obs_dim()), j % size_t(obs_dim()), o[j]));
    FrozenPolicy& p = deterministic ? *mode_ : *sample_;
    return discrete() ? act_into<int32_t>(p, o, n) : act_into<float>(p, o, n);
  }

 private:
  // [n][2] bins (T = int32_t) or commands (float) into a new array: its pointer is taken
  // with the GIL held; the policy's scratch and random stream serve one call at a time
  template <class T>
  pyb::array act_into(FrozenPolicy& p, const float* obs, int n) {
    pyb::array_t<T> out{std::vector<pyb::ssize_t>{n, 2}};
    T* data = out.mutable_data();
    {
      pyb::gil_scoped_release unlocked;
      const std::lock_guard<std::mutex> one_call(mutex_);
      if constexpr (std::is_same_v<T, int32_t>)
        p.act(obs, n, data, nullptr);
      else
        p.act(obs, n, nullptr, data);
    }
    return std::move(out);
  }

  std::string path_;
  AgentCheckpoint ckpt_;
  std::unique_ptr<FrozenPolicy> mode_, sample_;
  std::mutex mutex_;
};

// The demonstrations as arrays: every episode's steps one after another.
pyb::dict demos_dict(const Demonstrations& d, int not_reproduced) {
  const int64_t steps = d.total_steps();
  using Shape = std::vector<pyb::ssize_t>;
  const pyb::ssize_t n = pyb::ssize_t(steps), episodes = pyb::ssize_t(d.episodes.size());
  pyb::array_t<float> obs{Shape{n, pyb::ssize_t(d.obs_dim)}};
  pyb::array_t<float> rewards{Shape{n}};
  pyb::array_t<int32_t> lengths{Shape{episodes}};
  pyb::array_t<uint8_t> events{Shape{episodes}};
  const bool discrete = d.action_space == ActionSpace::multi_discrete;
  pyb::array actions = discrete ? pyb::array(pyb::array_t<int32_t>{Shape{n, 2}})
                                : pyb::array(pyb::array_t<float>{Shape{n, 2}});
  int64_t at = 0;
  for (size_t e = 0; e < d.episodes.size(); ++e) {
    const DemoEpisode& ep = d.episodes[e];
    const int64_t n = ep.steps();
    std::copy(ep.obs.begin(), ep.obs.end(), obs.mutable_data() + at * d.obs_dim);
    std::copy(ep.rewards.begin(), ep.rewards.end(), rewards.mutable_data() + at);
    if (discrete)
      std::copy(ep.bins.begin(), ep.bins.end(),
                static_cast<int32_t*>(actions.mutable_data()) + 2 * at);
    else
      std::copy(ep.actions.begin(), ep.actions.end(),
                static_cast<float*>(actions.mutable_data()) + 2 * at);
    lengths.mutable_data()[e] = int32_t(n);
    events.mutable_data()[e] = ep.events;
    at += n;
  }
  pyb::dict out;
  out["obs"] = obs;
  out["actions"] = actions;
  out["rewards"] = rewards;
  out["episode_lengths"] = lengths;
  out["episode_events"] = events;
  out["channels"] = d.channels;
  out["action_space"] = std::string(action_space_name(d.action_space));
  out["opponent"] = d.opponent;
  out["not_reproduced"] = not_reproduced;  // solved plans that did not replay to their goal
  return out;
}

}  // namespace

void bind_agents(pyb::module_& m) {
  pyb::class_<AgentHandle>(m, "_Agent")
      .def(pyb::init<const std::string&, uint64_t>(), pyb::arg("path"), pyb::arg("seed"))
      .def_property_readonly("path", &AgentHandle::path)
      .def_property_readonly("role", [](const AgentHandle& a) { return a.checkpoint().role; })
      .def_property_readonly("channels",
                             [](const AgentHandle& a) { return a.checkpoint().channels; })
      .def_property_readonly("obs_dim", &AgentHandle::obs_dim)
      .def_property_readonly("action_space",
                             [](const AgentHandle& a) { return a.checkpoint().action_space; })
      .def_property_readonly("action_nvec",
                             [](const AgentHandle& a) { return a.checkpoint().action_nvec; })
      .def_property_readonly("samples", [](const AgentHandle& a) { return a.checkpoint().samples; })
      .def("act", &AgentHandle::act, pyb::arg("obs"), pyb::arg("deterministic") = true);

  m.def(
      "_tournament",
      [](const std::vector<std::string>& strikers, const std::vector<std::string>& goalkeepers,
         int episodes, uint64_t seed, int threads, const std::string& config_json,
         const std::string& config_source, bool play_style) {
        const EnvConfig cfg =
            config_json.empty() ? EnvConfig{} : parse_config(config_json, config_source);
        TournamentOptions opt;
        opt.episodes_per_pair = episodes;
        opt.seed = seed;
        opt.threads = threads;
        opt.play_style = play_style;
        std::string out;
        {
          pyb::gil_scoped_release unlocked;
          const TournamentResult r = run_named_tournament(cfg, strikers, goalkeepers, opt, "");
          out = tournament_json(r, strikers, goalkeepers).dump();
        }
        return out;
      },
      pyb::arg("strikers"), pyb::arg("goalkeepers"), pyb::arg("episodes"), pyb::arg("seed"),
      pyb::arg("threads"), pyb::arg("config_json"), pyb::arg("config_source"),
      pyb::arg("play_style") = false);

  m.def(
      "_plan",
      [](const std::string& preset, const std::string& config_json,
         const std::string& config_source, const std::string& opponent,
         const std::string& action_space, int spawns, uint64_t seed, int population, int horizon,
         int iterations, int demos_per_spawn, bool simplify, int threads,
         std::optional<std::vector<float>> ball, const std::string& demos_path, bool want_demos,
         bool quiet, const std::string& prior, std::optional<double> prior_probability,
         std::optional<double> change_cost) {
        TrainConfig base = train_preset(preset);
        if (!config_json.empty()) {
          const std::string table = base.table;
          base = parse_train_config(config_json, config_source, base);
          // a file's relative table is the one beside it (load_train_config's rule)
          if (base.table != table) base.table = table_beside_config(base.table, config_source);
        }
        const PlanSetup setup = plan_setup(base, opponent, action_space, seed, "opponent");
        if (spawns < 1) throw std::invalid_argument("spawns must be at least 1");
        const std::vector<BallStart> starts =
            ball ? std::vector<BallStart>{ball_start(*ball, "ball")}
                 : sample_spawns(setup.env, spawns, seed);
        PlanConfig pc;
        pc.population = population, pc.horizon = horizon, pc.iterations = iterations;
        pc.goals_kept = demos_per_spawn, pc.simplify = simplify, pc.threads = threads;
        pc.seed = seed;
        // None: foos plan's own (PlanConfig's)
        if (prior_probability) pc.prior_probability = *prior_probability;
        if (change_cost) pc.change_cost = *change_cost;
        if (!prior.empty() && ball)
          throw std::invalid_argument("prior: search from the training spawns (leave out ball)");
        if (!prior.empty() && (simplify || demos_per_spawn != 1))
          throw std::invalid_argument(
              "prior keeps one goal per spawn, the smallest change to the agent's play: leave "
              "out simplify and demos_per_spawn");
        std::string summary;
        std::optional<Demonstrations> demos;
        int lost = 0;
        {
          pyb::gil_scoped_release unlocked;
          cli::PlanProgress progress(quiet, starts.size());
          const auto report = [&](int i, const SpawnPlan& p) { progress.report(i, p); };
          const PlanOutcome o =
              prior.empty() ? search_spawns(setup, starts, pc, report)
                            : search_from_prior(setup, prior, spawns, seed, pc, "prior", report);
          summary = o.summary.dump();
          if (want_demos || !demos_path.empty()) {
            demos = record_demonstrations(setup.env, o.plans, setup.factory(), setup.opponent_name,
                                          &lost);
            demos->created_by = "foos.plan (Python)";
            if (!demos_path.empty()) save_demonstrations(demos_path, *demos);
          }
        }
        pyb::object d =
            want_demos ? pyb::object(demos_dict(*demos, lost)) : pyb::object(pyb::none());
        return pyb::make_tuple(summary, d);
      },
      pyb::arg("preset"), pyb::arg("config_json"), pyb::arg("config_source"), pyb::arg("opponent"),
      pyb::arg("action_space"), pyb::arg("spawns"), pyb::arg("seed"), pyb::arg("population"),
      pyb::arg("horizon"), pyb::arg("iterations"), pyb::arg("demos_per_spawn"),
      pyb::arg("simplify"), pyb::arg("threads"), pyb::arg("ball"), pyb::arg("demos_path"),
      pyb::arg("want_demos"), pyb::arg("quiet"), pyb::arg("prior") = "",
      pyb::arg("prior_probability") = pyb::none(), pyb::arg("change_cost") = pyb::none());
}

}  // namespace foos::py
