// The league folder's files (docs/league.md): the agents of every iteration, league.league
// (the last completed phase), the sweeps' matrices, the chosen opponents, the agents'
// progress.csv and the cross-iteration ratings. Rank 0 owns the folder; every file is
// written atomically.
#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/policy_spec.h"
#include "rl/agents/stats.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/file_io.h"
#include "rl/league/league_run.h"

namespace foos {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string league_agent_path(int iteration, Role role, int index) {
  return fmt::format("iter-{}/{}s/{}-{}.ckpt", iteration, role_name(role), role_name(role), index);
}

void LeagueRun::save_agents(int iteration, const std::vector<std::string>* opponents) {
  for (Role role : {Role::striker, Role::goalkeeper}) {
    const int r = int(role);
    ens_.paths[r].clear();
    for (int i = 0; i < cfg_.ensemble; ++i) {
      const std::string rel = league_agent_path(iteration, role, i);
      ens_.paths[r].push_back(rel);
      if (!root()) continue;  // rank 0 owns the folder
      fs::create_directories(fs::path(path(rel)).parent_path());
      const std::string opp = opponents ? opponents[r][size_t(i)] : "";
      save_agent_checkpoint(checkpoint_of(ens_.agents[r][size_t(i)], role, opp), path(rel));
    }
  }
}

void LeagueRun::save_league(int iteration, const TournamentResult* sweep,
                            const OpponentChoice* choice) {
  LeagueCheckpoint l;
  l.iteration = iteration;
  for (int i = 0; i < cfg_.ensemble; ++i) {
    l.strikers.push_back(
        make_league_member(league_file(), path(ens_.paths[int(Role::striker)][size_t(i)])));
    l.goalkeepers.push_back(
        make_league_member(league_file(), path(ens_.paths[int(Role::goalkeeper)][size_t(i)])));
  }
  if (sweep) {
    l.striker_return = sweep->striker_return();
    l.goal_rate = sweep->goal_rate();
    l.behind_striker_rate = sweep->behind_striker_rate();
    l.episodes_per_pair = sweep->episodes_per_pair;
  }
  if (choice) {
    l.striker_opponents = choice->striker_opponents;
    l.goalkeeper_opponents = choice->goalkeeper_opponents;
    if (pooled()) {
      l.striker_candidates = candidates(Role::goalkeeper);
      l.goalkeeper_candidates = candidates(Role::striker);
    }
  }
  l.config_json = league_config_to_json(cfg_);
  save_league_checkpoint(l, league_file());
}

void LeagueRun::load_members(const LeagueCheckpoint& l) {
  if (int(l.strikers.size()) != cfg_.ensemble || int(l.goalkeepers.size()) != cfg_.ensemble)
    throw CheckpointError(fmt::format(
        "{}: holds {} strikers and {} goalkeepers, the config an ensemble of {}; resume with the "
        "league's own config.json",
        league_file(), l.strikers.size(), l.goalkeepers.size(), cfg_.ensemble));
  for (Role role : {Role::striker, Role::goalkeeper}) {
    const int r = int(role);
    ens_.agents[r].clear();
    ens_.paths[r].clear();
    for (const LeagueMember& m : role == Role::striker ? l.strikers : l.goalkeepers) {
      const AgentCheckpoint ck = load_league_member(league_file(), m);
      const std::string file = league_member_path(league_file(), m);
      expect_plays(ck, role, env_cfg_, file);
      ens_.agents[r].push_back(from_checkpoint(ck, file));
      ens_.paths[r].push_back(m.path);
    }
  }
}

void LeagueRun::write_matrix(const std::string& folder, int iteration, const TournamentResult& r,
                             const std::vector<std::string>& sn,
                             const std::vector<std::string>& gn) {
  fs::create_directories(path(folder));
  json j;
  j["iteration"] = iteration;
  j["episodes_per_pair"] = r.episodes_per_pair;
  j["strikers"] = sn;
  j["goalkeepers"] = gn;
  std::string csv =
      "striker,goalkeeper,mean_return,goal_rate,goal_rate_lo,goal_rate_hi,behind_striker_rate,"
      "mean_episode_steps,episodes\n";
  json pairs = json::array(), ret = json::array(), goal = json::array();
  for (int i = 0; i < r.strikers; ++i) {
    json rr = json::array(), gr = json::array();
    for (int k = 0; k < r.goalkeepers; ++k) {
      const EpisodeTally& t = r.at(i, k);
      json p = pair_summary(t, r.reward);
      const double lo = p["goal_rate_ci95"][0], hi = p["goal_rate_ci95"][1];
      p["striker"] = i;
      p["goalkeeper"] = k;
      pairs.push_back(p);
      rr.push_back(t.mean_return(Role::striker));
      gr.push_back(t.goal_rate());
      csv += fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{}\n", i, k,
                         t.mean_return(Role::striker), t.goal_rate(), lo, hi,
                         t.behind_striker_rate(), t.mean_episode_steps(), t.episodes);
    }
    ret.push_back(rr);
    goal.push_back(gr);
  }
  j["pairs"] = pairs;
  j["striker_return"] = ret;
  j["goal_rate"] = goal;
  write_text_atomic(path(folder + "/matrix.json"), j.dump(2) + "\n");
  write_text_atomic(path(folder + "/matrix.csv"), csv);
}

