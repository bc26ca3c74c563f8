// fsrl_lua_fuzz: generated attack scenarios against the Lua sandbox. A small grammar over the
// sandbox's globals and libraries, with edge values (the integer limits, NaN, infinities, huge
// sizes, empty strings, deep nesting) and metatables on everything the host hands over (obs,
// world, event, rng), places statements at the top level and in reset, features, reward and
// terminal. Each script runs as a scenario of the 3-D Mountain Car (a cheap real environment)
// in a forked child, so that a crash, a hang or a sanitizer report is caught and its script
// kept. Outcomes that are fine: the episode ran, a ScriptError, the watchdog's exit.
//
//   fsrl_lua_fuzz --seconds 60 --seed 1 --out DIR [--verbose]   (exit 1 on any finding)
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "fsrl/scenario/lua_sandbox.h"
#include "fsrl/environments/mountain_car_3d.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/scenario/scenario.h"

namespace {

using Clock = std::chrono::steady_clock;

enum ChildCode { kRan = 0, kScriptError = 10, kOtherException = 11 };

class Generator {
 public:
  explicit Generator(std::uint64_t seed) : rng_(seed) {}

  std::string script() {
    std::string s = declarations();
    s += "local obs_kept, world_kept, event_kept, rng_kept\n";
    for (int i = 0, n = pick(4); i < n; ++i) s += guarded(0) + "\n";
    const char* names[] = {"reset", "features", "reward", "terminal"};
    const char* args[] = {"rng, world", "obs", "obs, event", "obs, event"};
    for (int f = 0; f < 4; ++f) {
      if (chance(0.03)) continue;  // a missing function
      s += std::string("function ") + names[f] + "(" + args[f] + ")\n";
      if (f == 0) s += "  rng_kept = rng world_kept = world\n";
      if (f == 1) s += "  obs_kept = obs\n";
      if (f == 2) s += "  event_kept = event\n";
      for (int i = 0, n = pick(5); i < n; ++i) s += "  " + guarded(1) + "\n";
      s += "  return " + result(f) + "\nend\n";
    }
    if (chance(0.3)) {  // declared metrics, whose values the host reads at each episode's end
      s += "metrics { metric { name = 'm' }, metric { name = 'r', summary = 'rate' } }\n"
           "function episode_metrics(obs, event)\n";
      for (int i = 0, n = pick(3); i < n; ++i) s += "  " + guarded(1) + "\n";
      s += chance(0.5) ? "  return { m = " + value() + ", r = " + value() + " }\nend\n"
                       : "  return " + value() + "\nend\n";
    }
    return s;
  }

 private:
  int pick(int n) { return static_cast<int>(rng_() % static_cast<std::uint64_t>(n)); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0, 1)(rng_) < p; }
  template <std::size_t N>
  const char* one(const char* const (&options)[N]) {
    return options[pick(static_cast<int>(N))];
  }

  std::string declarations() {
    if (chance(0.1)) {  // a broken or extreme declaration
      const char* const bad[] = {
          "continuous { name = 'x', min = 0, max = 1, cores = 1e9 }",
          "agent { name = 'fx', min = -1, max = 1, count = 1e9 }",
          "scenario { name = ('n'):rep(1e6), environment = 'mountain_car_3d' }",
          "state { continuous { name = 'x\\0', min = 0/0, max = 1/0, cores = 2 } }",
          "agents { decomposition = 'centralized', agent { name = 'fx', min = 0, max = 1, count = 4096 }, "
          "agent { name = 'fy', min = 0, max = 1, count = 4096 } }",
          "for i = 1, 1e6 do discrete { name = 'd', values = 2 } end",
          "basis { kernel = ('k'):rep(300), sigma = -1 }",
          "learning { alpha = 0/0, episodes = math.maxinteger }",
          "metrics { metric { name = ('m'):rep(1e6) } }",
          "for i = 1, 1e6 do metric { name = 'm' } end",
          "metrics { score = setmetatable({}, { __len = function() return 1e9 end }) }"};
      return std::string(one(bad)) + "\n";
    }
    return "scenario { name = 'fuzz', environment = 'mountain_car_3d' }\n"
           "state {\n"
           "  continuous { name = 'x', min = -1.2, max = 0.6, cores = 3 },\n"
           "  continuous { name = 'y', min = -1.2, max = 0.6, cores = 3 },\n"
           "  continuous { name = 'vx', min = -0.07, max = 0.07, cores = 3 },\n"
           "  continuous { name = 'vy', min = -0.07, max = 0.07, cores = 3 },\n"
           "}\n"
           "agents { agent { name = 'fx', values = { -1, 0, 1 } }, agent { name = 'fy', values = { -1, 0, 1 } } }\n";
  }

