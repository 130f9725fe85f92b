#include "jobs/grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/errors.hpp"
#include "common/units.hpp"

namespace hopstab::jobs {
namespace {

// "(a, b, n) unit" -> numbers and unit.
std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(Trim(cur));
  return out;
}

double Number(const std::string& file, const std::string& key, const std::string& t) {
  std::string err;
  auto q = ParseQuantity(t, &err);
  if (!q || !q->unit.empty())
    throw ConfigError(
        file, key,
        "'" + t + "' is not a plain finite number" + (err.empty() ? "" : " (" + err + ")"));
  return q->si_value;
}

}  // namespace

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double UniformAt(std::uint64_t seed, std::uint64_t index, std::uint64_t stream) {
  const std::uint64_t h =
      SplitMix64(SplitMix64(SplitMix64(seed) ^ index) ^ (stream * 0x632BE59BD9B4E019ull));
  return double(h >> 11) * (1.0 / 9007199254740992.0);  // [0, 1) with 53 random bits
}

GridMode ParseGridMode(const std::string& file, const std::string& text) {
  if (text == "cartesian") return GridMode::kCartesian;
  if (text == "zip") return GridMode::kZip;
  if (text == "random") return GridMode::kRandom;
  throw ConfigError(file, "grid.mode",
                    "'" + text + "' is not allowed; one of {cartesian, zip, random}");
}

Axis ParseAxis(const std::string& file, const std::string& key, const std::string& text,
               GridMode mode, std::uint64_t max_values, bool materialise) {
  const std::string where = "grid." + key;
  Axis a;
  a.key = key;
  const size_t dot = key.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == key.size())
    throw ConfigError(file, where, "an axis key must be model.KEY, analysis.KEY or integrator.KEY");
  a.section = key.substr(0, dot);
  a.name = key.substr(dot + 1);
  if (a.section != "model" && a.section != "analysis" && a.section != "integrator")
    throw ConfigError(file, where, "an axis key must be model.KEY, analysis.KEY or integrator.KEY");
  a.spec = Trim(text);
  std::string body = a.spec;
  std::string fn;
  const size_t open = body.find('(');
  if (open != std::string::npos) {
    fn = Trim(body.substr(0, open));
    const size_t close = body.rfind(')');
    if (close == std::string::npos || close < open)
      throw ConfigError(file, where, "malformed '" + a.spec + "': missing ')'");
    a.unit = Trim(body.substr(close + 1));
    body = body.substr(open + 1, close - open - 1);
  } else {
    // An explicit list; a unit may follow the last number ("100, 110, 120 deg").
    // Counted before it is split: a 64 MiB list of one-character values is 32 M strings.
    const std::uint64_t items_n = std::uint64_t(std::count(body.begin(), body.end(), ',')) + 1;
    if (items_n > max_values)
      throw ConfigError(file, where,
                        "a list of " + std::to_string(items_n) +
                            " values, more than job.max_points = " + std::to_string(max_values));
    std::vector<std::string> items = SplitCommas(body);
    std::string last = items.back();
    const size_t sp = last.find_last_of(" \t");
    if (sp != std::string::npos) {
      std::string maybe = Trim(last.substr(sp + 1));
      if (UnitFactor(maybe) && !maybe.empty()) {
        a.unit = maybe;
        items.back() = Trim(last.substr(0, sp));
      }
    }
    body.clear();
    for (size_t i = 0; i < items.size(); ++i) body += (i ? "," : "") + items[i];
  }
  auto f = UnitFactor(a.unit);
  if (!f) throw ConfigError(file, where, "unknown unit '" + a.unit + "'; known: " + KnownUnits());
  a.factor = *f;
  std::vector<std::string> args = SplitCommas(body);
  if (fn == "linspace") {
    if (mode == GridMode::kRandom)
      throw ConfigError(file, where, "random mode takes uniform(a, b), not linspace");
    if (args.size() != 3)
      throw ConfigError(file, where, "malformed '" + a.spec + "': expected linspace(a, b, n)");
    const double lo = Number(file, where, args[0]);
    const double hi = Number(file, where, args[1]);
    const double n = Number(file, where, args[2]);
    if (n < 1 || n != std::floor(n) || n > 1e9)
      throw ConfigError(file, where,
                        "malformed '" + a.spec + "': n must be an integer >= 1 (at most 1e9)");
    const auto count = static_cast<std::uint64_t>(n);
    if (count > max_values)
      throw ConfigError(file, where,
                        "linspace with n = " + std::to_string(count) +
                            " values, more than job.max_points = " + std::to_string(max_values));
    a.lazy_n = count;
    a.lazy_lo = lo;
    a.lazy_hi = hi;
    if (materialise) a.Materialise();
  } else if (fn == "uniform") {
    if (mode != GridMode::kRandom)
      throw ConfigError(file, where, "uniform(a, b) needs [grid] mode = random");
    if (args.size() != 2)
      throw ConfigError(file, where, "malformed '" + a.spec + "': expected uniform(a, b)");
    a.lo = Number(file, where, args[0]) * a.factor;
    a.hi = Number(file, where, args[1]) * a.factor;
    if (!(a.lo < a.hi)) throw ConfigError(file, where, "uniform(a, b) needs a < b");
  } else if (fn.empty()) {
    if (mode == GridMode::kRandom)
      throw ConfigError(file, where, "random mode takes uniform(a, b), not a list");
    for (const std::string& s : args) {
      if (s.empty()) throw ConfigError(file, where, "empty value in list '" + a.spec + "'");
      a.values.push_back(Number(file, where, s) * a.factor);
    }
  } else {
    throw ConfigError(file, where,
                      "unknown function '" + fn +
                          "'; allowed: linspace(a, b, n), "
                          "uniform(a, b), or a list a, b, c");
  }
  return a;
}

