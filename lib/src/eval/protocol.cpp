#include "stylefill/eval/protocol.hpp"

#include <algorithm>
#include <sstream>

#include "stylefill/base/sha256.hpp"

namespace stylefill::eval {

std::string to_string(Protocol p) {
  switch (p) {
    case Protocol::cell: return "cell";
    case Protocol::action: return "action";
    case Protocol::family: return "family";
  }
  return "?";
}

Result<Protocol> parse_protocol(const std::string& s) {
  if (s == "cell") return Protocol::cell;
  if (s == "action") return Protocol::action;
  if (s == "family") return Protocol::family;
  return make_error(ErrorCode::usage, "unknown protocol '" + s + "' (expected cell, action or family)");
}

std::string to_string(Split s) { return s == Split::dev ? "dev" : "test"; }

std::string default_family(const std::string& action) { return action.substr(0, action.find('-')); }

Result<Families> make_families(const std::vector<std::string>& actions, const std::string& spec) {
  Families f;
  for (const auto& a : actions) f[a] = default_family(a);
  if (spec.empty()) return f;
  std::set<std::string> named;
  std::stringstream groups(spec);
  std::string group;
  while (std::getline(groups, group, ';')) {
    const auto eq = group.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == group.size())
      return make_error(ErrorCode::usage, "--families: '" + group + "' is not FAMILY=ACTION+ACTION...");
    const std::string family = group.substr(0, eq);
    std::stringstream members(group.substr(eq + 1));
    std::string action;
    while (std::getline(members, action, '+')) {
      if (!f.count(action))
        return make_error(ErrorCode::usage, "--families: action '" + action + "' is not in the corpus");
      if (!named.insert(action).second)
        return make_error(ErrorCode::usage, "--families: action '" + action + "' is named twice");
      f[action] = family;
    }
  }
  return f;
}

std::map<std::string, Split> assign_split(const std::map<std::string, int>& cells_per_family) {
  std::vector<std::pair<std::string, std::string>> order;  // (hash, family)
  for (const auto& [family, n] : cells_per_family) order.push_back({sha256_hex("stylefill-split-v1:" + family), family});
  std::sort(order.begin(), order.end());
  std::map<std::string, Split> out;
  int dev = 0, test = 0;
  for (const auto& [hash, family] : order) {
    const int n = cells_per_family.at(family);
    if (dev <= test) {
      out[family] = Split::dev;
      dev += n;
    } else {
      out[family] = Split::test;
      test += n;
    }
  }
  return out;
}

std::vector<Fold> make_folds(Protocol protocol, const std::vector<std::pair<std::string, std::string>>& cells,
                             const Families& families) {
  std::map<std::string, Fold> by_key;
  std::vector<std::string> order;
  for (const auto& cell : cells) {
    const auto& [action, style] = cell;
    const std::string key = protocol == Protocol::cell     ? action + ":" + style
                            : protocol == Protocol::action ? action
                                                           : families.at(action);
    auto [it, fresh] = by_key.try_emplace(key);
    Fold& f = it->second;
    if (fresh) {
      f.name = key;
      order.push_back(key);
    }
    f.cells.push_back(cell);
    if (std::find(f.actions.begin(), f.actions.end(), action) == f.actions.end()) f.actions.push_back(action);
  }
  std::vector<Fold> out;
  for (const auto& key : order) {
    Fold f = std::move(by_key[key]);
    if (protocol == Protocol::action) f.excluded_actions = {key};
    if (protocol == Protocol::family)
      for (const auto& [a, fam] : families)
        if (fam == key) f.excluded_actions.insert(a);
    out.push_back(std::move(f));
  }
  return out;
}

bool Fold::hides(const std::string& action, const std::string& style, const std::string& neutral) const {
  if (excluded_actions.empty()) return cells.size() == 1 && cells.front().first == action && cells.front().second == style;
  return style != neutral && excluded_actions.count(action) > 0;
}

bool Fold::judge_may_see(const std::string& action, const std::string& style, const std::string& neutral) const {
  if (excluded_actions.empty()) return !hides(action, style, neutral);
  return excluded_actions.count(action) == 0;
}

}  // namespace stylefill::eval
