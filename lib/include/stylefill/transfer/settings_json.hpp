#pragma once
// TransferSettings <-> JSON (schemas/transfer-config.schema.json), all from the one
// declaration of the settings, setting_table() (settings.hpp). Reading is strict:
// an unknown key or a value of the wrong type or range is an error naming the key,
// so a typo in a CI config cannot silently fall back to a default.

#include <nlohmann/json.hpp>
#include <string>

#include "stylefill/transfer/settings.hpp"

namespace stylefill::transfer {

// Applies the keys present in `j` on top of `base`. `source` names the file in errors.
Result<TransferSettings> settings_from_json(const nlohmann::json& j, const std::string& source,
                                            TransferSettings base = {});
// Reads and parses a JSON file, then settings_from_json.
Result<TransferSettings> settings_from_file(const std::string& path, TransferSettings base = {});
// The settings a command line asks for: defaults, then the --config file (if any),
// then --method (if any) on top.
Result<TransferSettings> settings_from_options(const std::string& config_path, const std::string& method);

// Every value, for provenance and job records.
nlohmann::json to_json(const TransferSettings& s);

// Where a setting sits in a config: "feet.soft_reach" is /feet/soft_reach.
nlohmann::json::json_pointer setting_pointer(const SettingSpec& spec);

// The JSON Schema of a config, made from setting_table(): schemas/transfer-config.schema.json.
nlohmann::json config_schema();

}  // namespace stylefill::transfer