void LeagueRun::write_opponents(int iteration, const OpponentChoice& c) {
  const auto& sp = ens_.paths[int(Role::striker)];
  const auto& gp = ens_.paths[int(Role::goalkeeper)];
  const size_t k = size_t(opponents_per_agent());
  json o;
  o["striker_opponents"] = c.striker_opponents;
  o["goalkeeper_opponents"] = c.goalkeeper_opponents;
  o["strongest_opponents"] = cfg_.strongest_opponents;
  o["history_opponents"] = cfg_.history_opponents;
  // agent i's k strongest opponents, the strongest first ("opponent": the strongest), then
  // its h drawn ones
  auto entry = [&](const std::string& agent, Role opp, const std::vector<int>& index, int i) {
    json names = json::array();
    for (size_t r = 0; r < k; ++r) names.push_back(candidate_name(opp, index[size_t(i) * k + r]));
    return json{{"agent", agent}, {"opponent", names[0]}, {"opponents", names}};
  };
  for (int i = 0; i < cfg_.ensemble; ++i) {
    o["strikers"].push_back(entry(sp[size_t(i)], Role::goalkeeper, c.striker_opponents, i));
    o["goalkeepers"].push_back(entry(gp[size_t(i)], Role::striker, c.goalkeeper_opponents, i));
  }
  write_text_atomic(path(fmt::format("iter-{}/opponents.json", iteration)), o.dump(2) + "\n");
}

// Bradley-Terry ratings of the cross-iteration tournament: every entry's, and every
// iteration's mean per side (the ensembles' agents come first, iteration by iteration).
void LeagueRun::write_ratings(const TournamentResult& r, const std::vector<std::string>& sn,
                              const std::vector<int>& si, const std::vector<std::string>& gn,
                              const std::vector<int>& gi) {
  std::vector<int64_t> goals, games;
  for (const EpisodeTally& t : r.pairs) goals.push_back(t.goals), games.push_back(t.episodes);
  const std::vector<double> rating = bradley_terry_ratings(goals, games, r.strikers, r.goalkeepers);
  json j;
  j["strikers"] = json::array();
  j["goalkeepers"] = json::array();
  for (int i = 0; i < r.strikers; ++i)
    j["strikers"].push_back(
        {{"name", sn[size_t(i)]}, {"iteration", si[size_t(i)]}, {"rating", rating[size_t(i)]}});
  for (int k = 0; k < r.goalkeepers; ++k)
    j["goalkeepers"].push_back({{"name", gn[size_t(k)]},
                                {"iteration", gi[size_t(k)]},
                                {"rating", rating[size_t(r.strikers + k)]}});
  json mean = json::array();
  for (int k = 0; k <= cfg_.iterations; ++k) {
    double ms = 0, mg = 0;
    for (int i = 0; i < cfg_.ensemble; ++i) {
      ms += rating[size_t(k * cfg_.ensemble + i)];
      mg += rating[size_t(r.strikers + k * cfg_.ensemble + i)];
    }
    mean.push_back({{"iteration", k},
                    {"striker_rating", ms / cfg_.ensemble},
                    {"goalkeeper_rating", mg / cfg_.ensemble}});
  }
  j["iteration_mean_rating"] = mean;
  j["rating_scale"] =
      "Bradley-Terry on goals, Elo scale: P(striker scores) = 1 / (1 + 10^((R_g - R_s) / 400)); "
      "goalkeepers' mean 0";
  write_text_atomic(path("cross/ratings.json"), j.dump(2) + "\n");
}

// Every learner's progress.csv of iteration K (strikers first, as the learners are
// numbered): iter-K/progress/striker-I.csv and goalkeeper-I.csv; with `append`, the rows
// of a later phase of the iteration after those of the file.
void LeagueRun::write_progress(int iteration, const std::vector<std::string>& csv, bool append) {
  const std::string folder = fmt::format("iter-{}/progress", iteration);
  fs::create_directories(path(folder));
  const int n = cfg_.ensemble;
  for (int k = 0; k < int(csv.size()); ++k) {
    const Role role = k < n ? Role::striker : Role::goalkeeper;
    const std::string file =
        path(fmt::format("{}/{}-{}.csv", folder, role_name(role), k < n ? k : k - n));
    std::string text;
    if (append) {
      const std::vector<uint8_t> rows = read_file_bytes(file);
      text.assign(rows.begin(), rows.end());
    }
    write_text_atomic(file, text + csv[size_t(k)]);
  }
}

}  // namespace foos
