// Reading job files and configs: INI text parsed with Boost.Program_options' config-file
// parser, with includes, duplicate detection and command-line overrides.
//
// Rules (tested in tests/jobs/ini_test.cpp and tests/cli/bad_input_test.cpp):
//  - every key lives in a [section]; `section.key` names it in messages;
//  - comments start with '#' or ';' (at line start or after whitespace);
//  - a key given twice in one file is an error; a key from an include is overridden by the
//    including file; `--set section.key=value` overrides both;
//  - `include = PATH` (in any section) reads another INI first; PATH is resolved relative to
//    the including file's folder, then each of its parent folders (so jobs/x.ini and
//    jobs/smoke/x.ini can both say `include = configs/NAME.ini`); including a file that is
//    already being read is an error.
#pragma once

#include <string>
#include <vector>

namespace hopstab::jobs {

struct IniEntry {
  std::string section;
  std::string key;
  std::string value;
  std::string file;  // where it was set ("<command line>" for --set)
};

struct IniSource {
  std::string path;
  std::string text;
};

struct IniDoc {
  std::vector<IniEntry> entries;       // in file order, includes expanded, overrides applied
  std::vector<IniSource> sources;      // every file read, in order
  std::vector<std::string> overrides;  // --set arguments as given

  const IniEntry* Find(const std::string& section, const std::string& key) const;
  std::vector<const IniEntry*> Section(const std::string& section) const;
};

// Throws ConfigError naming the file and key on any problem.
IniDoc ReadIni(const std::string& path);
// Applies "section.key=value" (throws ConfigError on malformed text).
void ApplyOverride(IniDoc& doc, const std::string& assignment);

}  // namespace hopstab::jobs
