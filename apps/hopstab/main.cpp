// hopstab: batch Poincare / stability analysis of hopping-robot models.
// main() only forwards to the subcommands (commands.hpp).
#include "commands.hpp"

int main(int argc, char** argv) { return hopstab::cli::Main(argc, argv); }
