#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "sandbox_state.h"

// The sandbox's limits: the memory cap (the allocator), the instruction budget and the
// wall-clock limit (the count hook), and the watchdog thread that interrupts a call past its
// deadline and reports one that cannot be interrupted (stuck in C).

namespace fsrl::trainer {

using namespace sandbox;

void Sandbox::State::report_stuck(int code, const char* why) {
  const char* fn = c_name.load();
  char message[512];
  std::snprintf(message, sizeof message,
                "fsrl: scenario %s: %s%s%s, and it cannot be interrupted; stopping the process "
                "(files written so far are complete; a training run resumes from its last "
                "checkpoint)",
                script.c_str(), fn ? "the C function " : "a single operation", fn ? fn : "", why);
  if (on_stuck) {
    on_stuck(code, message);
  } else {
    std::fprintf(stderr, "%s [no handler: the call runs on]\n", message);
    std::fflush(stderr);
  }
}

// Every kWatchEveryNs: a call past its deadline gets a count hook of 1 (the next instruction
// stops it); one still running kWatchdogGraceSeconds later ends the process. A stop request
// interrupts the running call after kStopSeconds and ends the process after kStopExitSeconds.
// The hook of 1 on the main thread and on the coroutine running now (kept alive by its
// resumer's stack while `running` names it; mutex held).
void Sandbox::State::interrupt_now() {
  lua_sethook(L, limits_hook, LUA_MASKCOUNT, 1);
  if (running) lua_sethook(running, limits_hook, LUA_MASKCOUNT, 1);
}
void Sandbox::State::watch() {
  std::unique_lock<std::mutex> lock(mutex);
  std::uint64_t seen_seq = 0, reported_seq = 0;
  std::int64_t seen_since = 0, stop_since = 0;
  while (!quit) {
    wake.wait_for(lock, std::chrono::nanoseconds(kWatchEveryNs));
    if (quit) break;
    const std::int64_t now = now_ns();
    const bool stopping = stop && stop->load();
    if (stopping && stop_since == 0) stop_since = now;
    if (!in_call.load()) continue;
    const std::uint64_t seq = call_seq.load();
    const std::int64_t deadline = deadline_ns.load();
    if (call_seq.load() != seq) continue;  // a call ended and another began meanwhile
    if (seq != seen_seq) {
      seen_seq = seq;
      seen_since = now;
    }
    if (stopping && now - stop_since > to_ns(kStopSeconds)) {
      interrupted.store(true);
      interrupt_now();
    }
    if (now > deadline) interrupt_now();
    const bool same_call = in_call.load() && call_seq.load() == seq;
    if (same_call && reported_seq == seq) continue;
    if (stopping && same_call && now - std::max(stop_since, seen_since) > to_ns(kStopExitSeconds)) {
      reported_seq = seq;
      report_stuck(kInterruptExitCode, " was running when a stop was requested");
    } else if (same_call && now > deadline + to_ns(kWatchdogGraceSeconds)) {
      char why[96];
      std::snprintf(why, sizeof why, " ran longer than the wall-clock limit of %g s", seconds);
      reported_seq = seq;
      report_stuck(kWatchdogExitCode, why);
    }
  }
}

namespace sandbox {

Sandbox::State& state_of(lua_State* L) {
  void* ud = nullptr;
  lua_getallocf(L, &ud);
  return *static_cast<Sandbox::State*>(ud);
}

// "file:line" of the innermost Lua function running in `L`, or "" (read-only: lua_getinfo with
// "Sl" neither allocates nor raises, so the allocator may call it).
std::string script_place(lua_State* L) {
  lua_Debug ar;
  for (int level = 0; L && lua_getstack(L, level, &ar); ++level) {
    if (lua_getinfo(L, "Sl", &ar) && ar.currentline > 0) {
      return std::string(ar.short_src) + ":" + std::to_string(ar.currentline);
    }
  }
  return {};
}

std::string memory_cap_text(const Sandbox::State& s) {
  return "memory cap of " + std::to_string(s.memory_limit >> 20) + " MiB exceeded";
}

void* limited_alloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize) {
  auto& s = *static_cast<Sandbox::State*>(ud);
  const std::size_t old = ptr ? osize : 0;
  if (nsize == 0) {
    std::free(ptr);
    s.used -= old;
    return nullptr;
  }
  if (nsize > old && s.host == 0 && s.used - old + nsize > s.memory_limit) {
    // Reaching the cap ends the call, even if Lua's emergency collection could make room or
    // the script catches the error: every protected call re-raises it from now on.
    if (s.abort.empty()) {
      s.abort = memory_cap_text(s);
      if (s.in_call.load()) s.abort_where = script_place(s.L);
    }
    return nullptr;
  }
  void* p = std::realloc(ptr, nsize);
  if (p) s.used = s.used - old + nsize;
  return p;
}

[[noreturn]] void raise_abort(lua_State* L) {
  Sandbox::State& s = state_of(L);
  luaL_where(L, 0);
  lua_pushstring(L, s.abort.c_str());
  lua_concat(L, 2);
  lua_error(L);
  std::abort();  // not reached: lua_error does not return
}

bool note_limits(Sandbox::State& s) {
  if (s.abort.empty()) {
    if (s.interrupted.load()) {
      s.abort = "interrupted (a stop was requested: Ctrl-C or SIGTERM)";
      s.abort_is_interrupt = true;
    } else if (s.count > s.budget) {
      s.abort = "instruction budget of " + std::to_string(s.budget) + " exceeded";
    } else if (now_ns() > s.deadline_ns.load()) {
      std::ostringstream m;
      m << "wall-clock limit of " << s.seconds << " s exceeded";
      s.abort = m.str();
    }
  }
  return !s.abort.empty();
}

void limits_hook(lua_State* L, lua_Debug*) {
  Sandbox::State& s = state_of(L);
  s.count += static_cast<std::uint64_t>(lua_gethookcount(L));
  if (note_limits(s)) {
    lua_sethook(L, limits_hook, LUA_MASKCOUNT, 1);  // no instruction runs unchecked now
    raise_abort(L);
  }
  // The watchdog's count of 1 for a call that has ended meanwhile.
  if (lua_gethookcount(L) != kHookEvery) lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
}


int note_memory(lua_State* L, int status) {
  Sandbox::State& s = state_of(L);
  if (status == LUA_ERRMEM && s.abort.empty()) s.abort = memory_cap_text(s);
  return status;
}

}  // namespace sandbox
}  // namespace fsrl::trainer
