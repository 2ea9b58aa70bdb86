#include "commands.hpp"

#include <iostream>

namespace stylefill::cli {

namespace {
int g_exit_code = kExitOk;
}

int last_exit_code() { return g_exit_code; }
void set_exit_code(int code) { g_exit_code = code; }

int report(const Error& e) {
  std::cerr << "stylefill: " << e.to_string() << '\n';
  switch (e.code) {
    case ErrorCode::usage: return kExitUsage;
    case ErrorCode::interrupted: return kExitInterrupted;
    default: return kExitFailure;
  }
}

void register_all(CLI::App& app) {
  setup_import(app);
  setup_coverage(app);
  setup_export(app);
  setup_inspect(app);
  setup_transfer(app);
  setup_plan(app);
  setup_enhance(app);
  setup_merge(app);
  setup_synth(app);
  setup_eval(app);
  setup_report(app);
  setup_cache(app);
  setup_verify(app);
}

}  // namespace stylefill::cli
