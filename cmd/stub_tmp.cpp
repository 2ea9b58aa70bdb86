#include "commands.hpp"
namespace stylefill::cli {
void setup_import(CLI::App&) {}
void setup_coverage(CLI::App&) {}
void setup_export(CLI::App&) {}
void setup_inspect(CLI::App&) {}
}
