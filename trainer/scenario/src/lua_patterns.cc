#include <cctype>
#include <cstring>
#include <string>

#include "sandbox_state.h"

// Lua 5.3's pattern matching (the reference manual, section 6.4.1), written for the sandbox:
// string.find, string.match, string.gmatch and string.gsub with the results, errors and
// empty-match rules of liblua5.3 (tests/trainer/lua_patterns_test.cc compares them on generated
// patterns), but every matcher step is counted as one VM instruction and every kCheckEvery steps
// the limits are checked (a stop request, the instruction budget, the wall clock), so a
// backtracking pattern ends with the limit's error like any Lua loop instead of running on in C.
//
// Errors leave through lua_error (a longjmp): every frame below keeps only trivially
// destructible locals.

namespace fsrl::trainer::sandbox {
namespace {

constexpr int kMaxCaptures = 32;  // LUA_MAXCAPTURES
constexpr int kMaxDepth = 200;    // nested matcher calls (Lua's MAXCCALLS): "pattern too complex"
constexpr std::ptrdiff_t kUnfinished = -1;
constexpr std::ptrdiff_t kPosition = -2;
constexpr std::uint64_t kCheckEvery = 4096;
constexpr char kEscape = '%';

unsigned char byte(const char* p) { return static_cast<unsigned char>(*p); }

struct Capture {
  const char* init;
  std::ptrdiff_t len;  // or kUnfinished, kPosition
};

struct Matcher {
  lua_State* L;
  const char* name;  // "string.find", ... for the limit's message
  const char* src_init;
  const char* src_end;
  const char* p_end;
  int depth;
  int level;
  std::uint64_t steps;  // not yet added to the state's count
  Capture capture[kMaxCaptures];
};

Matcher matcher(lua_State* L, const char* name, const char* s, std::size_t ls, const char* p,
                std::size_t lp) {
  Matcher m;
  m.L = L;
  m.name = name;
  m.src_init = s;
  m.src_end = s + ls;
  m.p_end = p + lp;
  m.depth = kMaxDepth;
  m.level = 0;
  m.steps = 0;
  return m;
}

void restart(Matcher& m) {
  m.level = 0;
  m.depth = kMaxDepth;
}

// Adds the steps to the instruction count and raises the limit that was hit, if any.
void settle(Matcher& m) {
  Sandbox::State& s = state_of(m.L);
  s.count += m.steps;
  m.steps = 0;
  const bool fresh = s.abort.empty();
  if (note_limits(s)) {
    if (fresh) s.abort += std::string(" (pattern matching in ") + m.name + ")";
    raise_abort(m.L);
  }
}

void charge(Matcher& m) {
  if (++m.steps >= kCheckEvery) settle(m);
}

const char* class_end(Matcher& m, const char* p) {
  const char c = *p++;
  if (c == kEscape) {
    if (p == m.p_end) luaL_error(m.L, "malformed pattern (ends with '%%')");
    return p + 1;
  }
  if (c == '[') {
    if (p < m.p_end && *p == '^') p++;
    do {  // the first character of a set is a member even if it is ']'
      if (p == m.p_end) luaL_error(m.L, "malformed pattern (missing ']')");
      if (*p++ == kEscape && p < m.p_end) p++;
    } while (p == m.p_end || *p != ']');
    return p + 1;
  }
  return p;
}

bool in_class(int c, int cl) {
  bool member;
  switch (std::tolower(cl)) {
    case 'a': member = std::isalpha(c); break;
    case 'c': member = std::iscntrl(c); break;
    case 'd': member = std::isdigit(c); break;
    case 'g': member = std::isgraph(c); break;
    case 'l': member = std::islower(c); break;
    case 'p': member = std::ispunct(c); break;
    case 's': member = std::isspace(c); break;
    case 'u': member = std::isupper(c); break;
    case 'w': member = std::isalnum(c); break;
    case 'x': member = std::isxdigit(c); break;
    default: return cl == c;  // %. and the like: the character itself
  }
  return std::isupper(cl) ? !member : member;
}

// `p` at '[', `last` at its ']'.
bool in_set(int c, const char* p, const char* last) {
  bool complement = false;
  if (p[1] == '^') {
    complement = true;
    p++;
  }
  while (++p < last) {
    if (*p == kEscape) {
      p++;
      if (in_class(c, byte(p))) return !complement;
    } else if (p[1] == '-' && p + 2 < last) {
      p += 2;
      if (byte(p - 2) <= c && c <= byte(p)) return !complement;
    } else if (byte(p) == c) {
      return !complement;
    }
  }
  return complement;
}

// The single-character class from `p` to `ep` against the character at `s`.
bool single(const Matcher& m, const char* s, const char* p, const char* ep) {
  if (s >= m.src_end) return false;
  const int c = byte(s);
  switch (*p) {
    case '.': return true;
    case kEscape: return in_class(c, byte(p + 1));
    case '[': return in_set(c, p, ep - 1);
    default: return byte(p) == c;
  }
}

const char* match(Matcher& m, const char* s, const char* p);

const char* max_expand(Matcher& m, const char* s, const char* p, const char* ep) {
  std::ptrdiff_t i = 0;
  while (single(m, s + i, p, ep)) {
    i++;
    charge(m);
  }
  for (; i >= 0; i--) {  // the longest run first, one character fewer on each failure
    if (const char* r = match(m, s + i, ep + 1)) return r;
  }
  return nullptr;
}

const char* min_expand(Matcher& m, const char* s, const char* p, const char* ep) {
  for (;;) {
    if (const char* r = match(m, s, ep + 1)) return r;
    if (!single(m, s, p, ep)) return nullptr;
    s++;
  }
}

const char* start_capture(Matcher& m, const char* s, const char* p, std::ptrdiff_t what) {
  if (m.level >= kMaxCaptures) luaL_error(m.L, "too many captures");
  m.capture[m.level] = {s, what};
  m.level++;
  const char* r = match(m, s, p);
  if (!r) m.level--;
  return r;
}

const char* end_capture(Matcher& m, const char* s, const char* p) {
  int open = m.level - 1;
  while (open >= 0 && m.capture[open].len != kUnfinished) open--;
  if (open < 0) luaL_error(m.L, "invalid pattern capture");
  m.capture[open].len = s - m.capture[open].init;
  const char* r = match(m, s, p);
  if (!r) m.capture[open].len = kUnfinished;
  return r;
}

const char* match_balance(Matcher& m, const char* s, const char* p) {
  if (p >= m.p_end - 1) luaL_error(m.L, "malformed pattern (missing arguments to '%%b')");
  if (s >= m.src_end || *s != p[0]) return nullptr;
  const char open = p[0], close = p[1];
  int depth = 1;
  while (++s < m.src_end) {
    charge(m);
    if (*s == close) {
      if (--depth == 0) return s + 1;
    } else if (*s == open) {
      depth++;
    }
  }
  return nullptr;
}

const char* match_back_reference(Matcher& m, const char* s, int digit) {
  const int l = digit - '1';
  if (l < 0 || l >= m.level || m.capture[l].len == kUnfinished) {
    luaL_error(m.L, "invalid capture index %%%d", l + 1);
  }
  const std::ptrdiff_t len = m.capture[l].len;  // a position capture matches nothing
  if (len >= 0 && m.src_end - s >= len &&
      std::memcmp(m.capture[l].init, s, static_cast<std::size_t>(len)) == 0) {
    return s + len;
  }
  return nullptr;
}

// The end of the match of pattern `p` at `s`, or nullptr.
const char* match(Matcher& m, const char* s, const char* p) {
  if (m.depth-- == 0) luaL_error(m.L, "pattern too complex");
  charge(m);
  while (s && p != m.p_end) {
    charge(m);
    if (*p == '(') {
      s = p[1] == ')' ? start_capture(m, s, p + 2, kPosition) : start_capture(m, s, p + 1, kUnfinished);
      break;
    }
    if (*p == ')') {
      s = end_capture(m, s, p + 1);
      break;
    }
    if (*p == '$' && p + 1 == m.p_end) {
      if (s != m.src_end) s = nullptr;
      break;
    }
    if (*p == kEscape && p[1] == 'b') {
      s = match_balance(m, s, p + 2);
      p += 4;
      continue;
    }
    if (*p == kEscape && p[1] == 'f') {
      p += 2;
      if (*p != '[') luaL_error(m.L, "missing '[' after '%%f' in pattern");
      const char* ep = class_end(m, p);
      const int before = s == m.src_init ? 0 : byte(s - 1);
      const int here = s < m.src_end ? byte(s) : 0;
      if (in_set(before, p, ep - 1) || !in_set(here, p, ep - 1)) s = nullptr;
      p = ep;
      continue;
    }
    if (*p == kEscape && std::isdigit(byte(p + 1))) {
      s = match_back_reference(m, s, byte(p + 1));
      p += 2;
      continue;
    }
    const char* ep = class_end(m, p);
    const char q = ep < m.p_end ? *ep : '\0';
    if (!single(m, s, p, ep)) {
      if (q == '*' || q == '?' || q == '-') {  // zero repetitions are a match
        p = ep + 1;
        continue;
      }
      s = nullptr;
      break;
    }
    if (q == '?') {
      if (const char* r = match(m, s + 1, ep + 1)) {
        s = r;
        break;
      }
      p = ep + 1;
      continue;
    }
    if (q == '+') {
      s = max_expand(m, s + 1, p, ep);
      break;
    }
    if (q == '*') {
      s = max_expand(m, s, p, ep);
      break;
    }
    if (q == '-') {
      s = min_expand(m, s, p, ep);
      break;
    }
    s++;
    p = ep;
  }
  m.depth++;
  return s;
}

// Pushes capture `i` of the match from `s` to `e` (the whole match for i = 0 without captures).
void push_capture(Matcher& m, int i, const char* s, const char* e) {
  if (i >= m.level) {
    if (i != 0) luaL_error(m.L, "invalid capture index %%%d", i + 1);
    lua_pushlstring(m.L, s, static_cast<std::size_t>(e - s));
    return;
  }
  const Capture& c = m.capture[i];
  if (c.len == kUnfinished) luaL_error(m.L, "unfinished capture");
  if (c.len == kPosition) {
    lua_pushinteger(m.L, static_cast<lua_Integer>(c.init - m.src_init) + 1);
  } else {
    lua_pushlstring(m.L, c.init, static_cast<std::size_t>(c.len));
  }
}

// Every capture (the whole match if none and `s` is set); their number.
int push_captures(Matcher& m, const char* s, const char* e) {
  const int n = (m.level == 0 && s) ? 1 : m.level;
  luaL_checkstack(m.L, n, "too many captures");
  for (int i = 0; i < n; i++) push_capture(m, i, s, e);
  return n;
}

// A position argument: negative counts from the end; 0 if before the start.
std::size_t position(lua_Integer pos, std::size_t len) {
  if (pos >= 0) return static_cast<std::size_t>(pos);
  if (0u - static_cast<std::size_t>(pos) > len) return 0;
  return len + static_cast<std::size_t>(pos) + 1;
}

bool has_specials(const char* p, std::size_t lp) {
  static constexpr char kSpecials[] = "^$*+?.([%-";
  for (std::size_t i = 0; i < lp; i++) {
    if (std::memchr(kSpecials, p[i], sizeof kSpecials - 1)) return true;
  }
  return false;
}

int find_or_match(lua_State* L, bool find) {
  std::size_t ls, lp;
  const char* s = luaL_checklstring(L, 1, &ls);
  const char* p = luaL_checklstring(L, 2, &lp);
  std::size_t init = position(luaL_optinteger(L, 3, 1), ls);
  if (init < 1) init = 1;
  if (init > ls + 1) {
    lua_pushnil(L);
    return 1;
  }
  if (find && (lua_toboolean(L, 4) || !has_specials(p, lp))) {
    // glibc's memmem is linear in the subject (two-way), so a plain find needs no limit.
    const void* hit = lp == 0 ? s + init - 1 : memmem(s + init - 1, ls - init + 1, p, lp);
    if (!hit) {
      lua_pushnil(L);
      return 1;
    }
    const auto start = static_cast<const char*>(hit) - s;
    lua_pushinteger(L, start + 1);
    lua_pushinteger(L, static_cast<lua_Integer>(start + static_cast<std::ptrdiff_t>(lp)));
    return 2;
  }
  const bool anchor = lp > 0 && *p == '^';
  if (anchor) {
    p++;
    lp--;
  }
  Matcher m = matcher(L, find ? "string.find" : "string.match", s, ls, p, lp);
  const char* s1 = s + init - 1;
  do {
    restart(m);
    if (const char* e = match(m, s1, p)) {
      settle(m);
      if (!find) return push_captures(m, s1, e);
      lua_pushinteger(L, s1 - s + 1);
      lua_pushinteger(L, e - s);
      return push_captures(m, nullptr, nullptr) + 2;
    }
  } while (s1++ < m.src_end && !anchor);
  settle(m);
  lua_pushnil(L);
  return 1;
}

int find(lua_State* L) { return find_or_match(L, true); }
int match_function(lua_State* L) { return find_or_match(L, false); }

// The iterator of gmatch (upvalues: the subject, the pattern, where to go on, where the last
// match ended or -1).
int gmatch_next(lua_State* L) {
  std::size_t ls, lp;
  const char* s = lua_tolstring(L, lua_upvalueindex(1), &ls);
  const char* p = lua_tolstring(L, lua_upvalueindex(2), &lp);
  const lua_Integer from = lua_tointeger(L, lua_upvalueindex(3));
  const lua_Integer last = lua_tointeger(L, lua_upvalueindex(4));
  Matcher m = matcher(L, "string.gmatch", s, ls, p, lp);
  for (const char* src = s + from; src <= m.src_end; src++) {
    restart(m);
    const char* e = match(m, src, p);
    if (e && e - s != last) {
      settle(m);
      lua_pushinteger(L, e - s);
      lua_copy(L, -1, lua_upvalueindex(4));
      lua_replace(L, lua_upvalueindex(3));
      return push_captures(m, src, e);
    }
  }
  settle(m);
  return 0;
}

int gmatch(lua_State* L) {
  luaL_checkstring(L, 1);
  luaL_checkstring(L, 2);
  lua_settop(L, 2);
  lua_pushinteger(L, 0);
  lua_pushinteger(L, -1);
  lua_pushcclosure(L, gmatch_next, 4);
  return 1;
}

// The replacement string `news` with %0 to %9 and %%.
void add_string(Matcher& m, luaL_Buffer& b, const char* s, const char* e) {
  std::size_t l;
  const char* news = lua_tolstring(m.L, 3, &l);
  for (std::size_t i = 0; i < l; i++) {
    charge(m);
    if (news[i] != kEscape) {
      luaL_addchar(&b, news[i]);
      continue;
    }
    i++;
    const char c = i < l ? news[i] : '\0';
    if (!std::isdigit(static_cast<unsigned char>(c))) {
      if (c != kEscape) luaL_error(m.L, "invalid use of '%c' in replacement string", kEscape);
      luaL_addchar(&b, c);
    } else if (c == '0') {
      luaL_addlstring(&b, s, static_cast<std::size_t>(e - s));
    } else {
      push_capture(m, c - '1', s, e);
      luaL_tolstring(m.L, -1, nullptr);  // a position capture is a number
      lua_remove(m.L, -2);
      luaL_addvalue(&b);
    }
  }
}

void add_value(Matcher& m, luaL_Buffer& b, const char* s, const char* e, int type) {
  lua_State* L = m.L;
  if (type == LUA_TFUNCTION) {
    lua_pushvalue(L, 3);
    const int n = push_captures(m, s, e);
    lua_call(L, n, 1);
  } else if (type == LUA_TTABLE) {
    push_capture(m, 0, s, e);
    lua_gettable(L, 3);
  } else {
    add_string(m, b, s, e);
    return;
  }
  if (!lua_toboolean(L, -1)) {  // nil or false: the match stays
    lua_pop(L, 1);
    lua_pushlstring(L, s, static_cast<std::size_t>(e - s));
  } else if (!lua_isstring(L, -1)) {
    luaL_error(L, "invalid replacement value (a %s)", luaL_typename(L, -1));
  }
  luaL_addvalue(&b);
}

int gsub(lua_State* L) {
  std::size_t ls, lp;
  const char* src = luaL_checklstring(L, 1, &ls);
  const char* p = luaL_checklstring(L, 2, &lp);
  const int type = lua_type(L, 3);
  const lua_Integer max_n = luaL_optinteger(L, 4, static_cast<lua_Integer>(ls) + 1);
  luaL_argcheck(L, type == LUA_TNUMBER || type == LUA_TSTRING || type == LUA_TFUNCTION || type == LUA_TTABLE, 3,
                "string/function/table expected");
  const bool anchor = lp > 0 && *p == '^';
  if (anchor) {
    p++;
    lp--;
  }
  luaL_Buffer b;
  luaL_buffinit(L, &b);
  Matcher m = matcher(L, "string.gsub", src, ls, p, lp);
  const char* last = nullptr;
  lua_Integer n = 0;
  while (n < max_n) {
    restart(m);
    const char* e = match(m, src, p);
    if (e && e != last) {
      n++;
      add_value(m, b, src, e, type);
      src = last = e;
    } else if (src < m.src_end) {
      luaL_addchar(&b, *src++);
    } else {
      break;
    }
    if (anchor) break;
  }
  settle(m);
  luaL_addlstring(&b, src, static_cast<std::size_t>(m.src_end - src));
  luaL_pushresult(&b);
  lua_pushinteger(L, n);
  return 2;
}

}  // namespace

void set_pattern_functions(lua_State* L) {
  static constexpr luaL_Reg kFunctions[] = {
      {"find", find}, {"match", match_function}, {"gmatch", gmatch}, {"gsub", gsub}, {nullptr, nullptr}};
  luaL_setfuncs(L, kFunctions, 0);
}

}  // namespace fsrl::trainer::sandbox
