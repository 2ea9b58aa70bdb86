// stylefill: fills the missing action × style cells of a motion-capture corpus.
// One file per subcommand (cmd/<name>.cpp); this file wires them into CLI11.
#include <CLI/CLI.hpp>
#include <iostream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "commands.hpp"
#include "stylefill/generated/version.hpp"

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // A clip's channels and DOFs are 0.1-1 MB each, above glibc's default mmap threshold
  // (128 KiB, raised only as buffers are freed): each such buffer was a fresh mapping,
  // page-faulted in and unmapped on free, and page faults take the process's mmap lock,
  // so a 2-thread fill's workers queued on it (Bandai-1: 1.29 s at 2 threads against
  // 1.16 s at 1). From the heap, freed buffers are reused (docs/PERFORMANCE.md).
  // 32 MiB is the largest threshold every glibc accepts; the trim threshold is set only
  // if it was (setting it alone would freeze the mmap threshold at 128 KiB).
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1) mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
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
