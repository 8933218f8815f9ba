// libFuzzer target: the agent and league loaders on arbitrary bytes. Any input must either
// load or throw CheckpointError; anything else (a crash, a sanitizer report, another
// exception) is a bug. The unchecked parsers skip the checksum so that mutated inputs reach
// the verifier-passed shape checks, which a checksum would otherwise shield from the fuzzer.
#include <cstddef>
#include <cstdint>
#include <optional>

#include "rl/files/checkpoint_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace foos;
  auto attempt = [&](auto parse) {
    try {
      parse(data, size, "fuzz");
    } catch (const CheckpointError&) {
    }
  };
  attempt(parse_agent_checkpoint);
  attempt(parse_league_checkpoint);
  attempt(detail::parse_agent_checkpoint_unchecked);
  attempt(detail::parse_league_checkpoint_unchecked);
  // Whatever loads unchecked passed validation, so it must serialise again: an exception
  // here escapes and libFuzzer reports it.
  std::optional<AgentCheckpoint> c;
  try {
    c = detail::parse_agent_checkpoint_unchecked(data, size, "fuzz");
  } catch (const CheckpointError&) {
  }
  if (c) serialize_agent_checkpoint(*c);
  std::optional<LeagueCheckpoint> l;
  try {
    l = detail::parse_league_checkpoint_unchecked(data, size, "fuzz");
  } catch (const CheckpointError&) {
  }
  if (l) serialize_league_checkpoint(*l);
  return 0;
}
