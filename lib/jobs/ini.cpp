#include "jobs/ini.hpp"

#include <boost/program_options.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/errors.hpp"
#include "common/units.hpp"

namespace hopstab::jobs {
namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

// Boost's parser knows '#' comments only; strip ';' comments too, and blank the rest of a
// line after a comment marker that follows whitespace.
std::string StripComments(const std::string& text) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    for (size_t i = 0; i < line.size(); ++i) {
      if ((line[i] == '#' || line[i] == ';') &&
          (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
        line.resize(i);
        break;
      }
    }
    out << line << '\n';
  }
  return out.str();
}

// Limits on what a job file may pull in: job files and configs are a few kB, include chains a
// few levels; anything beyond these is a mistake or an attack (a device, a huge file, a deep
// or endless chain), refused before it is read.
constexpr std::uintmax_t kMaxIniBytes = std::uintmax_t(16) << 20;
constexpr size_t kMaxIncludeDepth = 32;
constexpr size_t kMaxPathChars = 4096;

fs::path ResolveInclude(const fs::path& including, const std::string& rel) {
  fs::path p(rel);
  if (p.is_absolute()) return p;
  std::error_code ec;
  for (fs::path dir = fs::absolute(including, ec).parent_path();; dir = dir.parent_path()) {
    fs::path cand = dir / p;
    if (fs::exists(cand, ec)) return cand;
    if (dir == dir.root_path() || dir.empty()) break;
  }
  return {};
}

// Refuses what is not a regular file of reasonable size (a directory, /dev/zero, a FIFO, a
// symlink loop, a name too long). `key` names the include that led here ("" for the job).
void CheckReadable(const fs::path& path, const std::string& from, const std::string& key) {
  const std::string name = path.string();
  const std::string file = key.empty() ? name : from;
  const std::string what = key.empty() ? "" : "include file '" + name + "' ";
  if (name.size() > kMaxPathChars)
    throw ConfigError(file, key,
                      what + "path longer than " + std::to_string(kMaxPathChars) + " characters");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st))
    throw ConfigError(file, key,
                      what + (ec ? "cannot be read (" + ec.message() + ")" : "not found"));
  if (fs::is_directory(st)) throw ConfigError(file, key, what + "is a directory, not an INI file");
  if (!fs::is_regular_file(st))
    throw ConfigError(file, key, what + "is not a regular file (a device, FIFO or socket)");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec || size > kMaxIniBytes)
    throw ConfigError(file, key,
                      what + "is larger than " + std::to_string(kMaxIniBytes >> 20) +
                          " MiB; job files and configs are small text files");
}

// Boost's parser is given only lines it accepts: blank, "[section]" or "key = value". Its own
// error for anything else is unusable: what() substitutes "%name%" placeholders in the
// offending text and loops for ever on a line such as "%invalid_line%" (issue 18).
void CheckLines(const std::string& name, const std::string& clean) {
  std::istringstream in(clean);
  std::string line;
  for (size_t no = 1; std::getline(in, line); ++no) {
    const std::string t = Trim(line);
    if (t.empty()) continue;
    if (t.front() == '[' ? t.back() == ']' && t.size() > 2
                         : t.find('=') != std::string::npos && t.front() != '=')
      continue;
    std::string shown = t.substr(0, 80);
    for (char& c : shown)
      if (static_cast<unsigned char>(c) < 0x20) c = '?';
    throw ConfigError(name, "",
                      "not a valid INI file: line " + std::to_string(no) +
                          " is not a [section] header nor a key = value line: '" + shown +
                          (t.size() > 80 ? "...'" : "'"));
  }
}

