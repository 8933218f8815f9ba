#include "rl/files/checkpoint_rotation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "rl/files/file_io.h"

namespace foos {

namespace fs = std::filesystem;

CheckpointRotation::CheckpointRotation(std::string dir, int keep_last)
    : dir_(std::move(dir)), keep_last_(keep_last) {
  if (keep_last_ < 1)
    throw CheckpointError(
        fmt::format("{}: keep_last is {}, expected >= 1 checkpoints to keep", dir_, keep_last_));
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw CheckpointError(
        fmt::format("{}: cannot create the checkpoint folder: {}", dir_, ec.message()));
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp.") != std::string::npos &&
        (name.rfind("ckpt-", 0) == 0 || name.rfind("best.", 0) == 0))
      fs::remove(e.path(), ec);
  }
  const std::string json_path = (fs::path(dir_) / "best.json").string();
  if (fs::exists(json_path)) {
    auto bytes = read_file_bytes(json_path);
    auto j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("score") || !j["score"].is_number())
      throw CheckpointError(fmt::format(
          "{}: expected {{\"score\": <number>, ...}}; delete the file to start a new best",
          json_path));
    best_score_ = j["score"].get<double>();
  }
  prune("");
}

std::string CheckpointRotation::file_name(int64_t rollouts) {
  return fmt::format("ckpt-{:09d}.ckpt", rollouts);
}

std::string CheckpointRotation::best_path() const {
  return (fs::path(dir_) / "best.ckpt").string();
}

std::string CheckpointRotation::save(const AgentCheckpoint& ckpt, std::optional<double> score) {
  if (score && !std::isfinite(*score))
    throw CheckpointError(fmt::format("{}: best score {} is not finite", dir_, *score));
  const std::string path = (fs::path(dir_) / file_name(ckpt.rollouts)).string();
  auto bytes = serialize_agent_checkpoint(ckpt, path);
  // The best first, the periodic checkpoint last: a resume starts from the last periodic
  // checkpoint, so whatever a kill interrupts here is computed again, bit for bit, with the
  // best of the rollouts before it on record. (Written the other way round, a kill after
  // ckpt-N but before best.json lost rollout N's score, and the resumed run could name
  // another best than a run that was never killed.) best.ckpt before its score: a kill in
  // between leaves a best.ckpt at least as good as best.json says.
  if (score && (!best_score_ || *score > *best_score_)) {
    write_file_atomic(best_path(), bytes.data(), bytes.size());
    std::string j = nlohmann::json{{"score", *score}, {"rollouts", ckpt.rollouts}}.dump() + "\n";
    write_file_atomic((fs::path(dir_) / "best.json").string(), j.data(), j.size());
    best_score_ = score;
  }
  write_file_atomic(path, bytes.data(), bytes.size());
  prune(path);
  return path;
}

// Oldest by rollouts first, never `keep` (a resume from an earlier checkpoint can write a
// smaller number than files already there).
void CheckpointRotation::prune(const std::string& keep) {
  auto files = list();
  size_t excess = files.size() > static_cast<size_t>(keep_last_)
                      ? files.size() - static_cast<size_t>(keep_last_)
                      : 0;
  for (const auto& f : files) {
    if (excess == 0) break;
    if (f == keep) continue;
    std::error_code ec;
    fs::remove(f, ec);
    if (ec)
      throw CheckpointError(fmt::format("{}: cannot delete old checkpoint: {}", f, ec.message()));
    --excess;
  }
}

std::vector<std::string> CheckpointRotation::periodic_checkpoints(const std::string& dir) {
  std::vector<std::pair<int64_t, std::string>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    // ckpt-<digits>.ckpt
    if (name.size() < 11 || name.rfind("ckpt-", 0) != 0 ||
        name.compare(name.size() - 5, 5, ".ckpt") != 0)
      continue;
    std::string digits = name.substr(5, name.size() - 10);
    if (digits.empty() || digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    found.emplace_back(std::stoll(digits), e.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

std::optional<std::string> CheckpointRotation::latest() const {
  auto files = list();
  if (files.empty()) return std::nullopt;
  return files.back();
}

std::vector<std::string> run_checkpoints(const std::string& run_dir) {
  std::vector<std::string> out;
  const fs::path fin = fs::path(run_dir) / "agent.ckpt";
  if (fs::exists(fin)) out.push_back(fin.string());
  const auto periodic =
      CheckpointRotation::periodic_checkpoints((fs::path(run_dir) / "checkpoints").string());
  if (!periodic.empty()) out.push_back(periodic.back());
  return out;
}

}  // namespace foos
