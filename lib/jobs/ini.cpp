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
      if ((line[i] == '#' || line[i] == ';') && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
        line.resize(i);
        break;
      }
    }
    out << line << '\n';
  }
  return out.str();
}

fs::path ResolveInclude(const fs::path& including, const std::string& rel) {
  fs::path p(rel);
  if (p.is_absolute()) return p;
  for (fs::path dir = fs::absolute(including).parent_path();; dir = dir.parent_path()) {
    fs::path cand = dir / p;
    if (fs::exists(cand)) return cand;
    if (dir == dir.root_path() || dir.empty()) break;
  }
  return {};
}

void ReadInto(const fs::path& path, std::vector<std::string>& stack, IniDoc& doc,
              std::vector<IniEntry>& out) {
  const std::string name = path.string();
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(name, "", "cannot read file");
  std::stringstream buf;
  buf << f.rdbuf();
  const std::string text = buf.str();
  if (text.find('\0') != std::string::npos)
    throw ConfigError(name, "", "not an INI file (binary content)");
  doc.sources.push_back({name, text});

  std::istringstream clean(StripComments(text));
  po::parsed_options parsed(nullptr);
  try {
    po::options_description none;
    parsed = po::parse_config_file(clean, none, /*allow_unregistered=*/true);
  } catch (const po::error& e) {
    throw ConfigError(name, "", std::string("not a valid INI file: ") + e.what() +
                                    " (expected [section] headers and key = value lines)");
  }
  std::map<std::string, int> seen;
  std::vector<IniEntry> own;
  for (const po::option& o : parsed.options) {
    const std::string& full = o.string_key;
    const size_t dot = full.find('.');
    if (dot == std::string::npos)
      throw ConfigError(name, full, "key outside any [section]");
    IniEntry e{full.substr(0, dot), full.substr(dot + 1),
               o.value.empty() ? std::string() : Trim(o.value.front()), name};
    if (seen[full]++)
      throw ConfigError(name, full, "duplicate key (each key may appear once per file)");
    if (e.key == "include") {
      fs::path inc = ResolveInclude(path, e.value);
      if (inc.empty())
        throw ConfigError(name, full, "include file '" + e.value +
                                          "' not found (searched the file's folder and its parents)");
      const std::string canon = fs::weakly_canonical(inc).string();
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
  if (!fs::exists(path)) throw ConfigError(path, "", "job file not found");
  if (fs::is_directory(path)) throw ConfigError(path, "", "is a directory, not a job file");
  std::vector<std::string> stack = {fs::weakly_canonical(path).string()};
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
