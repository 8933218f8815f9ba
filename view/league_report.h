// The league report (foos league, docs/league.md): DIR/report.html with the paper's Fig. 10
// (average cumulative reward per rollout of the goalkeepers and strikers over all games,
// bootstrapped 95% bands across the ensemble, game boundaries marked), a heat map of every
// iteration's round-robin matrix and of the final one, the cross-iteration table with its
// Bradley-Terry ratings, and GIFs of the final agents' matches.
#pragma once

#include <string>

namespace foos {

struct LeagueReportOptions {
  int gif_matches = 2;  // final striker i against final goalkeeper i, i < gif_matches
  int gif_width = 320, gif_height = 180;
  double gif_fps = 20;
};

// Records and renders the GIFs (DIR/replays/final-*.foosreplay and .gif) when missing, then
// writes DIR/report.html atomically; returns its path. Throws std::runtime_error naming the
// file when the league folder is incomplete.
std::string write_league_report(const std::string& dir, const LeagueReportOptions& opt = {});

}  // namespace foos
