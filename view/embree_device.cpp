#include "view/embree_device.h"

#include <fmt/core.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace foos {

namespace {

// What Embree's CPU check asks of each set (embree/common/sys/sysinfo.h: the SSE42, AVX,
// AVX2 and AVX512 (SKX) feature masks).
bool cpu_runs(const std::string& isa) {
  __builtin_cpu_init();
  if (isa == "sse4.2") return __builtin_cpu_supports("sse4.2") && __builtin_cpu_supports("popcnt");
  if (isa == "avx") return cpu_runs("sse4.2") && __builtin_cpu_supports("avx");
  if (isa == "avx2")
    return cpu_runs("avx") && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
           __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
  if (isa == "avx512")
    return cpu_runs("avx2") && __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  return false;
}

}  // namespace

std::vector<std::string> embree_isas_supported() {
  std::vector<std::string> out;
  for (const char* isa : kEmbreeIsas)
    if (cpu_runs(isa)) out.emplace_back(isa);
  return out;
}

std::string default_embree_isa() {
  const char* env = std::getenv("FOOS_EMBREE_ISA");
  return env && *env ? std::string(env) : std::string("auto");
}

std::string resolved_embree_isa(const std::string& isa_in) {
  const std::string isa = isa_in.empty() ? default_embree_isa() : isa_in;
  const std::vector<std::string> have = embree_isas_supported();
  if (isa == "auto") {
    if (have.empty())
      throw std::runtime_error("Embree needs at least SSE4.2, and this CPU does not have it");
    return have.back();
  }
  const bool known = std::any_of(std::begin(kEmbreeIsas), std::end(kEmbreeIsas),
                                 [&](const char* k) { return isa == k; });
  const std::string from_env = isa_in.empty() ? " (from FOOS_EMBREE_ISA)" : "";
  if (!known)
    throw std::invalid_argument(
        fmt::format("Embree kernel set '{}'{} is unknown: use auto or one of {}", isa, from_env,
                    fmt::join(kEmbreeIsas, ", ")));
  if (std::find(have.begin(), have.end(), isa) == have.end())
    throw std::invalid_argument(fmt::format(
        "Embree kernel set '{}'{} needs instructions this CPU lacks: it runs {} (or auto)", isa,
        from_env, fmt::join(have, ", ")));
  return isa;
}

RTCDevice new_embree_device(const std::string& isa) {
  const std::string asked = isa.empty() ? default_embree_isa() : isa;
  resolved_embree_isa(isa);  // throws for a set that is unknown or that this CPU lacks
  // "auto" leaves the choice to Embree, which takes the widest set it was built with.
  const std::string config = asked == "auto" ? "" : "isa=" + asked;
  RTCDevice d = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!d)
    throw std::runtime_error(
        fmt::format("Embree: cannot create a device (rtcNewDevice(\"{}\") failed)", config));
  return d;
}

}  // namespace foos
