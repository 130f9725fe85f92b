// The CLI's subcommands: each a small function over the library, listed once in the table of
// main_dispatch.cpp. A command's options are Boost.Program_options descriptions (its
// `Describe` function); the parser and the help text (`hopstab CMD --help`, `hopstab help
// CMD`) both use them, so the help cannot drift from what is accepted.
#pragma once

#include <boost/program_options.hpp>
#include <string>
#include <vector>

namespace hopstab::cli {
namespace po = boost::program_options;

// A command's options: `visible` are listed by --help, `hidden` hold the positional
// arguments (named in the synopsis instead), `pos` maps positions to hidden options.
struct Options {
  po::options_description visible{"options"};
  po::options_description hidden{"arguments"};
  po::positional_options_description pos;
};

struct Command {
  const char* name;
  const char* synopsis;  // arguments after the command name, e.g. "JOB.ini [options]"
  const char* summary;   // one line for `hopstab help`
  // Fills the command's options; null for a command that parses its own arguments (and
  // answers --help itself).
  void (*describe)(Options&);
  int (*run)(const std::vector<std::string>& args);
};

// Every subcommand, in the order `hopstab help` lists them.
const std::vector<Command>& Commands();

// Parses `args` with the descriptions of command `name`. Returns false when --help / -h was
// given (the help is then printed to stdout). Throws ConfigError (exit 2) with the usage on
// a malformed command line.
bool Parse(const std::string& name, const std::vector<std::string>& args, po::variables_map* vm);
// The help of one command (synopsis, summary, options) and the overall usage.
std::string CommandHelp(const Command& c);
std::string Usage();

int Main(int argc, char** argv);

void RunOptions(Options& o);
int Run(const std::vector<std::string>& args);
void ValidateOptions(Options& o);
int Validate(const std::vector<std::string>& args);
void InspectOptions(Options& o);
int Inspect(const std::vector<std::string>& args);
void ListOptions(Options& o);
int List(const std::vector<std::string>& args);
void StatusOptions(Options& o);
int Status(const std::vector<std::string>& args);
void MergeOptions(Options& o);
int Merge(const std::vector<std::string>& args);
int Report(const std::vector<std::string>& args);
void ExportOptions(Options& o);
int Export(const std::vector<std::string>& args);

}  // namespace hopstab::cli
