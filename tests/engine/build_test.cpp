// What the build itself must hold, checked on the foos binary.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

namespace {

// The parameter list of a demangled function name: from the '(' that matches its last ')'.
std::string params_of(const std::string& name) {
  const size_t close = name.rfind(')');
  if (close == std::string::npos) return "";
  int depth = 0;
  for (size_t i = close + 1; i-- > 0;) {
    depth += name[i] == ')' ? 1 : name[i] == '(' ? -1 : 0;
    if (depth == 0) return name.substr(i, close + 1 - i);
  }
  return "";
}

// The parameters of a parameter list "(a, b<c, d>, e)" at its top level, trimmed.
std::vector<std::string> split_params(const std::string& list) {
  std::vector<std::string> out;
  if (list.size() < 2) return out;
  int depth = 0;
  std::string cur;
  for (size_t i = 1; i + 1 < list.size(); ++i) {
    const char ch = list[i];
    depth += (ch == '<' || ch == '(') ? 1 : (ch == '>' || ch == ')') ? -1 : 0;
    if (ch == ',' && depth == 0) {
      out.push_back(cur);
      cur.clear();
    } else if (!(cur.empty() && ch == ' ')) {
      cur += ch;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  for (std::string& p : out)
    while (!p.empty() && p.back() == ' ') p.pop_back();
  return out;
}

// -Wno-psabi (CMakeLists.txt) silences clang's note that passing a 16- or 32-lane value by
// value changes the ABI without avx512f. That matters only where such a value crosses a
// function boundary that is really called: here none may, the lane kernels are inlined.
// nm lists every function emitted out of line; none of ours may take a lane vector (or a
// struct of them) by value. References and pointers pass an address, whatever it holds.
TEST(Build, NoLaneValueCrossesAFunctionBoundary) {
#ifdef FOOS_SANITIZE_BUILD
  // The sanitizers' build (RelWithDebInfo, instrumented) inlines less; the claim is about the
  // release builds, where CI runs this test on both instruction sets.
  GTEST_SKIP() << "the sanitizer build does not inline every kernel; checked in the release builds";
#endif
  const std::string cmd = std::string("nm -C --defined-only ") + FOOS_BIN + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::array<char, 8192> buf;
  std::vector<std::string> offenders;
  size_t functions = 0;
  while (std::fgets(buf.data(), int(buf.size()), p)) {
    const std::string line = buf.data();
    // "ADDRESS TYPE NAME": text symbols (t, T, w, W) are functions
    const size_t sp = line.find(' ');
    if (sp == std::string::npos || line.size() < sp + 3 || line[sp + 2] != ' ') continue;
    if (std::string("tTwW").find(line[sp + 1]) == std::string::npos) continue;
    ++functions;
    const std::string name = line.substr(sp + 3);
    if (name.compare(0, 7, "Eigen::") == 0) continue;  // Eigen's kernels: scalar arguments
    for (const std::string& param : split_params(params_of(name)))
      if (param.find("__vector(") != std::string::npos && param.back() != '&' &&
          param.back() != '*')
        offenders.push_back(line);
  }
  ASSERT_EQ(pclose(p), 0) << "nm failed on " << FOOS_BIN;
  EXPECT_GT(functions, 1000u) << "nm listed too few functions to be the foos binary";
  for (const std::string& o : offenders) ADD_FAILURE() << "a lane value crosses a call: " << o;
}

}  // namespace