void ReadInto(const fs::path& path, std::vector<std::string>& stack, IniDoc& doc,
              std::vector<IniEntry>& out) {
  const std::string name = path.string();
  if (stack.size() > kMaxIncludeDepth)
    throw ConfigError(
        name, "", "includes nested deeper than " + std::to_string(kMaxIncludeDepth) + " levels");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(name, "", "cannot read file");
  std::stringstream buf;
  buf << f.rdbuf();
  const std::string text = buf.str();
  if (text.find('\0') != std::string::npos)
    throw ConfigError(name, "", "not an INI file (binary content)");
  doc.sources.push_back({name, text});

  const std::string stripped = StripComments(text);
  CheckLines(name, stripped);
  std::istringstream clean(stripped);
  po::parsed_options parsed(nullptr);
  try {
    po::options_description none;
    parsed = po::parse_config_file(clean, none, /*allow_unregistered=*/true);
  } catch (const po::error&) {
    // Not e.what(): see CheckLines.
    throw ConfigError(name, "",
                      "not a valid INI file (expected [section] headers and key = value lines)");
  }
  std::map<std::string, int> seen;
  std::vector<IniEntry> own;
  for (const po::option& o : parsed.options) {
    const std::string& full = o.string_key;
    const size_t dot = full.find('.');
    if (dot == std::string::npos) throw ConfigError(name, full, "key outside any [section]");
    IniEntry e{full.substr(0, dot), full.substr(dot + 1),
               o.value.empty() ? std::string() : Trim(o.value.front()), name};
    if (seen[full]++)
      throw ConfigError(name, full, "duplicate key (each key may appear once per file)");
    if (e.key == "include") {
      if (e.value.size() > kMaxPathChars)
        throw ConfigError(
            name, full,
            "include path longer than " + std::to_string(kMaxPathChars) + " characters");
      fs::path inc = ResolveInclude(path, e.value);
      if (inc.empty())
        throw ConfigError(name, full,
                          "include file '" + e.value +
                              "' not found (searched the file's folder and its parents)");
      CheckReadable(inc, name, full);
      std::error_code ec;
      const fs::path real = fs::weakly_canonical(inc, ec);
      if (ec)
        throw ConfigError(
            name, full, "include file '" + e.value + "' cannot be resolved (" + ec.message() + ")");
      const std::string canon = real.string();
      for (const std::string& s : stack)
        if (s == canon) throw ConfigError(name, full, "includes itself (via '" + e.value + "')");
      stack.push_back(canon);
      std::vector<IniEntry> included;
      ReadInto(inc, stack, doc, included);
      stack.pop_back();
      for (IniEntry& ie : included) out.push_back(std::move(ie));
      continue;
    }
    own.push_back(std::move(e));
  }
  // The including file's own keys override included ones.
  for (IniEntry& e : own) {
    bool replaced = false;
    for (IniEntry& prev : out)
      if (prev.section == e.section && prev.key == e.key) {
        prev = e;
        replaced = true;
      }
    if (!replaced) out.push_back(std::move(e));
  }
}

}  // namespace

const IniEntry* IniDoc::Find(const std::string& section, const std::string& key) const {
  for (const IniEntry& e : entries)
    if (e.section == section && e.key == key) return &e;
  return nullptr;
}

std::vector<const IniEntry*> IniDoc::Section(const std::string& section) const {
  std::vector<const IniEntry*> v;
  for (const IniEntry& e : entries)
    if (e.section == section) v.push_back(&e);
  return v;
}

IniDoc ReadIni(const std::string& path) {
  IniDoc doc;
  if (path.empty()) throw ConfigError("", "JOB.ini", "empty job file name");
  std::error_code ec;
  if (!fs::exists(path, ec) && !ec) throw ConfigError(path, "", "job file not found");
  if (fs::is_directory(path, ec)) throw ConfigError(path, "", "is a directory, not a job file");
  CheckReadable(path, path, "");
  const fs::path real = fs::weakly_canonical(path, ec);
  if (ec) throw ConfigError(path, "", "cannot be resolved (" + ec.message() + ")");
  std::vector<std::string> stack = {real.string()};
  ReadInto(path, stack, doc, doc.entries);
  return doc;
}

void ApplyOverride(IniDoc& doc, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  const std::string lhs = Trim(assignment.substr(0, eq));
  const size_t dot = lhs.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 == lhs.size())
    throw ConfigError("", "--set " + assignment, "expected section.key=value");
  IniEntry e{lhs.substr(0, dot), lhs.substr(dot + 1), Trim(assignment.substr(eq + 1)),
             "<command line>"};
  doc.overrides.push_back(assignment);
  for (IniEntry& prev : doc.entries)
    if (prev.section == e.section && prev.key == e.key) {
      prev = e;
      return;
    }
  doc.entries.push_back(e);
}

}  // namespace hopstab::jobs