  std::string number() {
    const char* const n[] = {"0", "1", "-1", "math.maxinteger", "math.mininteger", "2^53", "2^63",
                             "-2^63", "0/0", "1/0", "-1/0", "1e308", "-0.0", "0.5", "3",
                             "1e9", "2^62", "4096", "65536", "#obs_kept", "math.huge"};
    return one(n);
  }

  std::string string_value() {
    const char* const s[] = {"''", "'x'", "'\\0'", "'\\255\\254'", "'%a+'", "'(.-)%1'",
                             "'\\27[2J\\n[info] forged'", "('x'):rep(1000)", "('\\0'):rep(1e5)",
                             "'%'", "'[^'", "'%f[%w]'", "string.char(0, 200, 255)",
                             "utf8.char(0x10FFFF)", "tostring(obs_kept)"};
    return one(s);
  }

  std::string table_value(int depth) {
    if (depth > 2) return "{}";
    const char* const t[] = {"{}", "{1, 2, 3}", "obs_kept", "world_kept", "event_kept", "_G",
                             "{[0/0 ~= 0/0 and 1 or 2] = 1}", "deep", "{n = 1, [1.5] = 2}"};
    const std::string base = one(t);
    if (base == "deep") {
      return "(function() local d = {} for i = 1, 200 do d = {d} end return d end)()";
    }
    return base;
  }

  std::string value(int depth = 0) {
    switch (pick(depth > 1 ? 3 : 6)) {
      case 0: return number();
      case 1: return string_value();
      case 2: return one({"nil", "true", "false", "rng_kept", "print", "coroutine.running()"});
      case 3: return table_value(depth + 1);
      case 4: return "function(...) " + statement(depth + 1) + " return ... end";
      default: return "(" + value(depth + 1) + " " + one({"..", "+", "<", "==", "//", "%", "^", "&", "or"}) +
                      " " + value(depth + 1) + ")";
    }
  }

  std::string metatable(int depth) {
    const char* const events[] = {"__index", "__newindex", "__len", "__tostring", "__call",
                                  "__lt", "__le", "__eq", "__concat", "__mode", "__metatable",
                                  "__name", "__gc", "__unm", "__add", "__pairs"};
    std::string m = "{";
    for (int i = 0, n = 1 + pick(3); i < n; ++i) {
      const std::string e = one(events);
      std::string v;
      if (e == "__mode") v = one({"'k'", "'v'", "'kv'"});
      else if (e == "__len") v = one({"function() return 2^62 end", "function() return -1 end",
                                      "function() return 0/0 end", "function() return math.maxinteger end"});
      else if (e == "__index") v = one({"rawlen", "tostring", "function(t, k) return k end", "{}",
                                        "function() error('idx') end"});
      else v = one({"function() while true do end end", "function() return 1 end", "true",
                    "function() error(setmetatable({}, {})) end", "tostring", "'s'"});
      m += e + " = " + v + ", ";
    }
    (void)depth;
    return m + "}";
  }

