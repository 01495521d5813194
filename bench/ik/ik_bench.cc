// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/ik_bench.cc
//
// kin-ikbench: IK benchmarks of the library against peers in the same process (Orocos KDL,
// or our own solver under another setting), one mode per file:
//   protocol    (default, bench_protocol.cc) the TRAC-IK protocol on any chain, through the
//               chain API (targets in the base frame) and the older world + hand-locked form,
//               KDL's NR_JL and LMA as peers; --free_axis=z adds 5-DOF targets.
//   posture     (bench_posture.cc) null-space posture on redundant arms, with KDL's
//               ChainIkSolverVel_pinv_nso as the peer.
//   priorities  (bench_priorities.cc) TALOS: both soles at level 0, a hand at level 1, posture.
//   sessions    (bench_sessions.cc) smooth paths solved step by step from the previous answer.
//   analytic    (bench_analytic.cc) the closed form (IkMethod::kAnalytic, every solution) at
//               1e-10, next to our iterative default and KDL in the same run.
//
// Usage: kin-ikbench [--mode NAME] [--samples N] [--slow_samples N] [--steps N] [--json]
//                    [--models DIR] [--chain NAME] [--method NAME[,NAME...]|all] [--protocol P]
//                    [--free_axis=x|y|z] [--budget_ms MS] [--posture_weight W] [--seed S]
//                    [--urdf FILE --base LINK --tip LINK [--name NAME]] [--chains FILE]
//                    [--tolerance T] [--redundancy_samples N] [--numeric_budget_us US] [--verbose]
// Flags take their value as "--flag value" or "--flag=value"; a malformed value or an unknown
// flag is an error (exit status 2), never a silent default.

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "absl/strings/str_split.h"
#include "bench/ik/bench_common.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace {

using kin_bench::Options;

constexpr char kUsage[] =
    "kin-ikbench [--mode protocol|posture|priorities|sessions|analytic] [--samples N]\n"
    "            [--slow_samples N] [--steps N] [--json] [--models DIR] [--chain NAME]\n"
    "            [--method NAME[,NAME...]|all] [--protocol chain|world|both]\n"
    "            [--free_axis=x|y|z] [--budget_ms MS] [--posture_weight W] [--seed S]\n"
    "            [--urdf FILE --base LINK --tip LINK [--name NAME]] [--chains FILE.tsv]\n"
    "            [--tolerance T] [--redundancy_samples N] [--numeric_budget_us US] [--verbose]\n"
    "  --mode: protocol (default; --method, --protocol, --free_axis, --slow_samples apply),\n"
    "          posture, priorities (TALOS; --urdf / --chains do not apply), sessions (--steps),\n"
    "          analytic (the closed form with every solution at --tolerance, default 1e-10, vs\n"
    "          our iterative solver and KDL; --slow_samples: the KDL restart runs;\n"
    "          --redundancy_samples: 7-DOF, default 32; --numeric_budget_us: the numeric\n"
    "          solver's fixed budget per target for its distinct-solution count, default 1000;\n"
    "          --verbose: every failing sample on stderr).\n"
    "  --method analytic (protocol mode, only when named) runs the closed form in the protocol.\n"
    "  --budget_ms: per solve, default 5; 0: no clock (at most 5000 iterations per solve).\n"
    "  --chains: one chain a line, tab-separated name, urdf, base, tip ('#' comments; relative\n"
    "            urdf paths are relative to the TSV's directory).\n";

bool ParseInt(const std::string& s, long min, long* out) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno != 0 || v < min || v > 1000000000L) return false;
  *out = v;
  return true;
}

bool ParseDouble(const std::string& s, double min, double* out) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || errno != 0 || !(v >= min) || v > 1e9) return false;
  *out = v;
  return true;
}

