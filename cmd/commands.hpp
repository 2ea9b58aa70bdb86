#pragma once
// Shared plumbing of the subcommands: registration, exit codes, error printing.
// Each subcommand lives in cmd/<name>.cpp with an options struct, setup_<name>() and
// run_<name>(); only cmd/ knows CLI11 and exit codes.

#include <CLI/CLI.hpp>
#include <string>

#include <nlohmann/json.hpp>
#include <ostream>

#include "stylefill/base/result.hpp"
#include "stylefill/enhance/plan.hpp"

namespace stylefill::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInterrupted = 130;

// Adds every subcommand to `app`.
void register_all(CLI::App& app);

// The exit code chosen by the subcommand that ran.
int last_exit_code();
void set_exit_code(int code);

// Prints "stylefill: <error>" on stderr and returns the exit code for its kind.
int report(const Error& e);

// The stale generated clips of a plan, grouped by cell with each clip's reasons
// (cmd/plan.cpp): as text lines indented by two, and as `plan --json`'s "stale".
void print_stale(const stylefill::enhance::Plan& plan, std::ostream& out);
nlohmann::json stale_json(const stylefill::enhance::Plan& plan);

// One setup function per subcommand file.
void setup_import(CLI::App& app);
void setup_coverage(CLI::App& app);
void setup_export(CLI::App& app);
void setup_inspect(CLI::App& app);
void setup_transfer(CLI::App& app);
void setup_plan(CLI::App& app);
void setup_enhance(CLI::App& app);
void setup_merge(CLI::App& app);
void setup_synth(CLI::App& app);
void setup_eval(CLI::App& app);
void setup_report(CLI::App& app);
void setup_cache(CLI::App& app);
void setup_verify(CLI::App& app);

}  // namespace stylefill::cli