void Axis::Materialise() {
  if (!lazy_n) return;
  // a + (b - a) i / (n - 1) in the written unit with the end points exact, then to SI.
  const double lo = lazy_lo, hi = lazy_hi;
  const std::uint64_t count = lazy_n;
  values.clear();
  values.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    const double v =
        count == 1 ? lo : (i + 1 == count ? hi : lo + (hi - lo) * double(i) / double(count - 1));
    values.push_back(v * factor);
  }
  lazy_n = 0;
}

std::uint64_t Grid::Size() const {
  if (axes.empty()) return 1;
  switch (mode) {
    case GridMode::kCartesian: {
      // Checked: axes whose product wraps past 2^64 once passed as a small grid (issue 18).
      std::uint64_t n = 1;
      for (const Axis& a : axes) {
        const std::uint64_t m = a.Count();
        if (m != 0 && n > std::numeric_limits<std::uint64_t>::max() / m)
          throw ConfigError("", "grid", "the axes' lengths multiply to more than 2^64 points");
        n *= m;
      }
      return n;
    }
    case GridMode::kZip:
      return axes.front().Count();
    case GridMode::kRandom:
      return samples;
  }
  return 0;
}

std::vector<std::uint64_t> Grid::Shape() const {
  if (mode == GridMode::kCartesian) {
    std::vector<std::uint64_t> s;
    for (const Axis& a : axes) s.push_back(a.Count());
    if (s.empty()) s.push_back(1);
    return s;
  }
  return {Size()};
}

double Grid::Value(std::uint64_t index, size_t a) const {
  if (mode != GridMode::kCartesian) return axes[a].values[index];
  std::uint64_t stride = 1;
  for (size_t b = axes.size(); b-- > a + 1;) stride *= axes[b].values.size();
  return axes[a].values[(index / stride) % axes[a].values.size()];
}

void Grid::Expand() {
  if (mode != GridMode::kRandom) return;
  for (size_t k = 0; k < axes.size(); ++k) {
    Axis& a = axes[k];
    a.values.resize(samples);
    for (std::uint64_t i = 0; i < samples; ++i)
      a.values[i] = a.lo + (a.hi - a.lo) * UniformAt(seed, i, k);
  }
}

}  // namespace hopstab::jobs