// A flag: its name, the modes it applies to (space-separated; empty: every mode) and what it
// does with its value (false: the value is malformed).
struct Flag {
  const char* name;
  bool takes_value;
  const char* modes;
  std::function<bool(const std::string&, Options&)> apply;
};

constexpr char kAll[] = "";
constexpr char kProtocol[] = "protocol";
constexpr char kChains[] = "protocol posture sessions analytic";  // modes that take any chain
constexpr char kAnalytic[] = "analytic";

bool IntFlag(const std::string& v, long min, int* out) {
  long x = 0;
  if (!ParseInt(v, min, &x)) return false;
  *out = static_cast<int>(x);
  return true;
}

bool OneOf(const std::string& v, std::initializer_list<const char*> allowed, std::string* out) {
  for (const char* a : allowed) {
    if (v == a) {
      *out = v;
      return true;
    }
  }
  return false;
}

const std::vector<Flag>& Flags() {
  static const std::vector<Flag> flags = {
      {"mode", true, kAll,
       [](const std::string& v, Options& o) {
         return OneOf(v, {"protocol", "posture", "priorities", "sessions", "analytic"}, &o.mode);
       }},
      {"samples", true, "protocol posture priorities analytic",
       [](const std::string& v, Options& o) { return IntFlag(v, 1, &o.samples); }},
      {"slow_samples", true, "protocol analytic",
       [](const std::string& v, Options& o) { return IntFlag(v, 0, &o.slow_samples); }},
      {"steps", true, "sessions",
       [](const std::string& v, Options& o) { return IntFlag(v, 2, &o.steps); }},
      {"json", false, kAll,
       [](const std::string&, Options& o) {
         o.json = true;
         return true;
       }},
      {"models", true, kAll,
       [](const std::string& v, Options& o) {
         o.models = v;
         return !v.empty();
       }},
      {"chain", true, kChains,
       [](const std::string& v, Options& o) {
         o.chain = v;
         return !v.empty();
       }},
      {"method", true, kProtocol,
       [](const std::string& v, Options& o) {
         o.methods.clear();
         if (v == "all") return true;
         for (const std::string& m : std::vector<std::string>(absl::StrSplit(v, ','))) {
           std::string name;
           if (!OneOf(m,
                      {"damped_least_squares", "pseudoinverse", "jacobian_transpose", "ccd",
                       "fabrik", "analytic_2link", "analytic", "kdl_nr_jl", "kdl_nr_jl_rr",
                       "kdl_lma", "kdl_lma_rr"},
                      &name)) {
             return false;
           }
           o.methods.push_back(name);
         }
         return true;
       }},
      {"protocol", true, kProtocol,
       [](const std::string& v, Options& o) {
         return OneOf(v, {"chain", "world", "both"}, &o.protocol);
       }},
      {"free_axis", true, kProtocol,
       [](const std::string& v, Options& o) {
         if (v != "x" && v != "y" && v != "z") return false;
         o.free_axis = v[0];
         return true;
       }},
      {"budget_ms", true, kAll,
       [](const std::string& v, Options& o) { return ParseDouble(v, 0.0, &o.budget_ms); }},
      {"posture_weight", true, "posture priorities",
       [](const std::string& v, Options& o) {
         return ParseDouble(v, 0.0, &o.posture_weight) && o.posture_weight > 0.0;
       }},
      {"seed", true, kAll,
       [](const std::string& v, Options& o) {
         long x = 0;
         if (!ParseInt(v, 0, &x)) return false;
         o.seed = static_cast<uint64_t>(x);
         return true;
       }},
      {"tolerance", true, kAnalytic,
       [](const std::string& v, Options& o) {
         return ParseDouble(v, 0.0, &o.tolerance) && o.tolerance > 0.0;
       }},
      {"redundancy_samples", true, kAnalytic,
       [](const std::string& v, Options& o) {
         return IntFlag(v, 1, &o.redundancy_samples) && o.redundancy_samples <= 4096;
       }},
      {"numeric_budget_us", true, kAnalytic,
       [](const std::string& v, Options& o) {
         return ParseDouble(v, 0.0, &o.numeric_budget_us) && o.numeric_budget_us > 0.0;
       }},
      {"verbose", false, kAnalytic,
       [](const std::string&, Options& o) {
         o.verbose = true;
         return true;
       }},
      {"urdf", true, kChains,
       [](const std::string& v, Options& o) {
         o.urdf = v;
         return !v.empty();
       }},
      {"base", true, kChains,
       [](const std::string& v, Options& o) {
         o.base = v;
         return !v.empty();
       }},
      {"tip", true, kChains,
       [](const std::string& v, Options& o) {
         o.tip = v;
         return !v.empty();
       }},
      {"name", true, kChains,
       [](const std::string& v, Options& o) {
         o.name = v;
         return !v.empty();
       }},
      {"chains", true, kChains,
       [](const std::string& v, Options& o) {
         o.chains_file = v;
         return !v.empty();
       }},
  };
  return flags;
}

