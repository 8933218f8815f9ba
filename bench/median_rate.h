// Median throughput of a repeated piece of work: calibrates how many calls fill a window of
// seconds / repeats, then times `repeats` such windows and returns the median rate.
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

namespace foos::bench {

// run(n) performs n calls; each call processes `items` items (environment steps...).
template <class Run>
double median_rate(Run&& run, double items, double seconds, int repeats) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  long calls = 1;
  while (true) {  // double until one batch of calls takes 50 ms, then scale to the window
    run(calls);
    double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (dt > 0.05) {
      calls = std::max<long>(1, long(calls / dt * seconds / repeats));
      break;
    }
    calls *= 2;
    t0 = Clock::now();
  }
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    auto a = Clock::now();
    run(calls);
    rates.push_back(double(calls) * items /
                    std::chrono::duration<double>(Clock::now() - a).count());
  }
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

}  // namespace foos::bench
