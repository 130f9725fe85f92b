// The CLI's subcommands: each a small function over the library.
#pragma once

#include <string>
#include <vector>

namespace hopstab::cli {

int Main(int argc, char** argv);

int Run(const std::vector<std::string>& args);
int Validate(const std::vector<std::string>& args);
int Inspect(const std::vector<std::string>& args);
int List(const std::vector<std::string>& args);
int Status(const std::vector<std::string>& args);
int Merge(const std::vector<std::string>& args);
int Report(const std::vector<std::string>& args);

}  // namespace hopstab::cli