// Parses argv into `opt`; false (after a message) on a bad command line.
bool ParseFlags(int argc, char** argv, Options& opt) {
  std::vector<const Flag*> given;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0) {
      std::fprintf(stderr, "unexpected argument '%s' (try --help)\n", arg.c_str());
      return false;
    }
    arg = arg.substr(2);
    std::string value;
    bool has_value = false;
    if (const size_t eq = arg.find('='); eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    const Flag* flag = nullptr;
    for (const Flag& f : Flags()) {
      if (arg == f.name) flag = &f;
    }
    if (flag == nullptr) {
      std::fprintf(stderr, "unknown flag --%s (try --help)\n", arg.c_str());
      return false;
    }
    if (flag->takes_value && !has_value) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "--%s needs a value\n", flag->name);
        return false;
      }
      value = argv[++i];
    } else if (!flag->takes_value && has_value) {
      std::fprintf(stderr, "--%s takes no value\n", flag->name);
      return false;
    }
    given.push_back(flag);
    if (!flag->apply(value, opt)) {
      std::fprintf(stderr, "--%s: bad value '%s' (try --help)\n", flag->name, value.c_str());
      return false;
    }
  }
  for (const Flag* flag : given) {
    const std::string modes = flag->modes;
    if (modes.empty() || (" " + modes + " ").find(" " + opt.mode + " ") != std::string::npos) {
      continue;
    }
    std::fprintf(stderr, "--%s does not apply to --mode %s (only to: %s)\n", flag->name,
                 opt.mode.c_str(), flag->modes);
    return false;
  }
  if (!opt.urdf.empty() && (opt.base.empty() || opt.tip.empty())) {
    std::fprintf(stderr, "--urdf needs --base and --tip\n");
    return false;
  }
  if (opt.urdf.empty() && (!opt.base.empty() || !opt.tip.empty() || !opt.name.empty())) {
    std::fprintf(stderr, "--base, --tip and --name go with --urdf\n");
    return false;
  }
  if (opt.slow_samples < 0) opt.slow_samples = std::min(opt.samples, 1000);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      return 0;
    }
  }
  Options opt;
  const char* env = std::getenv("KIN_MODELS_DIR");
  opt.models = env != nullptr ? env : KIN_DEFAULT_MODELS_DIR;
  if (!ParseFlags(argc, argv, opt)) return 2;
  struct Mode {
    const char* name;
    int (*run)(const Options&);
  };
  static const Mode kModes[] = {{"protocol", kin_bench::RunProtocol},
                                {"posture", kin_bench::RunPosture},
                                {"priorities", kin_bench::RunPriorities},
                                {"sessions", kin_bench::RunSessions},
                                {"analytic", kin_bench::RunAnalytic}};
  for (const Mode& mode : kModes) {
    if (opt.mode == mode.name) return mode.run(opt);
  }
  return 2;  // unreachable: --mode is validated
}
