// stylefill: fills the missing action × style cells of a motion-capture corpus.
// One file per subcommand (cmd/<name>.cpp); this file wires them into CLI11.
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.hpp"
#include "stylefill/generated/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"stylefill: fill the missing action x style cells of a BVH corpus by spectral style transfer"};
  app.set_version_flag("--version", std::string(stylefill::kVersion) + " (" + stylefill::kGitCommit + ")");
  app.require_subcommand(1);
  stylefill::cli::register_all(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : stylefill::cli::kExitUsage;
  }
  return stylefill::cli::last_exit_code();
}
