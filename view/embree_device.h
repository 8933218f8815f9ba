// The Embree device every ray query of foos runs on (docs/viewing.md, "Embree kernels").
//
// Embree picks its traversal kernels from the CPU at run time: on an AVX2 laptop it runs
// other code than on an AVX-512 machine. The device config string `isa=NAME` forces a set,
// so one machine can run (and the tests can check) every kernel set it has.
#pragma once

#include <embree3/rtcore.h>

#include <string>
#include <vector>

namespace foos {

// Embree's kernel sets, by the names its config string takes, narrowest first.
inline constexpr const char* kEmbreeIsas[] = {"sse4.2", "avx", "avx2", "avx512"};

// The kernel sets of kEmbreeIsas that this CPU can run.
std::vector<std::string> embree_isas_supported();

// The kernel set a device gets when none is asked for: $FOOS_EMBREE_ISA, else "auto"
// (Embree's own choice for this CPU).
std::string default_embree_isa();

// A new device for kernel set `isa` ("auto", "" = default_embree_isa(), or one of
// kEmbreeIsas). Throws std::invalid_argument naming the set and the ones this CPU has when
// it is unknown or unsupported, std::runtime_error when Embree cannot make the device.
RTCDevice new_embree_device(const std::string& isa);

// The kernel set that `isa` resolves to: "auto" and "" (with no $FOOS_EMBREE_ISA) give the
// widest set this CPU has, which is the one Embree picks by itself.
std::string resolved_embree_isa(const std::string& isa);

}  // namespace foos