  std::string call() {
    const char* const f[] = {
        "string.rep(%s, %s, %s)", "string.find(%s, %s)", "string.match(%s, %s)",
        "string.gsub(%s, %s, %s)", "string.format('%%q %%s', %s, %s)", "string.byte(%s, 1, %s)",
        "string.sub(%s, %s, %s)", "string.pack('i8', %s)", "string.unpack('z', %s)",
        "table.concat(%s, %s, 1, %s)", "table.insert(%s, %s, %s)", "table.remove(%s, %s)",
        "table.move(%s, 1, %s, %s)", "table.sort(%s, %s)", "table.unpack(%s, 1, %s)",
        "table.pack(%s, %s)", "math.floor(%s)", "math.tointeger(%s)", "math.fmod(%s, %s)",
        "math.abs(%s)", "math.ult(%s, %s)", "utf8.char(%s, %s)", "utf8.len(%s, %s)",
        "utf8.codepoint(%s, 1, %s)", "utf8.offset(%s, %s)", "tostring(%s)", "tonumber(%s, %s)",
        "select(%s, %s)", "print(%s, %s)", "pcall(%s, %s)", "xpcall(%s, %s)", "error(%s)",
        "assert(%s, %s)", "setmetatable(%s, %s)", "getmetatable(%s)", "rawlen(%s)",
        "rawget(%s, %s)", "rawset(%s, %s, %s)", "rawequal(%s, %s)", "next(%s, %s)",
        "ipairs(%s)", "pairs(%s)", "load(%s)", "load(%s, %s, 'b')", "import(%s)",
        "coroutine.wrap(%s)(%s)", "coroutine.resume(coroutine.create(%s), %s)",
        "coroutine.yield(%s)", "rng_kept:integer(%s, %s)", "rng_kept:uniform(%s, %s)",
        "rng_kept:normal(%s, %s)", "string.rep(%s, 3):upper()", "utf8.codes(%s)"};
    std::string fmt = one(f);
    std::string out;
    for (std::size_t i = 0; i < fmt.size(); ++i) {
      if (fmt[i] == '%' && i + 1 < fmt.size() && fmt[i + 1] == 's') {
        out += value(1);
        ++i;
      } else if (fmt[i] == '%' && i + 1 < fmt.size() && fmt[i + 1] == '%') {
        out += '%';
        ++i;
      } else {
        out += fmt[i];
      }
    }
    return out;
  }

  std::string statement(int depth) {
    if (depth > 3) return "local _ = " + number();
    switch (pick(10)) {
      case 0: return "setmetatable(" + table_value(depth) + ", " + metatable(depth) + ")";
      case 1: return "pcall(function() " + statement(depth + 1) + " end)";
      case 2: return "for i = 1, " + std::string(one({"10", "1e3", "1e7", "math.maxinteger"})) + " do " +
                     statement(depth + 1) + " end";
      case 3: return "local s = " + string_value() + " for k = 1, 20 do s = s .. s end";
      case 4: {
        const std::string t = one({"obs_kept", "world_kept", "event_kept"});
        return "if " + t + " then rawset(" + t + ", " + value(depth + 1) + " or 1, " + value(depth + 1) +
               ") end";
      }
      case 5: return "local function r(n) return n > 0 and r(n - 1) + 1 or 0 end r(" +
                     std::string(one({"10", "1e4", "1e6"})) + ")";
      case 6: return "local ok = pcall(load, 'return ' .. " + string_value() + ")";
      default: return "local _ = " + call();
    }
  }

  // Most statements run under pcall, so that one failing call does not end the script before
  // the rest of it (and the host's side of the episode) is exercised.
  std::string guarded(int depth) {
    return chance(0.8) ? "pcall(function() " + statement(depth) + " end)" : statement(depth);
  }

  std::string result(int f) {
    if (chance(0.15)) return value();
    switch (f) {
      case 0: return "{ x = -0.5, y = -0.5, vx = 0, vy = 0 }";
      case 1: return "{ obs.x, obs.y, obs.vx, obs.vy }";
      case 2: return "-1";
      default: return "obs.steps > 5";
    }
  }

  std::mt19937_64 rng_;
};

// Runs one scenario file: load, bind, then episodes of at most 10 decisions.
// `verbose`: the script's error on stderr, else nothing of the child's output.
[[noreturn]] void run_child(const std::string& path, bool verbose) {
  using namespace fsrl::trainer;
  std::FILE* err = verbose ? stderr : std::freopen("/dev/null", "w", stderr);
  (void)err;
  int code = kRan;
  try {
    SandboxLimits limits;
    limits.memory_bytes = std::size_t{8} << 20;
    limits.instructions = 100'000;
    limits.seconds = 0.1;
    limits.on_stuck = [](int exit_code, const char* message) {  // as the command line does
      std::fprintf(stderr, "%s\n", message);
      _exit(exit_code);
    };
    auto s = Scenario::load(path, limits);
    MountainCar3D env;
    s->bind(env);
    Rng rng(1);
    std::vector<double> state(s->spec().state.size());
    for (int episode = 0; episode < 2; ++episode) {
      s->reset(rng, env);
      s->observe(env);
      s->state(state);
      for (int i = 0; i < 10; ++i) {
        const double command[] = {1.0, -1.0};
        env.step(command);
        s->observe(env);
        double reward[1];
        s->reward(reward);
        if (s->terminal()) break;
        s->state(state);
      }
      const JoinedMetrics metrics(metrics_of(env), s->episode_metrics());  // the episode's end
      std::vector<double> values(metrics.metric_names().size());
      metrics.metrics(values);
    }
  } catch (const ScriptError& e) {
    if (verbose) {
      const std::string m = e.what();
      std::fprintf(stderr, "script error: %s\n", m.substr(0, m.find('\n')).c_str());
    }
    code = kScriptError;
  } catch (const std::exception&) {
    code = kOtherException;  // a host error a script could cause: a finding
  }
  std::exit(code);  // exit, not _exit: LeakSanitizer checks at exit
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10;
  std::uint64_t seed = 1;
  std::string out = ".";
  bool verbose = false;
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--verbose") {
      verbose = true;
      --i;
      continue;
    }
    const bool valued = i + 1 < argc;
    if (valued && a == "--seconds") seconds = std::atof(argv[i + 1]);
    else if (valued && a == "--seed") seed = std::strtoull(argv[i + 1], nullptr, 10);
    else if (valued && a == "--out") out = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: fsrl_lua_fuzz [--seconds S] [--seed N] [--out DIR] [--verbose]\n");
      return 2;
    }
  }
  const auto t0 = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  long runs = 0, ran = 0, script_errors = 0, watchdog = 0, failures = 0;
  const std::string path = out + "/fuzz_scenario.lua";
  while (elapsed() < seconds) {
    Generator gen(seed * 1'000'003 + static_cast<std::uint64_t>(runs));
    const std::string text = gen.script();
    std::ofstream(path) << text;
    ++runs;
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("fork");
      return 1;
    }
    if (pid == 0) run_child(path, verbose);
    int status = 0;
    const auto started = Clock::now();
    bool hung = false;
    for (;;) {
      const pid_t r = waitpid(pid, &status, WNOHANG);
      if (r == pid) break;
      if (std::chrono::duration<double>(Clock::now() - started).count() > 20) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        hung = true;
        break;
      }
      usleep(200);
    }
    std::string finding;
    if (hung) {
      finding = "hang (20 s)";
    } else if (WIFSIGNALED(status)) {
      finding = std::string("signal ") + strsignal(WTERMSIG(status));
    } else {
      const int code = WEXITSTATUS(status);
      if (code == kRan) ++ran;
      else if (code == kScriptError) ++script_errors;
      else if (code == fsrl::trainer::kWatchdogExitCode) ++watchdog;
      else finding = code == kOtherException ? "a host exception other than ScriptError"
                                             : "exit code " + std::to_string(code) + " (a sanitizer report?)";
    }
    if (!finding.empty()) {
      ++failures;
      const std::string kept = out + "/finding-" + std::to_string(failures) + ".lua";
      std::ofstream(kept) << text;
      std::fprintf(stderr, "finding: %s; script kept in %s\n", finding.c_str(), kept.c_str());
    }
  }
  std::remove(path.c_str());
  const double t = elapsed();
  std::printf("lua fuzz: %ld scripts in %.1f s (%.1f per second), seed %" PRIu64
              ": %ld ran, %ld script errors, %ld watchdog exits, %ld findings\n",
              runs, t, static_cast<double>(runs) / t, seed, ran, script_errors, watchdog, failures);
  return failures == 0 ? 0 : 1;
}
